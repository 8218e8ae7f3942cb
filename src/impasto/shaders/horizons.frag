#version 330
// The horizon map (Max 1988; Sloan and Cohen 2000): for each heightfield texel and each of 32 azimuths,
// the steepest rise of the heightfield seen from the texel towards that azimuth, as a slope of the
// unscaled height per object unit (the plane is `u_aspect` wide and 1 tall): max over the distances t
// of (h(q) - h(p)) / t. Eight RGBA targets hold the 32 azimuths, 2 pi k / 32 from the plane's +x towards +y.
// A light of height scale s and elevation e then shows over the horizon atan(s m), whatever s is (the
// slope scales with it and the midlevel cancels): shadows for any light and height scale from one pass.
// The ray is sampled at every texel up to u_dense texels, then at distances u_growth times farther each
// time, up to u_far (the march's reach: impasto.heightfield.horizon_reach), each sample bilinear in the
// mip level that its spacing allows (the mean over half of it, so that relief between samples still
// counts). Once no paint can
// rise above the horizon found ((u_h_max - h(p)) / t below it) the march stops: exact, and what makes
// the pass cheap on the texels that see a near ridge; past the samples at every texel, the near edge of
// the ridge that set the horizon is bisected. u_sign -1 makes the map of -h (negative scales).
#include "impasto.glsl"
uniform sampler2D u_height;   // the heights, mipmapped (means), read with a mipmap filter
uniform float u_aspect;
uniform float u_sign;
uniform float u_h_max;        // the highest u_sign * h
uniform float u_dense;       // impasto.heightfield.HORIZON_DENSE
uniform float u_growth;      // impasto.heightfield.HORIZON_GROWTH
uniform float u_far;         // the last distance, texels
const int SLICES = 32;  // impasto.heightfield.HORIZON_SLICES
const int REFINE_STEPS = 4;
const int MAX_SAMPLES = 256;  // (more than any ray takes: 8 + log(512 / 8) / log(1.2) = 31)
out vec4 f_slices[SLICES / 4];

float horizon(vec2 uv, vec2 texel_step, float h0, float rows)
{
    float m = 0.0;
    float found_near = 0.0, found_far = 0.0;  // the sample that set the horizon, and the one before it
    float t = 0.0, previous = 0.0;
    for (int j = 0; j < MAX_SAMPLES && t < u_far; ++j) {
        previous = t;
        t = min(u_far, t < u_dense ? t + 1.0 : t * u_growth);
        if (u_h_max - h0 <= m * t) {
            break;
        }
        vec2 q = uv + texel_step * t;
        if (q.x < 0.0 || q.x > 1.0 || q.y < 0.0 || q.y > 1.0) {
            break;
        }
        float level = max(floor(log2(t - previous)) - 1.0, 0.0);
        float rise = (u_sign * textureLod(u_height, q, level).r - h0) / t;
        if (rise > m) {
            m = rise;
            found_near = previous;
            found_far = t;
        }
    }
    // past the samples at every texel, the horizon's true distance lies between the sample before the
    // one that set it and that one (the near edge of a stroke, seen from its foot): bisected there, on
    // the heights themselves
    if (found_far - found_near >= 4.0) {  // (a sample read at mip level 1 or more)
        float near = found_near;
        float far = found_far;
        for (int i = 0; i < REFINE_STEPS; ++i) {
            float t = 0.5 * (near + far);
            float rise = (u_sign * textureLod(u_height, uv + texel_step * t, 0.0).r - h0) / t;
            if (rise >= m) {
                m = rise;
                far = t;
            } else {
                near = t;
            }
        }
    }
    return m * rows;  // per object unit: a texel is 1 / rows
}

void main()
{
    vec2 size = vec2(textureSize(u_height, 0));
    vec2 uv = gl_FragCoord.xy / size;
    float h0 = u_sign * textureLod(u_height, uv, 0.0).r;
    for (int i = 0; i < SLICES / 4; ++i) {
        vec4 m;
        for (int c = 0; c < 4; ++c) {
            float a = 6.28318530718 * float(4 * i + c) / float(SLICES);
            m[c] = horizon(uv, vec2(cos(a) / u_aspect, sin(a)) / size.y, h0, size.y);
        }
        f_slices[i] = m;
    }
}
