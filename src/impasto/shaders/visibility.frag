#version 330
// How much of the light each texel of the displaced plane sees past the relief (R32F, the
// heightfield's size; 1 lit, 0 in shadow): impasto_light_visibility per texel. Made once per light,
// heightfield and height scale, then sampled by surface.frag at the texture coordinate.
// POINT_LIGHT: u_light is the light's position (the direction differs per texel); else the unit
// direction towards it. impasto.heightfield.light_visibility computes the same in NumPy. WITH_OCCLUSION:
// the occlusion beside it (visibility_out.glsl).
#include "impasto.glsl"
#include "visibility_out.glsl"
uniform sampler2D u_height;
uniform vec3 u_light;
uniform float u_height_scale;
uniform float u_midlevel;
uniform float u_aspect;        // the plane's width; its height is 1
uniform float u_z_max;         // the highest paint, object units: s (max h - midlevel)
uniform float u_light_radius;  // half the light's angular diameter, radians
uniform int u_max_steps;

void main()
{
    vec2 size = vec2(textureSize(u_height, 0));
    vec2 uv = gl_FragCoord.xy / size;
#ifdef POINT_LIGHT
    vec3 p = vec3((uv.x - 0.5) * u_aspect, uv.y - 0.5, u_height_scale * (textureLod(u_height, uv, 0.0).r - u_midlevel));
    vec3 to_light = u_light - p;
    vec3 l = normalize(to_light);
    float reach = length(to_light.xy);
#else
    vec3 l = u_light;
    float reach = 1e30;
#endif
    write_visibility(impasto_light_visibility(u_height, uv, l, u_height_scale, u_midlevel, u_aspect, u_z_max, reach,
                                              u_light_radius, u_max_steps));
}
