"""Frames per second in the viewer's window, per mode and triangle count, against the window's floor.

Run:  python benchmarks/bench_viewer.py [--window 1280x720] [--frames 12]
(under Xvfb where there is no screen: it starts one itself when DISPLAY is unset and Xvfb is installed)

Each row is the viewer's own frame (``Viewer.frame``: render into the sRGB target, copy it to the
window, draw the ImGui panel) plus the buffer swap, timed to ``ctx.finish()``; the median of
``--frames`` frames after three warm-up frames, no multisampling; "while dragging" rows are the frames
drawn while a mouse button is held (the viewer's coarser drag grid). Floor rows measure, in the same
window: the copy + panel + swap alone (what the window adds), and the same triangles drawn with the
pass-through shader of ``bench_render.py`` (what llvmpipe needs for the geometry alone).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path


def _with_display(argv) -> int | None:
    """Re-run this script under a private Xvfb when there is no DISPLAY; None when one is there."""
    if os.environ.get("DISPLAY"):
        return None
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "helpers"))
    from virtual_display import virtual_display

    with virtual_display() as display:
        return subprocess.call([sys.executable, __file__, *argv], env=dict(os.environ, DISPLAY=display))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    code = _with_display(argv)
    if code is not None:
        return code
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--window", default="1280x720")
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--grids", default="100,256,512", help="plane segments along the height (2 N^2 triangles)")
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.window.lower().split("x"))

    from _common import gpu_times, synthetic_inputs

    from impasto.gl.programs import build_program
    from impasto.gl.programs import set_uniform as _set
    from impasto.scene import Camera, RenderSettings
    from impasto.viewer import Viewer

    painting, height = synthetic_inputs(512)
    base = RenderSettings(camera=Camera("oblique"), samples=1, height_scale=0.05)
    v = Viewer(painting, height, base, size=(w, h), panel=True)
    ctx = v.ctx

    def timed(fn):
        return statistics.median(gpu_times(ctx, fn, args.frames, warmup=3))

    def viewer_frame():
        v.frame()
        v.wnd.swap_buffers()

    rows = []
    floor_prog = build_program(ctx, "passthrough.vert", "wire.frag")
    for grid in (int(g) for g in args.grids.split(",")):
        settings = base.replace(grid=grid)
        gm = v.renderer.mesh(settings)
        triangles = len(gm.mesh.triangles)
        v.nav.settings = settings
        v.frame()  # the mesh is ready (built above), so frames draw it at once

        def window_only():
            v._gui()
            v.wnd.swap_buffers()

        target, _ = v.renderer._target(v._render_size(), 0)

        def passthrough():
            target.use()
            ctx.clear(0, 0, 0, 1, depth=1.0)
            view = v.renderer.view(settings.replace(size=v._render_size()), v._render_size())
            _set(floor_prog, "u_view_proj", view.view_proj)
            _set(floor_prog, "u_wire_color", (1.0, 1.0, 1.0))
            gm.vao(floor_prog).render()

        rows.append((triangles, "floor: copy + panel + swap", timed(window_only)))
        rows.append((triangles, "floor: pass-through geometry", timed(passthrough)))
        for mode in ("texture", "normal", "displacement", "both"):
            v.nav.settings = settings.replace(mode=mode)
            rows.append((triangles, mode, timed(viewer_frame)))
        if grid > v.drag_grid:
            v._drag_button = v.wnd.mouse.left  # a button held: frames draw the drag grid
            rows.append((triangles, f"both, while dragging (grid {v.drag_grid})", timed(viewer_frame)))
            v._drag_button = None
        # the light dragged (a button held: the drag grid; a new light each frame), and the height scale
        # changed every frame (the slider), with shadows and occlusion off and on, alternated in rounds.
        # With them on the first lights are marched and the horizon map is made once they would have paid
        # for it (the warm-up frames here), every later light and height scale looked up
        v._drag_button = v.wnd.mouse.left
        scales = iter(0.05 + 1e-4 * k for k in range(1, 10 ** 6))

        def dragged_light():
            v.nav.move_light(6.0, 0.0)
            viewer_frame()

        def new_height_scale():
            v.nav.settings = v.nav.settings.replace(height_scale=next(scales))
            viewer_frame()

        v.nav.settings = settings.replace(mode="both", shadows=True, occlusion=True)
        for _ in range(60):
            dragged_light()
        looked_up = " (from the horizon map)" if v.renderer.relief.has_horizons(settings.height_scale) else ""
        drags = {("the light dragged", False): dragged_light, ("the light dragged", True): dragged_light,
                 ("the height scale changed each frame", False): new_height_scale,
                 ("the height scale changed each frame", True): new_height_scale}
        times: dict = {key: [] for key in drags}
        for _ in range(3):
            for (what, shadows), fn in drags.items():
                v.nav.settings = v.nav.settings.replace(shadows=shadows, occlusion=shadows)
                times[(what, shadows)] += gpu_times(ctx, fn, max(3, args.frames // 3), warmup=1)
        for what, shadows in drags:
            label = f"both, {what}, shadows and occlusion on{looked_up}" if shadows else f"both, {what}, shadows and occlusion off"
            rows.append((triangles, label, statistics.median(times[(what, shadows)])))
        v._drag_button = None
    v.pool.shutdown()
    v.renderer.release()
    v.wnd.destroy()

    renderer = ctx.info.get("GL_RENDERER") or "unknown renderer"
    print(f"impasto viewer benchmark: {w}x{h} window, no MSAA, panel shown, {renderer}, {os.cpu_count()} CPU cores")
    print()
    print("| triangles | frame | ms / frame | frames / s |")
    print("|---:|:---|---:|---:|")
    for triangles, what, sec in rows:
        print(f"| {triangles:,} | {what} | {1000 * sec:.1f} | {1 / sec:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
