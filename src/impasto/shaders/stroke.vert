#version 330 core
// A brush stroke's ribbon (impasto.gl.canvas): positions in image pixels (x right, y down),
// in_sv = (arc length along the centre line, signed distance across it, the stroke's length), pixels.
// Per-stroke data lives in a float texture, three texels per stroke (see canvas.py).

in vec2 in_position;
in vec3 in_sv;
in float in_stroke;

uniform sampler2D strokes;
uniform vec2 canvas_size;

out vec2 v_sv;
flat out vec4 v_paint;   // sRGB colour 0..1, opacity
flat out vec4 v_shape;   // radius, length, base height, thickness (pixels)
flat out vec4 v_brush;   // variant, mirror (+-1), pressure phase (radians), pressure frequency (cycles per pixel)

const int ROW = 4096;

vec4 fetch(int k) {
    return texelFetch(strokes, ivec2(k % ROW, k / ROW), 0);
}

void main() {
    int id = int(in_stroke + 0.5);
    v_paint = fetch(3 * id);
    vec4 shape = fetch(3 * id + 1);
    vec4 extra = fetch(3 * id + 2);
    v_shape = vec4(shape.x, in_sv.z, shape.zw);
    v_brush = vec4(extra.y, shape.y, extra.zw);
    v_sv = in_sv.xy;
    vec2 ndc = vec2(in_position.x / canvas_size.x * 2.0 - 1.0, 1.0 - in_position.y / canvas_size.y * 2.0);
    // later strokes are nearer (smaller depth): with depth test LESS a stroke never blends over itself
    gl_Position = vec4(ndc, extra.x * 2.0 - 1.0, 1.0);
}
