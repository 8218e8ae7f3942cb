#version 330
// The heightfield's slope per texture-coordinate unit, one texel per fragment, written to an RG32F
// texture the size of the heightfield: (dh/du, dh/dv), u to the right, v up. Edges clamp.
// FILTER_CENTRAL, FILTER_SOBEL or FILTER_SCHARR pick the stencil (kernels normalised so a linear ramp
// gives its exact slope); FILTER_PAPER writes the paper's tangent-space slope instead:
// (3 (H(u+d,v) - H(u,v)), 3 (H(u,v+d) - H(u,v))) with d = 0.01, used as normalize(slope, 1).
// heightfield.py computes the same in NumPy.
#include "impasto.glsl"
uniform sampler2D u_height;
out vec2 f_gradient;

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
#if defined(FILTER_PAPER)
    vec2 uv = (vec2(p) + 0.5) / vec2(textureSize(u_height, 0));
    float here = texture(u_height, uv).r;
    f_gradient = vec2(3.0 * (texture(u_height, uv + vec2(0.01, 0.0)).r - here),
                      3.0 * (texture(u_height, uv + vec2(0.0, 0.01)).r - here));
#elif defined(FILTER_CENTRAL)
    f_gradient = impasto_slope_central(u_height, p);
#elif defined(FILTER_SOBEL)
    f_gradient = impasto_slope_sobel(u_height, p);
#else  // FILTER_SCHARR
    f_gradient = impasto_slope_scharr(u_height, p);
#endif
}
