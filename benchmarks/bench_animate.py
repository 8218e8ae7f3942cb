"""Films: frames per second of a light sweep written as .mp4, beside the renderer's own frame rate for the
same frames in the same run (rendered and read back, nothing encoded); a paint film against a light
sweep, and a repaint at scale 4 against painting a photo of its size.

    python benchmarks/bench_animate.py [--frames 24] [--size 1280x720] [--rounds 3]

The painting is the bundled photo painted once (impressionist, seed 0); the view is the default
(top, shadows and occlusion on, 4x multisampling), the light 20 degrees high. Encoding runs in ffmpeg's
own process while the next frame renders, so the film's rate should be close to the renderer's. Rounds
alternate the two; medians are printed.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    w, h = map(int, args.size.split("x"))
    with tempfile.TemporaryDirectory(prefix="impasto-bench-animate-") as tmp:  # its paintings and films go with it
        _run(args, Path(tmp), w, h)


def _run(args, work: Path, w: int, h: int) -> None:
    import impasto
    from impasto.animate import frame_settings, render_film, write_film
    from impasto.cli import main as cli
    from impasto.folder import resolve_inputs
    from impasto.gl import Renderer
    from impasto.samples import demo_photo_path

    cli(["paint", str(demo_photo_path()), "-o", str(work / "painted"), "--no-preview"])
    inputs = resolve_inputs(work / "painted")
    base = impasto.build_settings(height_scale=inputs.height_scale, size=(w, h), light_elevation=20.0)
    settings = frame_settings(base, "light", args.frames)
    renderer = Renderer(inputs.painting, inputs.height)
    for _ in render_film(renderer, settings[:2]):
        pass  # shaders compiled, mesh and textures made

    render_fps, film_fps = [], []
    for k in range(args.rounds):
        t = time.perf_counter()
        for _ in render_film(renderer, settings):
            pass
        render_fps.append(args.frames / (time.perf_counter() - t))
        t = time.perf_counter()
        write_film(inputs, base, "light", args.frames, 24.0, work / f"sweep{k}.mp4", renderer=renderer)
        film_fps.append(args.frames / (time.perf_counter() - t))
    info = renderer.ctx.info["GL_RENDERER"]
    renderer.release()
    r, f = statistics.median(render_fps), statistics.median(film_fps)
    print(f"machine: {os.cpu_count()} cores, {info}")
    print()
    print(f"| {args.frames} frames, {w}x{h}, light sweep | frames / s | x renderer |")
    print("|:---|---:|---:|")
    print(f"| rendered and read back (the renderer's rate) | {r:.2f} | 1.00 |")
    print(f"| written as .mp4 (H.264) | {f:.2f} | {f / r:.2f} |")
    _shadows_or_not(args, work)
    _paint_film_and_repaint(args, work)


def _shadows_or_not(args, work: Path) -> None:
    """The whole ``impasto animate --motion light`` (a fresh process, a PNG-frames film of the painting at
    its own size, so that no encoder's time hides the renderer's) with shadows and occlusion and without,
    alternated; medians of the rounds. With shadows, each frame's light is marched (24 lights over the
    bundled painting's low relief cost less than the horizon map: ``ReliefPasses.horizons_pay_for``)."""
    import subprocess
    import sys

    command = [str(Path(sys.executable).with_name("impasto")), "animate", str(work / "painted"), "--motion", "light",
               "--frames", str(args.frames)]
    times: dict = {"on": [], "off": []}
    for k in range(args.rounds):
        for shadows in ("on", "off"):
            t = time.perf_counter()
            subprocess.run(command + ["-o", str(work / f"frames_{shadows}{k}"), "--shadows", shadows, "--occlusion", shadows],
                           check=True, capture_output=True)
            times[shadows].append(time.perf_counter() - t)
    on, off = statistics.median(times["on"]), statistics.median(times["off"])
    marches = _film_marches(args, work)
    print()
    print(f"| impasto animate --motion light, {args.frames} frames (PNG), the painting's size | seconds | x without |")
    print("|:---|---:|---:|")
    print(f"| shadows and occlusion off | {off:.2f} | 1.00 |")
    print(f"| shadows and occlusion on (the defaults) | {on:.2f} | {on / off:.2f} |")
    print(f"| the floor: without, plus the film's {args.frames} shadow passes alone (timed in this process) | "
          f"{off + marches:.2f} | {(off + marches) / off:.2f} |")


def _film_marches(args, work: Path) -> float:
    """Seconds the light sweep's shadow and occlusion passes take on their own, as the film makes them
    (each frame's light marched, the occlusion beside it, the occlusion horizons once) in a fresh
    renderer whose programs come from Mesa's shader cache, as a new process's do: the least that
    shadows can add to the film."""
    import impasto
    from impasto.animate import frame_settings
    from impasto.folder import resolve_inputs
    from impasto.gl import Renderer

    inputs = resolve_inputs(work / "painted")
    settings = frame_settings(impasto.build_settings(height_scale=inputs.height_scale), "light", args.frames)
    seconds = []
    for _ in range(2):  # the first fills the shader cache
        renderer = Renderer(inputs.painting, inputs.height)
        try:
            renderer.ctx.finish()
            t = time.perf_counter()
            for s in settings:
                renderer.relief.visibility(s, occlusion=True)
            renderer.ctx.finish()
            seconds.append(time.perf_counter() - t)
        finally:
            renderer.release()
    return seconds[-1]


def _paint_film_and_repaint(args, work: Path) -> None:
    """The whole ``impasto animate --motion paint`` (10 s at 24 fps, no hold) against a 10 s light sweep of
    the same folder (PNG frames, the painting's size: no encoder hides the renderer); and ``impasto repaint
    --scale 4`` against painting a photo of that larger size (the demo photo upscaled); alternated rounds,
    medians, each a fresh process."""
    import subprocess
    import sys

    from PIL import Image

    exe = str(Path(sys.executable).with_name("impasto"))
    painted = work / "painted"
    w, h = Image.open(painted / "painting.png").size
    big = work / "big_photo.png"
    Image.open(painted / "painting.png").resize((4 * w, 4 * h), Image.LANCZOS).save(big)
    commands = {
        "light sweep, 10 s": [exe, "animate", str(painted), "--motion", "light", "--seconds", "10", "-o", str(work / "sweep")],
        "paint film, 10 s": [exe, "animate", str(painted), "--motion", "paint", "--seconds", "10", "--hold", "0",
                             "-o", str(work / "paint")],
        f"repaint --scale 4 ({4 * w}x{4 * h})": [exe, "repaint", str(painted), "-o", str(work / "x4"), "--scale", "4", "--no-preview"],
        f"paint a {4 * w}x{4 * h} photo": [exe, "paint", str(big), "-o", str(work / "big"), "--no-preview"],
    }
    times: dict = {name: [] for name in commands}
    for _ in range(args.rounds):
        for name, command in commands.items():
            t = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True)
            times[name].append(time.perf_counter() - t)
    med = {name: statistics.median(v) for name, v in times.items()}
    names = list(commands)
    print()
    print(f"| {w}x{h} painting, whole commands | seconds | ratio |")
    print("|:---|---:|---:|")
    print(f"| {names[0]} | {med[names[0]]:.2f} | 1.00 |")
    print(f"| {names[1]} | {med[names[1]]:.2f} | {med[names[1]] / med[names[0]]:.2f} x the sweep |")
    print(f"| {names[3]} | {med[names[3]]:.2f} | 1.00 |")
    print(f"| {names[2]} | {med[names[2]]:.2f} | {med[names[2]] / med[names[3]]:.2f} x painting |")


if __name__ == "__main__":
    main()
