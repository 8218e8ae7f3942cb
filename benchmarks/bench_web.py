"""The web page: writing it, and drawing it in a browser, beside the floors measured in the same run.

    python benchmarks/bench_web.py [--runs 5]

1. ``impasto web FOLDER -o page.html`` of the bundled photo painted at 600x400, as a fresh process,
   alternated with a process floor (start Python, import numpy and Pillow, read the folder's painting
   and heights, write a file of them); medians.
2. In headless Chromium (Debian's ``chromium``, software WebGL2 through SwiftShader, a 600x400 window):
   the time from opening the page to its first full frame (``impasto.ready``: images decoded, shaders
   compiled, slopes, shadows and occlusion made, drawn); the frame time while the light is dragged
   (a new light each frame, the viewer's quick frame: half size, no multisampling, grid 64, stretched
   over the window) and with a new light at full quality; beside impasto's own renderer drawing what
   the viewer draws for the same (a new light each frame, timed to ``ctx.finish()``), in the same run.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_startup import impasto, run

WEB_FLOOR = """
import sys
import numpy
from PIL import Image
a = numpy.asarray(Image.open(sys.argv[1])); b = numpy.asarray(Image.open(sys.argv[2]))
open(sys.argv[3], "wb").write(a.tobytes() + b.tobytes())
"""

SIZE = (600, 400)

#: The floor of the two OpenGLs on the same work: a fragment pass that reads a float texture 32 times a
#: texel (as a shadow march does) into a float target the painting's size, the same GLSL in both.
FLOOR_FRAGMENT = """
uniform sampler2D u_height;
out float f_out;
void main() {
    vec2 uv = gl_FragCoord.xy / vec2(textureSize(u_height, 0));
    float best = 0.0;
    for (int k = 1; k <= 32; ++k) best = max(best, textureLod(u_height, uv + vec2(0.003, 0.002) * float(k), 0.0).r);
    f_out = best;
}
"""
FLOOR_JS = """(source) => {
  const c = document.createElement("canvas"), gl = c.getContext("webgl2");
  gl.getExtension("EXT_color_buffer_float"); gl.getExtension("OES_texture_float_linear");
  const [w, h] = [%d, %d];
  const tex = (data) => { const t = gl.createTexture(); gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.R32F, w, h, 0, gl.RED, gl.FLOAT, data);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR); return t; };
  const src = tex(new Float32Array(w * h).map((_, i) => Math.sin(i))), dst = tex(null);
  const fbo = gl.createFramebuffer(); gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, dst, 0);
  const sh = (type, text) => { const s = gl.createShader(type); gl.shaderSource(s, text); gl.compileShader(s); return s; };
  const p = gl.createProgram();
  gl.attachShader(p, sh(gl.VERTEX_SHADER, "#version 300 es\\nvoid main() { " +
    "vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)); gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0); }"));
  gl.attachShader(p, sh(gl.FRAGMENT_SHADER, "#version 300 es\\nprecision highp float;\\n" + source));
  gl.linkProgram(p); gl.useProgram(p); gl.bindTexture(gl.TEXTURE_2D, src); gl.viewport(0, 0, w, h);
  const px = new Float32Array(4), times = [];
  for (let k = 0; k < 15; k++) { const t = performance.now(); gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.FLOAT, px); times.push(performance.now() - t); }
  return times.sort((a, b) => a - b)[7];
}""" % SIZE


def _browser_rows(page_path: Path, runs: int):
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        raise SystemExit("bench_web needs Debian's chromium (apt install chromium)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        firsts = []
        for _ in range(runs):
            page = b.new_page(viewport={"width": SIZE[0], "height": SIZE[1]})
            t = time.perf_counter()
            page.goto(page_path.as_uri())
            page.evaluate("() => window.impasto.ready")
            firsts.append(time.perf_counter() - t)
            page.close()
        page = b.new_page(viewport={"width": SIZE[0], "height": SIZE[1]})
        page.goto(page_path.as_uri())
        page.evaluate("() => window.impasto.ready")
        if page.is_visible("#panel"):  # (a narrow window starts with it hidden)
            page.keyboard.press("h")  # the panel hidden: the drag starts on the painting
        drag = []
        for _ in range(3):
            page.mouse.move(300, 200)
            page.mouse.down()
            before = page.evaluate("() => window.impasto.settings().light")
            page.evaluate("() => new Promise((r) => requestAnimationFrame(() => r()))")
            for k in range(1, 21):
                page.mouse.move(300 + 14 * k, 200 - 9 * k)
                page.evaluate("() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r())))")
            drag += page.evaluate("() => window.impasto.frameTime()")[-20:]
            if page.evaluate("() => window.impasto.settings().light") == before:
                raise SystemExit("bench_web: the drag did not move the light (is something over the painting?)")
            page.mouse.up()
        full = []
        for k in range(10):
            page.evaluate("(k) => window.impasto.set({light: {kind: 'directional', direction: [Math.cos(k), Math.sin(k), 0.6]}})", k)
            page.evaluate("() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r())))")
            full.append(page.evaluate("() => window.impasto.frameTime()")[-1])
        settings = page.evaluate("() => window.impasto.settings()")
        floor = page.evaluate(FLOOR_JS, FLOOR_FRAGMENT)
        b.close()
    return statistics.median(firsts), statistics.median(drag), statistics.median(full), settings, floor


def _renderer_rows(folder: Path, settings: dict):
    """impasto's renderer: the page's frames at the same size and settings, a new light each frame."""
    import math

    from _common import gpu_times

    from impasto.folder import resolve_inputs
    from impasto.gl import Renderer
    from impasto.navigation import DRAG_DOWNSCALE, DRAG_GRID
    from impasto.scene import DirectionalLight
    from impasto.settings_file import settings_from_dict

    inputs = resolve_inputs(folder)
    base = settings_from_dict({**settings, "size": list(SIZE)})
    r = Renderer(inputs.painting, inputs.height)
    # what the viewer draws while a button is held (Viewer._while_dragging), and at full quality
    quick = base.replace(size=(SIZE[0] // DRAG_DOWNSCALE, SIZE[1] // DRAG_DOWNSCALE), samples=1,
                         grid=min(r.grid_for(base), DRAG_GRID))
    out = {}
    for label, view in (("drag", quick), ("full", base)):
        count = iter(range(10**6))

        def frame(view=view):
            k = next(count)
            light = DirectionalLight((math.cos(0.1 * k), math.sin(0.1 * k), 0.6))
            r.render(view.replace(light=light))

        out[label] = statistics.median(gpu_times(r.ctx, frame, 20, warmup=3))
    import moderngl
    import numpy as np

    ctx = r.ctx
    w, h = SIZE
    src = ctx.texture(SIZE, 1, np.sin(np.arange(w * h, dtype=np.float32)).tobytes(), dtype="f4")
    dst = ctx.texture(SIZE, 1, dtype="f4")
    fbo = ctx.framebuffer([dst])
    prog = ctx.program(vertex_shader="#version 330\nvoid main() { vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));"
                                     " gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0); }",
                       fragment_shader="#version 330\n" + FLOOR_FRAGMENT)
    vao = ctx.vertex_array(prog, [])
    src.use(0)

    def floor_pass():
        fbo.use()
        vao.render(moderngl.TRIANGLES, vertices=3)

    out["floor"] = statistics.median(gpu_times(ctx, floor_pass, 15, warmup=3))
    r.release()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()

    from impasto.samples import demo_photo_path

    work = Path(tempfile.mkdtemp(prefix="impasto-bench-web-"))
    try:
        folder = work / "folder"
        subprocess.run(impasto("paint", demo_photo_path(), "-o", folder), check=True, capture_output=True)
        page = work / "page.html"
        floor_cmd = [sys.executable, "-c", WEB_FLOOR, str(folder / "painting.png"), str(folder / "height.png"), str(work / "floor.bin")]
        web_cmd = impasto("web", folder, "-o", page)
        floors, webs = [], []
        for _ in range(args.runs):
            floors.append(run(floor_cmd)[0])
            webs.append(run(web_cmd)[0])
        floor, web = statistics.median(floors), statistics.median(webs)
        first, drag, full, settings, floor_web = _browser_rows(page, args.runs)
        ours = _renderer_rows(folder, settings)

        print(f"{args.runs} alternated runs, medians; the page is {page.stat().st_size / 1e6:.2f} MB")
        print()
        print("| writing the page (600x400 painting folder) | seconds | x floor |")
        print("|:---|---:|---:|")
        print(f"| process floor: python, numpy, Pillow, read the painting and heights, write a file | {floor:.2f} | 1.00 |")
        print(f"| impasto web FOLDER -o page.html | {web:.2f} | {web / floor:.2f} |")
        print()
        print(f"| in headless Chromium, software WebGL2, {SIZE[0]}x{SIZE[1]} | ms | impasto's renderer, ms | x renderer |")
        print("|:---|---:|---:|---:|")
        print(f"| floor: the same fragment pass (32 float reads a texel) in both OpenGLs | {floor_web:.1f} | "
              f"{ours['floor'] * 1000:.1f} | {floor_web / (ours['floor'] * 1000):.2f} |")
        print(f"| open to first full frame (shadows and occlusion) | {first * 1000:.0f} | | |")
        print(f"| a frame while the light is dragged (the viewer's quick frame) | {drag:.1f} | {ours['drag'] * 1000:.1f} | "
              f"{drag / (ours['drag'] * 1000):.2f} |")
        print(f"| a frame with a new light, full quality ({settings['samples']} samples) | {full:.1f} | {ours['full'] * 1000:.1f} | "
              f"{full / (ours['full'] * 1000):.2f} |")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
