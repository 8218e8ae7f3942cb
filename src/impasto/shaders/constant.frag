#version 330
// One value in every texel (R32F): a directional light overhead is seen everywhere.
uniform float u_value;
out float f_value;

void main()
{
    f_value = u_value;
}
