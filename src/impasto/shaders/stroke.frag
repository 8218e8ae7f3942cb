#version 330 core
// A brush stroke's paint and relief (Hertzmann 2002): the brush texture's opacity and height maps laid
// along the stroke; the colour and the height are composited "over" by the same opacity (blend state
// set by canvas.py), so a stroke hidden under later ones leaves no relief.

in vec2 v_sv;
flat in vec4 v_paint;
flat in vec4 v_shape;
flat in float v_variant;

uniform sampler2DArray brush;   // x: across (0..1), y: along (0 at the start tip), layer: variant; rg = opacity, height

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
    vec2 uv = vec2(clamp(0.5 + 0.5 * across / radius, 0.0, 1.0), (s + radius) / (len + 2.0 * radius));
    vec2 tex = texture(brush, vec3(uv, v_variant)).rg;
    float a = v_paint.a * coverage * tex.r;
    if (a <= 0.0) discard;
    out_color = vec4(v_paint.rgb, a);
    out_height = vec4(v_shape.z + v_shape.w * tex.g, 0.0, 0.0, a);
}
