#version 330
// Ambient occlusion of the displaced plane (R32F, the heightfield's size) at height scale s, from the
// occlusion horizons (occlusion_horizons.frag, made once per relief): for each of the 8 directions
// the steepest rise within the radius, a slope m of the unscaled height (of -h for s < 0), so the rise
// at scale s is |s| m; AO is the mean of 1 - sin(atan(|s| m)). impasto.heightfield.ambient_occlusion
// computes the same in NumPy from the same table (impasto.heightfield.occlusion_offsets).
uniform sampler2D u_rises0;    // directions 0-3
uniform sampler2D u_rises1;    // directions 4-7
uniform float u_height_scale;
out float f_occlusion;

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 b0 = abs(u_height_scale) * texelFetch(u_rises0, p, 0);
    vec4 b1 = abs(u_height_scale) * texelFetch(u_rises1, p, 0);
    vec4 seen = 2.0 - b0 * inversesqrt(1.0 + b0 * b0) - b1 * inversesqrt(1.0 + b1 * b1);  // 1 - sin(atan(b)), twice
    f_occlusion = dot(seen, vec4(1.0)) / 8.0;
}
