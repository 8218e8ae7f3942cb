#version 330
// The heightfield's slope per texture-coordinate unit, one texel per fragment, written to an RG32F
// texture the size of the heightfield: (dh/du, dh/dv), u to the right, v up. Edges clamp.
// FILTER_CENTRAL, FILTER_SOBEL or FILTER_SCHARR pick the stencil (kernels normalised so a linear ramp
// gives its exact slope); FILTER_PAPER writes the paper's tangent-space slope instead:
// (3 (H(u+d,v) - H(u,v)), 3 (H(u,v+d) - H(u,v))) with d = 0.01, used as normalize(slope, 1).
// heightfield.py computes the same in NumPy.
uniform sampler2D u_height;
out vec2 f_gradient;

float h(ivec2 p)
{
    ivec2 last = textureSize(u_height, 0) - 1;
    return texelFetch(u_height, clamp(p, ivec2(0), last), 0).r;
}

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec2 texels = vec2(textureSize(u_height, 0));
#if defined(FILTER_PAPER)
    vec2 uv = (vec2(p) + 0.5) / texels;
    float here = texture(u_height, uv).r;
    f_gradient = vec2(3.0 * (texture(u_height, uv + vec2(0.01, 0.0)).r - here),
                      3.0 * (texture(u_height, uv + vec2(0.0, 0.01)).r - here));
#else
#if defined(FILTER_CENTRAL)
    float dx = (h(p + ivec2(1, 0)) - h(p - ivec2(1, 0))) * 0.5;
    float dy = (h(p + ivec2(0, 1)) - h(p - ivec2(0, 1))) * 0.5;
#else
#if defined(FILTER_SOBEL)
    const float side = 1.0, centre = 2.0, norm = 8.0;
#else  // FILTER_SCHARR
    const float side = 3.0, centre = 10.0, norm = 32.0;
#endif
    float dx = (side * (h(p + ivec2(1, 1)) - h(p + ivec2(-1, 1))) + centre * (h(p + ivec2(1, 0)) - h(p + ivec2(-1, 0)))
              + side * (h(p + ivec2(1, -1)) - h(p + ivec2(-1, -1)))) / norm;
    float dy = (side * (h(p + ivec2(1, 1)) - h(p + ivec2(1, -1))) + centre * (h(p + ivec2(0, 1)) - h(p + ivec2(0, -1)))
              + side * (h(p + ivec2(-1, 1)) - h(p + ivec2(-1, -1)))) / norm;
#endif
    f_gradient = vec2(dx, dy) * texels;
#endif
}
