#version 330
// Ambient occlusion of the displaced plane (R32F, the heightfield's size): for each direction of the
// offsets table, the steepest rise within the radius seen from the texel, and the mean of
// 1 - sin(horizon). impasto.heightfield.ambient_occlusion computes the same in NumPy from the same
// table (impasto.heightfield.occlusion_offsets); edges clamp.
#include "impasto.glsl"
uniform sampler2D u_height;
uniform sampler2D u_offsets;   // RGB32F, (steps, directions): column offset, row offset (down), distance
uniform float u_height_scale;
out float f_occlusion;

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 table = textureSize(u_offsets, 0);
    float z = u_height_scale * impasto_height_texel(u_height, p);
    float sum = 0.0;
    for (int k = 0; k < table.y; ++k) {
        float best = 0.0;
        for (int j = 0; j < table.x; ++j) {
            vec3 o = texelFetch(u_offsets, ivec2(j, k), 0).rgb;
            if (o.z > 0.0) {
                // rows run up in OpenGL textures, down in the table (NumPy's order)
                float zq = u_height_scale * impasto_height_texel(u_height, p + ivec2(int(o.x), -int(o.y)));
                best = max(best, (zq - z) / o.z);
            }
        }
        sum += 1.0 - best / sqrt(1.0 + best * best);  // 1 - sin(atan(best))
    }
    f_occlusion = sum / float(table.y);
}
