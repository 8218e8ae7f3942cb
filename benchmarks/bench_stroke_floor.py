"""The floor of drawing the strokes: what llvmpipe spends on a painting's stroke geometry alone.

A painting of the bundled photo (scaled to each size, impressionist, seed 1) is made as usual; every
batch of strokes it draws is timed, then drawn again onto a second canvas of the same size whose
fragment shader writes constants (same vertices, triangles, two RGBA32F targets, blending and depth
test: what any shader drawing these strokes pays). Tessellation (CPU) is timed on its own. Beside
them: the whole painting, and the process floor of ``bench_startup.py`` for the smallest size.

    python benchmarks/bench_stroke_floor.py [--sizes 600x400,1936x1291]

The constant-shader time is a lower bound for the stroke draw on this machine; with the process
floor it bounds what any ``impasto paint`` of that photo can take here, however the rest is written.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

CONSTANT_FRAG = """#version 330 core
in vec2 v_sv;
flat in vec4 v_paint;
flat in vec4 v_shape;
flat in vec4 v_brush;
layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_height;
void main() {
    // reads every input, so that the vertex shader's outputs are all kept
    out_color = vec4(v_paint.rgb + 1e-9 * (v_sv.x + v_shape.x + v_brush.x), 0.5);
    out_height = vec4(1.0, 0.0, 0.0, 0.5);
}
"""


def measure(size: tuple[int, int]) -> dict:
    from PIL import Image

    import impasto.gl.canvas as canvas_mod
    import impasto.painter.ribbons as ribbons_mod
    from impasto.gl.programs import compose
    from impasto.painter import paint
    from impasto.samples import demo_photo_path

    with Image.open(demo_photo_path()) as im:
        photo = np.asarray(im.convert("RGB").resize(size, Image.LANCZOS))
    paint(photo[:64, :64], seed=1)  # compile the shaders once, as bench_paint does

    times = {"shader": 0.0, "constant": 0.0, "tessellate": 0.0}
    shadow: dict = {}
    real_draw = canvas_mod.StrokeCanvas.draw
    real_tess = ribbons_mod.tessellate

    def timed_tessellate(*a, **k):
        t = time.perf_counter()
        out = real_tess(*a, **k)
        times["tessellate"] += time.perf_counter() - t
        return out

    def draw(self, *a, **k):
        ctx = self.ctx
        if "canvas" not in shadow:
            c = canvas_mod.StrokeCanvas((self.width, self.height), np.full((4, 8, 8, 2), 0.5, np.float32), ctx=ctx)
            c.program.release()
            c.program = ctx.program(vertex_shader=compose("stroke.vert")[0], fragment_shader=CONSTANT_FRAG)
            c.program["canvas_size"].value = (float(self.width), float(self.height))
            shadow["canvas"] = c
        ctx.finish()
        tess0 = times["tessellate"]
        t = time.perf_counter()
        real_draw(self, *a, **k)
        ctx.finish()
        times["shader"] += time.perf_counter() - t - (times["tessellate"] - tess0)
        tess0 = times["tessellate"]
        t = time.perf_counter()
        real_draw(shadow["canvas"], *a, **k)
        ctx.finish()
        times["constant"] += time.perf_counter() - t - (times["tessellate"] - tess0)
        self.fbo.use()

    canvas_mod.StrokeCanvas.draw = draw
    ribbons_mod.tessellate = timed_tessellate
    try:
        t = time.perf_counter()
        p = paint(photo, seed=1)
        whole = time.perf_counter() - t
    finally:
        canvas_mod.StrokeCanvas.draw = real_draw
        ribbons_mod.tessellate = real_tess
        if "canvas" in shadow:
            shadow["canvas"].release()
    # the painting's own time is the whole less the replays onto the second canvas (and their tessellation)
    times["tessellate"] /= 2
    return {"strokes": p.stroke_count, "paint_s": whole - times["constant"] - times["tessellate"], **times}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="600x400,1936x1291")
    args = ap.parse_args()
    from impasto.gl import get_context

    info = get_context().info
    print(f"renderer: {info['GL_RENDERER']}; CPU cores: {os.cpu_count()}")
    print()
    print("| photo | strokes | painting (in process) s | stroke draw, stroke shader s | same draw, constant shader s "
          "| tessellation s |")
    print("|---|---:|---:|---:|---:|---:|")
    for text in args.sizes.split(","):
        w, h = map(int, text.split("x"))
        r = measure((w, h))
        print(f"| {w}x{h} | {r['strokes']} | {r['paint_s']:.2f} | {r['shader']:.2f} | {r['constant']:.2f} | "
              f"{r['tessellate']:.2f} |", flush=True)
    print()
    print("stroke draw: GPU time of the painting's draw calls (to ctx.finish), tessellation excluded;")
    print("constant shader: the same calls onto a same-size canvas whose fragment shader writes constants.")


if __name__ == "__main__":
    main()
