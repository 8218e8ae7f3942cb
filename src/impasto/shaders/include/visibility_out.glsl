// What a pass that makes the light's visibility writes (visibility.frag, horizon_visibility.frag,
// constant.frag): the visibility (R32F), or with WITH_OCCLUSION the visibility and the ambient occlusion
// side by side (RG32F), for a surface shaded with both (surface.frag's SHADOWS_AND_OCCLUSION: one read a
// fragment instead of two, the same numbers).
#ifdef WITH_OCCLUSION
uniform sampler2D u_occlusion;   // occlusion.frag's, through a nearest-texel sampler: read at texel centres
out vec2 f_visibility;
#else
out float f_visibility;
#endif

void write_visibility(float visibility)
{
#ifdef WITH_OCCLUSION
    f_visibility = vec2(visibility, texture(u_occlusion, gl_FragCoord.xy / vec2(textureSize(u_occlusion, 0))).r);
#else
    f_visibility = visibility;
#endif
}
