#version 330
// The floor of the benchmarks: transform the position, nothing else (no texture fetch, no varyings).
in vec3 in_position;
uniform mat4 u_view_proj;
void main()
{
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
