#version 330
// A directional light's visibility past the relief (R32F, the heightfield's size; 1 lit, 0 in shadow)
// looked up in the horizon map (horizons.comp or horizons.frag) instead of marched, texel by texel:
// impasto_horizon_visibility. visibility.frag is the march it stands for. TWO_TEXTURES: the two azimuths
// lie in two of the map's textures (else both in u_horizon_a). HARD_SHADOWS: a light of no size, seen or not,
// where the rise is below u_tan_elevation (no atan: on llvmpipe a quarter of the pass). A light overhead is
// never looked up (the renderer gives 1). WITH_OCCLUSION: the occlusion beside it (visibility_out.glsl).
#include "impasto.glsl"
#include "visibility_out.glsl"
uniform sampler2D u_horizon_a;   // the map's texture with the azimuth below the light's
uniform vec4 u_horizon_weight_a; // each azimuth's weight in its texture's channel
#ifdef TWO_TEXTURES
uniform sampler2D u_horizon_b;   // the one with the azimuth above
uniform vec4 u_horizon_weight_b;
#endif
uniform float u_height_scale;
uniform float u_light_elevation; // radians
uniform float u_light_radius;    // half the light's angular diameter, radians (0: a point)
uniform float u_tan_elevation;   // HARD_SHADOWS: tan(u_light_elevation)

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 b = vec4(0.0), weight_b = vec4(0.0);
#ifdef TWO_TEXTURES
    b = texelFetch(u_horizon_b, p, 0);
    weight_b = u_horizon_weight_b;
#endif
    vec4 a = texelFetch(u_horizon_a, p, 0);
#ifdef HARD_SHADOWS
    write_visibility(impasto_horizon_rise(a, u_horizon_weight_a, b, weight_b, u_height_scale) < u_tan_elevation ? 1.0 : 0.0);
#else
    write_visibility(impasto_horizon_visibility(a, u_horizon_weight_a, b, weight_b, u_height_scale, u_light_elevation, u_light_radius));
#endif
}
