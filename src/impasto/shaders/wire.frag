#version 330
// The wireframe (the paper's "line structure", Fig. 4d): one linear colour.
uniform vec3 u_wire_color;
out vec4 f_color;
void main()
{
    f_color = vec4(u_wire_color, 1.0);
}
