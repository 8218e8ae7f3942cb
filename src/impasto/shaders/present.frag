#version 330
// The viewer's scaled copy of a render to the window (used while dragging, when the view is drawn at a
// lower resolution, and beside the settings panel): the sRGB texture is sampled (decoded to linear, filtered) and encoded back, into a
// window framebuffer written with GL_FRAMEBUFFER_SRGB off.
#include "impasto.glsl"
uniform sampler2D u_image;
uniform vec2 u_origin;   // the scene's lower-left corner in the window, pixels
uniform vec2 u_window;   // the scene's size in pixels
out vec4 f_color;

void main()
{
    vec3 linear = texture(u_image, (gl_FragCoord.xy - u_origin) / u_window).rgb;
    f_color = vec4(impasto_linear_to_srgb(linear), 1.0);
}
