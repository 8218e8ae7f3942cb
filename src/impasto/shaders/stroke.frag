#version 330 core
// A brush stroke's paint and relief (Hertzmann 2002): the brush texture's opacity and height maps laid
// along the stroke; the colour and the height are composited "over" by the same opacity (blend state
// set by canvas.py), so a stroke hidden under later ones of its layer leaves no relief. The stroke lies
// on the dried paint of the layers before (`below`), so later paint builds up instead of engraving.

in vec2 v_sv;
flat in vec4 v_paint;
flat in vec4 v_shape;
flat in vec4 v_brush;

uniform sampler2DArray brush;   // x: across (0..1), y: along (0 at the start tip), layer: variant; rg = opacity, height
uniform sampler2D below;        // r: height of the paint under this layer, pixels (texel = fragment)
uniform float pressure;         // amplitude of the pressure wave along the stroke (0 = steady)

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_height;

void main() {
    float radius = v_shape.x;
    float len = v_shape.y;
    float s = v_sv.x;
    float across = v_sv.y;
    // distance to the centre line, with round caps beyond both ends
    float d = abs(across);
    if (s < 0.0) d = length(vec2(s, across));
    else if (s > len) d = length(vec2(s - len, across));
    float coverage = clamp(radius + 0.5 - d, 0.0, 1.0);   // one-pixel anti-aliased edge
    if (coverage <= 0.0) discard;
    vec2 tex;
    if (len < 0.5) {
        // a dot: the brush's profile across, turned round its centre (level 0: the radial mapping's
        // derivatives would pick different mip levels on either side of the centre)
        tex = textureLod(brush, vec3(0.5 + 0.5 * min(d / radius, 1.0), 0.5, v_brush.x), 0.0).rg;
    } else {
        vec2 uv = vec2(clamp(0.5 + 0.5 * v_brush.y * across / radius, 0.0, 1.0), (s + radius) / (len + 2.0 * radius));
        tex = texture(brush, vec3(uv, v_brush.x)).rg;
    }
    float a = v_paint.a * coverage * tex.r;
    if (a <= 0.0) discard;
    float press = 1.0 + pressure * sin(v_brush.z + 6.2831853 * v_brush.w * s);
    float seat = texelFetch(below, ivec2(gl_FragCoord.xy), 0).r;
    out_color = vec4(v_paint.rgb, a);
    out_height = vec4(seat + v_shape.z + v_shape.w * press * tex.g, 0.0, 0.0, a);
}
