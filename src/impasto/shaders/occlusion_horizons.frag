#version 330
// The occlusion horizons (two RGBA32F targets, the heightfield's size): for each of the 8 directions of
// the offsets table, the steepest rise of u_sign * h within the radius seen from the texel, as a slope
// per object unit (never below 0). occlusion.frag turns them into ambient occlusion at any height
// scale; impasto.heightfield.ambient_occlusion computes the same in NumPy from the same table
// (impasto.heightfield.occlusion_offsets); edges clamp.
//
// The table is compiled in (the define OCCLUSION_OFFSETS, impasto.gl.relief.occlusion_offsets_define,
// for the heightfield's shape): with constant offsets the 64 reads unroll, and u_height is read through a
// nearest-texel, edge-clamped sampler at texel centres (a plain texture() read), several times faster
// on software rasterisers than a loop over a uniform table of texelFetch reads, and the same numbers.
uniform sampler2D u_height;
// 8 directions of up to 8 steps each: column offset, row offset (up, as texture rows run), distance (0: none)
const vec3 offsets[64] = OCCLUSION_OFFSETS;
uniform float u_sign;
layout(location = 0) out vec4 f_rises0;
layout(location = 1) out vec4 f_rises1;

void main()
{
    vec2 texel = 1.0 / vec2(textureSize(u_height, 0));
    vec2 centre = gl_FragCoord.xy * texel;
    float z = u_sign * texture(u_height, centre).r;
    float rises[8];
    for (int k = 0; k < 8; ++k) {
        float best = 0.0;
        for (int j = 0; j < 8; ++j) {
            vec3 o = offsets[8 * k + j];
            if (o.z > 0.0) {
                float zq = u_sign * texture(u_height, centre + o.xy * texel).r;
                best = max(best, (zq - z) / o.z);
            }
        }
        rises[k] = best;
    }
    f_rises0 = vec4(rises[0], rises[1], rises[2], rises[3]);
    f_rises1 = vec4(rises[4], rises[5], rises[6], rises[7]);
}
