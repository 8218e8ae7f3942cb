#version 330
// The same visibility in every texel: a directional light overhead is seen everywhere (with
// WITH_OCCLUSION, beside the occlusion: visibility_out.glsl).
#include "visibility_out.glsl"
uniform float u_value;

void main()
{
    write_visibility(u_value);
}
