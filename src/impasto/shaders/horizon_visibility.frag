#version 330
// A directional light's visibility past the relief (R32F, the heightfield's size; 1 lit, 0 in shadow)
// looked up in the horizon map (horizons.frag) instead of marched: the steepest rise towards the light,
// interpolated between the two azimuths either side of the light's, at height scale |s| (the map of -h
// for s < 0), and the light's disk over it. impasto.heightfield.horizon_visibility computes the same in
// NumPy; visibility.frag is the march it stands for. TWO_TEXTURES: the two azimuths lie in two of the
// map's textures (else both in u_horizon_a); SOFT: the light has a size (else the light's elevation and
// the horizon are compared as tangents). A light overhead is never looked up (the renderer gives 1).
#include "impasto.glsl"
uniform sampler2D u_horizon_a;   // the map's texture with the azimuth below the light's
uniform vec4 u_horizon_weight_a; // each azimuth's weight in its texture's channel
#ifdef TWO_TEXTURES
uniform sampler2D u_horizon_b;   // the one with the azimuth above
uniform vec4 u_horizon_weight_b;
#endif
uniform float u_height_scale;
uniform float u_light_tan;       // the tangent of the light's elevation
#ifdef SOFT
uniform float u_light_elevation; // radians
uniform float u_light_radius;    // half the light's angular diameter, radians
#endif
out float f_visibility;

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    float rise = dot(texelFetch(u_horizon_a, p, 0), u_horizon_weight_a);
#ifdef TWO_TEXTURES
    rise += dot(texelFetch(u_horizon_b, p, 0), u_horizon_weight_b);
#endif
    rise *= abs(u_height_scale);
#ifdef SOFT
    f_visibility = impasto_visible_fraction(u_light_elevation, atan(rise), u_light_radius);
#else
    f_visibility = rise < u_light_tan ? 1.0 : 0.0;
#endif
}
