#version 330
// The light's visibility and the ambient occlusion side by side (RG32F, the heightfield's size), for a
// surface shaded with both (surface.frag's SHADOWS_AND_OCCLUSION): one texture read a fragment instead
// of two, the same numbers. Both are read at texel centres through nearest-texel samplers.
uniform sampler2D u_visibility;
uniform sampler2D u_occlusion;
out vec2 f_shading;

void main()
{
    vec2 uv = gl_FragCoord.xy / vec2(textureSize(u_visibility, 0));
    f_shading = vec2(texture(u_visibility, uv).r, texture(u_occlusion, uv).r);
}
