"""Frame time of the renderer per mode and triangle count, against a pass-through floor.

Run:  python benchmarks/bench_render.py [--size 1024] [--reps 20] [--grids 100,256,512] [--moving-grid 256]
      (a GPU: --size 4096 --moving-grid 1000 for 4K at 2M triangles)

The floor draws the same vertex array (same triangles, same index buffer, same framebuffer) with a
pass-through shader: position transform and a constant colour. Each mode's frame is the renderer's own
``draw`` (clear, surface pass) into its sRGB target, timed to ``ctx.finish()``; no multisampling, no
read-back; the oblique camera (a straight-down view would be drawn on two triangles). The shadow rows
draw ``both`` with the precomputed shadow and occlusion textures; the passes that make them (once per
light, relief and height scale) are timed in a second table. Times are the median of ``--reps`` frames after two
warm-up frames; rounds are interleaved so
that the machine's noise falls on every row alike.
"""

from __future__ import annotations

import argparse
import platform
import statistics

import numpy as np
from _common import gpu_times, synthetic_inputs

from impasto.heightfield import HORIZON_SLICES


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--grids", default="100,256,512", help="plane segments along the height (2 N^2 triangles)")
    ap.add_argument("--moving-grid", type=int, default=256, help="the grid of the moving-light table")
    args = ap.parse_args()

    import moderngl

    from impasto.gl import Renderer
    from impasto.gl.programs import build_program
    from impasto.gl.programs import set_uniform as _set
    from impasto.gl.relief import ReliefPasses
    from impasto.scene import Camera, Light, RenderSettings

    n = args.size
    painting, height = synthetic_inputs(n)
    r = Renderer(painting, height)
    ctx = r.ctx
    size = (n, n)
    fbo, _ = r._target(size, 0)
    floor_prog = build_program(ctx, "passthrough.vert", "wire.frag")
    modes = ("texture", "normal", "displacement", "both")
    plain = dict(shadows=False, occlusion=False)  # the paper's rows: Blinn-Phong alone
    lit = {"both + shadows + occlusion, hard": dict(mode="both", shadows=True, occlusion=True, light_size=0.0),
           "both + shadows + occlusion, soft (4 deg)": dict(mode="both", shadows=True, occlusion=True, light_size=4.0)}

    def time_frames(fn):
        fbo.use()
        return gpu_times(ctx, fn, args.reps)

    rows = []
    for grid in (int(g) for g in args.grids.split(",")):
        # the oblique view: a straight-down one would draw the plane on two triangles (Renderer.flat_equivalent)
        base = RenderSettings(grid=grid, samples=1, size=size, camera=Camera("oblique"), **plain)
        gm = r.mesh(base)
        view = r.view(base, size)
        _set(floor_prog, "u_wire_color", (1.0, 0.5, 0.2))
        floor_vao = gm.vao(floor_prog)
        for m in modes:  # compile and cache outside the timing
            r.draw(base.replace(mode=m), size)
        for extra in lit.values():  # (the shadow and occlusion textures are made here, once)
            r.draw(base.replace(**extra), size)

        # The same floor with the painting shrunk to 1/5 of the frame each way (4 % of the pixels):
        # what is left is llvmpipe's per-triangle work (vertex shading, setup and binning, which run
        # on the calling thread), the part no fragment shader can win back.
        small = np.diag([0.2, 0.2, 1.0, 1.0]) @ view.view_proj

        def floor(matrix=view.view_proj):
            _set(floor_prog, "u_view_proj", matrix)
            ctx.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            ctx.enable(moderngl.DEPTH_TEST)
            floor_vao.render(moderngl.TRIANGLES)

        times = {"floor": [], "floor, 4 % of pixels": [], **{m: [] for m in modes}, **{k: [] for k in lit}}
        for _ in range(3):
            times["floor"] += time_frames(floor)
            times["floor, 4 % of pixels"] += time_frames(lambda: floor(small))
            for m in modes:
                s = base.replace(mode=m)
                times[m] += time_frames(lambda s=s: r.draw(s, size))
            for k, extra in lit.items():
                s = base.replace(**extra)
                times[k] += time_frames(lambda s=s: r.draw(s, size))
        med = {k: statistics.median(v) * 1000 for k, v in times.items()}
        rows.append((grid, gm.mesh.n_triangles, med))

    print(f"impasto render benchmark: {n}x{n} output, no MSAA, {platform.processor() or platform.machine()}, "
          f"{ctx.info['GL_RENDERER']}")
    print()
    print("| triangles | pass | ms / frame | frames / s | x floor |")
    print("|---:|:---|---:|---:|---:|")
    for _grid, tris, med in rows:
        for k in ("floor", "floor, 4 % of pixels") + modes + tuple(lit):
            print(f"| {tris:,} | {k} | {med[k]:.1f} | {1000 / med[k]:.1f} | {med[k] / med['floor']:.2f} |")
    # what a moved light or a new height scale costs once: the visibility pass (the shadow rays of every
    # heightfield texel) and the occlusion pass, each a new texture
    print()
    print(f"| pass over the {n}x{n} heightfield, made once per change | ms |")
    print("|:---|---:|")
    once = {"visibility, hard, light 50 deg high": dict(light_size=0.0),
            "visibility, soft (4 deg), light 50 deg high": dict(light_size=4.0),
            "visibility, soft (4 deg), light 15 deg high": dict(light_size=4.0, light=Light.raking(135.0, 15.0))}
    for label, extra in once.items():
        t = []
        for k in range(5):
            s = RenderSettings(height_scale=0.05 + 1e-4 * k, **extra)  # a new scale: a new texture each time
            t += gpu_times(ctx, lambda s=s: r.relief.visibility(s), 1, warmup=0)
        print(f"| {label} | {statistics.median(t) * 1000:.1f} |")
    t = []
    for k in range(3):
        s = RenderSettings(height_scale=0.05 + 1e-4 * k)
        t += gpu_times(ctx, lambda s=s: r.relief.occlusion(s), 1, warmup=0)
    print(f"| occlusion at a new height scale (from the occlusion horizons) | {statistics.median(t) * 1000:.1f} |")
    t = []
    for _ in range(3):  # a relief of its own each time: the occlusion horizons are made once per relief
        fresh = ReliefPasses(ctx, height, r.aspect, lambda tex: None)
        t += gpu_times(ctx, lambda: fresh.occlusion_horizons(1.0), 1, warmup=0)
        fresh.release()
    print(f"| occlusion horizons (once per relief) | {statistics.median(t) * 1000:.1f} |")
    moving_light(args, painting, height, r, fbo, size)
    r.release()


