#version 330
// The occlusion horizons (two RGBA32F targets, the heightfield's size): for each of the 8 directions of
// the offsets table, the steepest rise of u_sign * h within the radius seen from the texel, as a slope
// per object unit (never below 0). occlusion.frag turns them into ambient occlusion at any height
// scale; impasto.heightfield.ambient_occlusion computes the same in NumPy from the same table
// (impasto.heightfield.occlusion_offsets); edges clamp.
#include "impasto.glsl"
uniform sampler2D u_height;
// the offsets table, 8 directions of up to 8 steps each: column offset, row offset (down), distance (0: none)
uniform vec3 u_offsets[64];
uniform float u_sign;
layout(location = 0) out vec4 f_rises0;
layout(location = 1) out vec4 f_rises1;

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    float z = u_sign * impasto_height_texel(u_height, p);
    float rises[8];
    for (int k = 0; k < 8; ++k) {
        float best = 0.0;
        for (int j = 0; j < 8; ++j) {
            vec3 o = u_offsets[8 * k + j];
            if (o.z > 0.0) {
                // rows run up in OpenGL textures, down in the table (NumPy's order)
                float zq = u_sign * impasto_height_texel(u_height, p + ivec2(int(o.x), -int(o.y)));
                best = max(best, (zq - z) / o.z);
            }
        }
        rises[k] = best;
    }
    f_rises0 = vec4(rises[0], rises[1], rises[2], rises[3]);
    f_rises1 = vec4(rises[4], rises[5], rises[6], rises[7]);
}
