"""What a user waits for: whole ``impasto`` processes, beside the floor every such process pays.

The floor is a process that does what any impasto command must: start Python, import numpy, moderngl
and Pillow, create the EGL context, read a painting and write it as PNG. Each command is run as a fresh
process, alternated with the floor (so that a busy moment of a shared machine hits both), and the
medians are printed with their ratio to the floor's. Peak memory is the child's maximum resident set.

    python benchmarks/bench_startup.py [--runs 5] [--only render,paint,paint-2.5mp,view]

Inputs: the 600x400 photo that ships with impasto (``impasto/data/coffee.png``), and the same photo
scaled to 2.5 megapixels (1936x1291, Lanczos). ``view`` runs under Xvfb when there is no display, and
its floor is a window that opens, clears and swaps once.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from PIL import Image

FLOOR = """
import sys
import numpy, moderngl
from PIL import Image
ctx = moderngl.create_standalone_context(backend="egl")
im = Image.open(sys.argv[1]); im.load(); im.save(sys.argv[2])
"""

WINDOW_FLOOR = """
import moderngl_window
from moderngl_window.context.glfw import Window
w = Window(title="floor", size=(1280, 720), gl_version=(3, 3), vsync=False)
w.ctx.clear(0.1, 0.1, 0.1)
w.swap_buffers()
w.destroy()
"""


def _env(env=None) -> dict:
    """The children's environment: bytecode written and read, as in an installed package (a checkout run
    with PYTHONDONTWRITEBYTECODE would compile impasto's modules in every process)."""
    out = dict(env if env is not None else os.environ)
    out.pop("PYTHONDONTWRITEBYTECODE", None)
    return out


def run(argv, env=None) -> tuple[float, float]:
    """Seconds and peak memory (MB) of one child process; fails loudly if it fails."""
    t = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=_env(env))
    _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - t
    err = proc.stderr.read().decode()
    proc.stderr.close()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, argv))} failed ({proc.returncode}):\n{err}")
    return seconds, usage.ru_maxrss / 1024.0


def impasto(*args):
    return [sys.executable, "-m", "impasto.cli", *map(str, args)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--only", default="render,paint,paint-2.5mp,view")
    args = ap.parse_args()
    only = set(args.only.split(","))

    from impasto.samples import demo_photo_path

    work = Path(tempfile.mkdtemp(prefix="impasto-bench-"))
    try:
        photo = work / "coffee.png"
        shutil.copy(demo_photo_path(), photo)
        big = work / "coffee-2.5mp.png"
        Image.open(photo).convert("RGB").resize((1936, 1291), Image.LANCZOS).save(big)
        run(impasto("paint", photo, "-o", work / "folder"))  # the folder the render reads; warms caches
        floor_cmd = [sys.executable, "-c", FLOOR, str(work / "folder" / "painting.png"), str(work / "floor.png")]

        cases = {
            "render": ("impasto render FOLDER -o x.png (600x400)", impasto("render", work / "folder", "-o", work / "x.png")),
            "paint": ("impasto paint 600x400 -o DIR (all outputs)", impasto("paint", photo, "-o", work / "p1")),
            "paint-no-preview": ("impasto paint 600x400 --no-preview", impasto("paint", photo, "-o", work / "p2", "--no-preview")),
            "paint-2.5mp": ("impasto paint 1936x1291 -o DIR (all outputs)", impasto("paint", big, "-o", work / "p3")),
        }
        if "paint" in only:
            only.add("paint-no-preview")
        rows = []
        floors = []
        for key, (label, argv) in cases.items():
            if key not in only:
                continue
            times, mems, f = [], [], []
            for _ in range(args.runs):
                f.append(run(floor_cmd)[0])
                s, m = run(argv)
                times.append(s)
                mems.append(m)
            floors += f
            rows.append((label, statistics.median(times), statistics.median(f), max(mems)))

        if "view" in only:
            sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "helpers"))
            from virtual_display import NoDisplayError, virtual_display

            try:
                with virtual_display() as display:
                    env = dict(os.environ, DISPLAY=display)
                    wfloor = [sys.executable, "-c", WINDOW_FLOOR]
                    argv = impasto("view", work / "folder", "--frames", "1")
                    times, f, mems = [], [], []
                    for _ in range(args.runs):
                        f.append(run(wfloor, env)[0])
                        s, m = run(argv, env)
                        times.append(s)
                        mems.append(m)
                    rows.append(("impasto view FOLDER --frames 1 (window floor)", statistics.median(times),
                                 statistics.median(f), max(mems)))
            except NoDisplayError as exc:
                print(f"view: skipped ({exc})")

        print(f"machine: {os.cpu_count()} cores; OpenGL: llvmpipe unless a GPU driver is installed; "
              f"{args.runs} alternated runs each, medians")
        print(f"process floor (python + numpy + moderngl + EGL context + read and write a PNG): "
              f"median {statistics.median(floors) if floors else float('nan'):.2f} s")
        print()
        print(f"| {'command':<46} | {'seconds':>7} | {'floor':>6} | {'x floor':>7} | {'peak MB':>7} |")
        print(f"|{'-' * 48}|{'-' * 9}|{'-' * 8}|{'-' * 9}|{'-' * 9}|")
        for label, s, fl, mem in rows:
            print(f"| {label:<46} | {s:7.2f} | {fl:6.2f} | {s / fl:7.2f} | {mem:7.0f} |")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