def moving_light(args, painting, height, marched, fbo, size):
    """Frames whose light (or height scale) changes every time, the oblique view at ``--moving-grid``
    (256: 131k triangles; ``--size 4096 --moving-grid 1000`` is 4K at 2M triangles, for a GPU):
    shadows marched once per light (the frame plus a visibility pass) against shadows looked up in the
    horizon map (made once, timed in its own table); each against the frame without shadows."""
    import itertools

    from impasto.gl import Renderer
    from impasto.gl.relief import ReliefPasses
    from impasto.scene import Camera, Light, RenderSettings

    ctx = marched.ctx
    horizon = Renderer(painting, height, horizons=True)
    grid = args.moving_grid
    base = RenderSettings(grid=grid, samples=1, size=size, camera=Camera("oblique"), mode="both", shadows=False, occlusion=False)
    count = itertools.count(1)

    def lit(k, **extra):  # a light not seen before: azimuths 7.3 degrees apart, 35 degrees high
        return base.replace(shadows=True, light=Light.raking((7.3 * k) % 360.0, 35.0), **extra)

    made = {}  # the horizon map by each method, in a relief of its own (the first includes its compile)
    for method in ("sweep", "rays") if horizon.relief.horizon_method == "sweep" else ("rays",):
        fresh = ReliefPasses(ctx, height, horizon.aspect, lambda tex: None)
        fresh.horizon_method = method
        made[method] = gpu_times(ctx, lambda: fresh.horizons(), 1, warmup=0)[0]
        fresh.release()
    hmap = gpu_times(ctx, lambda: horizon.relief.horizons(), 1, warmup=0)[0]
    memory = sum(t.width * t.height * 8 for t in horizon.relief.horizons()) / 2 ** 20
    steep = RenderSettings(light_size=4.0, light=Light.raking(135.0, 15.0))
    steeps = [steep.replace(height_scale=0.05 + 1e-5 * k) for k in range(1, 4)]  # (scales not seen before)
    march = statistics.median(sum((gpu_times(ctx, lambda s=s: marched.relief.visibility(s), 1, warmup=0) for s in steeps), []))
    # the floor pass writes into the kept light's own visibility, so that the frame waits for it as it
    # waits for a lookup (llvmpipe finishes a pass before a draw samples what it wrote)
    one_read = _one_read_pass(ctx, horizon.relief.horizons()[0], fbo, horizon.relief.visibility(lit(0), horizons=True))
    rows = {
        "`both`, no shadows": lambda: marched.draw(base, size),
        "+ shadows, the same light (its visibility kept: the floor of a light change)": lambda: horizon.draw(lit(0), size),
        "+ shadows, the same light, its visibility remade by a pass of one read of the map a texel (the floor of a lookup)":
            lambda: (one_read(), horizon.draw(lit(0), size)),
        "+ shadows, a new light each frame, marched": lambda: marched.draw(lit(next(count)), size),
        "+ shadows, a new light each frame, horizon map": lambda: horizon.draw(lit(next(count)), size),
        "+ soft shadows (4 deg), a new light each frame, horizon map": lambda: horizon.draw(lit(next(count), light_size=4.0), size),
        "+ shadows, a new height scale each frame, horizon map": lambda: horizon.draw(
            base.replace(shadows=True, height_scale=0.05 + 1e-4 * (next(count) % 500)), size),
    }
    for _ in range(8):  # compile outside the timing (the lookup's permutations: one texture or two, hard or soft)
        for fn in rows.values():
            fbo.use()
            fn()
    times: dict = {k: [] for k in rows}
    for _ in range(3):
        for k, fn in rows.items():
            fbo.use()
            times[k] += gpu_times(ctx, fn, max(3, args.reps // 3), warmup=0)
    med = {k: statistics.median(v) * 1000 for k, v in times.items()}
    print()
    print(f"| a light that moves: {2 * grid * grid:,} triangles, {size[0]}x{size[1]} | ms / frame | x no shadows |")
    print("|:---|---:|---:|")
    for k, v in med.items():
        print(f"| {k} | {v:.1f} | {v / med['`both`, no shadows']:.2f} |")
    print()
    print(f"| once per relief ({height.shape[1]}x{height.shape[0]}) | ms | memory |")
    print("|:---|---:|---:|")
    print(f"| horizon map, {HORIZON_SLICES} azimuths, RGBA16F, {horizon.relief.horizon_method} (what the renderer makes) "
          f"| {hmap * 1000:.0f} | {memory:.0f} MB |")
    for method, t in made.items():
        print(f"| horizon map by {method}, first in a relief (its program built) | {t * 1000:.0f} | {memory:.0f} MB |")
    print(f"| for scale: a soft (4 deg) march of a light 15 deg high, {marched.relief.march_steps(steep)} steps | {march * 1000:.0f} | |")
    horizon.release()


def _one_read_pass(ctx, texture, fbo, target):
    """A pass over the heightfield that reads one texel of ``texture`` a texel into ``target`` (R32F) and
    does nothing else: the least any per-texel lookup of the horizon map costs."""
    import moderngl

    out = ctx.framebuffer([target])
    prog = ctx.program(vertex_shader="#version 330\nvoid main() { vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));"
                                     " gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0); }",
                       fragment_shader="#version 330\nuniform sampler2D u_map; out float f;\n"
                                       "void main() { f = texelFetch(u_map, ivec2(gl_FragCoord.xy), 0).r < 0.5 ? 1.0 : 0.0; }")
    vao = ctx.vertex_array(prog, [])

    def run():
        out.use()
        texture.use(0)
        vao.render(moderngl.TRIANGLES, vertices=3)
        fbo.use()

    return run


if __name__ == "__main__":
    main()
