"""Painter benchmark: time per layer and in total, strokes per second and peak memory, per photo size
and style, with the machine's floor measured in the same run.

Each (size, style) runs in a fresh process so that its peak memory (``ru_maxrss``) is its own. In
that process a 64x64 painting first compiles the shaders (llvmpipe compiles each pipeline state on
first use, about 0.3 s, which a fresh ``impasto paint`` pays once); "cold" is the first full-size
painting after that warm-up, "warm" the best of all runs. The floor is what every painting of that size pays
whatever its strokes: making the GPU canvas, reading colour and height back, and one blur + gradient
of the photo.

The photo is the bundled one (600 x 400) resized with Lanczos; the 8-megapixel photo is therefore
an upscaled, smoother image than a real 8-megapixel photo, with fewer fine strokes.

Then the whole command on a phone photo: ``impasto paint`` of a 4000 x 3000 JPEG (4:2:0 chroma, as
phones save them; the bundled photo upscaled with sensor noise) with the defaults, every output
written, as a fresh process: its wall time and peak memory (target: 60 s and 2 GB on two cores),
beside the floor of a process that reads that photo, makes and reads back a canvas of its size and
writes it as a PNG.

    python benchmarks/bench_paint.py                   # 0.25, 1 and 8 megapixels, every style; the phone photo
    python benchmarks/bench_paint.py --sizes 0.25 --styles impressionist --repeat 5 --no-phone
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SIZES = {"0.25": (600, 400), "1": (1224, 816), "8": (3464, 2309)}


def _one(size: str, style: str, repeat: int) -> dict:
    import numpy as np
    from PIL import Image

    from impasto.gl.canvas import StrokeCanvas
    from impasto.painter import paint
    from impasto.painter.brush import brush_textures
    from impasto.painter.strokes import blurred, luminance_gradient
    from impasto.samples import demo_photo_path

    w, h = SIZES[size]
    with Image.open(demo_photo_path()) as im:
        photo = np.asarray(im.convert("RGB").resize((w, h), Image.LANCZOS))
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    paint(photo[:64, :64], style=style)  # compile shaders
    compile_s = time.perf_counter() - t

    def floor():
        t0 = time.perf_counter()
        c = StrokeCanvas((w, h), brush_textures())
        c.read_color()
        c.read_height()
        c.release()
        luminance_gradient(blurred(photo, 4.0))
        return time.perf_counter() - t0

    floors = [floor() for _ in range(2)]
    runs = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        r = paint(photo, style=style)
        runs.append((time.perf_counter() - t0, r))
    best_s, best = min(runs, key=lambda x: x[0])
    return {
        "size": size, "style": style, "width": w, "height": h,
        "compile_s": compile_s, "first_s": runs[0][0], "best_s": best_s, "floor_s": min(floors),
        "layers": [(s.radius, s.strokes, s.seconds) for s in best.stats],
        "strokes": best.stroke_count,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "base_mb": rss0 / 1024,
    }


_PHONE_FLOOR = """
import sys, numpy as np
from PIL import Image
from impasto.gl.canvas import StrokeCanvas
from impasto.io import png_bytes, read_painting
from impasto.painter.brush import brush_textures
img = read_painting(sys.argv[1])
c = StrokeCanvas((img.shape[1], img.shape[0]), brush_textures())
rgba = c.read_color()
c.release()
open(sys.argv[2], "wb").write(png_bytes(np.clip(rgba[..., :3] * 255, 0, 255).astype(np.uint8)))
"""


def _timed(argv) -> tuple[float, float, int]:
    """Wall seconds, peak memory (MB) and exit status of one process."""
    t = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    return time.perf_counter() - t, usage.ru_maxrss / 1024, os.waitstatus_to_exitcode(status)


def phone(repeat: int = 1) -> None:
    """The whole ``impasto paint`` of a 4000x3000 phone JPEG, beside its floor, as a table."""
    import numpy as np
    from PIL import Image

    from impasto.samples import demo_photo

    with tempfile.TemporaryDirectory(prefix="impasto-bench-") as tmp:
        tmp = Path(tmp)
        big = np.asarray(Image.fromarray(demo_photo()).resize((4000, 3000), Image.LANCZOS)).astype(np.float32)
        big += np.random.default_rng(0).normal(0, 3, big.shape).astype(np.float32)
        Image.fromarray(np.clip(big, 0, 255).astype(np.uint8)).save(tmp / "phone.jpg", quality=90, subsampling=2)
        del big
        print("| 4000x3000 JPEG, defaults | seconds | peak MB | x floor (s) |")
        print("|---|---:|---:|---:|")
        floor = min(_timed([sys.executable, "-c", _PHONE_FLOOR, str(tmp / "phone.jpg"), str(tmp / "floor.png")])[:2]
                    for _ in range(max(1, repeat)))
        print(f"| floor: read, canvas made and read back, PNG written | {floor[0]:.1f} | {floor[1]:.0f} | 1.00 |", flush=True)
        for k in range(max(1, repeat)):
            s, mb, code = _timed([sys.executable, "-m", "impasto.cli", "paint", str(tmp / "phone.jpg"), "-o", str(tmp / f"out{k}")])
            note = "" if code == 0 else f" (exit {code})"
            print(f"| `impasto paint phone.jpg -o out/`{note} | {s:.1f} | {mb:.0f} | {s / floor[0]:.1f} |", flush=True)
    print()
    print("target: at most 60 s and 2 GB on two cores.")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="0.25,1,8", help="megapixels: any of " + ", ".join(SIZES))
    ap.add_argument("--styles", default="impressionist,expressionist,colorist-wash,pointillist")
    ap.add_argument("--repeat", type=int, default=3, help="paintings per size and style (best is reported; 8 MP runs once)")
    ap.add_argument("--no-phone", action="store_true", help="skip the 4000x3000 phone photo's whole command")
    ap.add_argument("--only-phone", action="store_true", help="only the phone photo's whole command")
    ap.add_argument("--one", nargs=2, metavar=("SIZE", "STYLE"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(_one(args.one[0], args.one[1], args.repeat)))
        return 0

    from impasto.gl import get_context

    info = get_context().info
    print(f"renderer: {info['GL_RENDERER']}; CPU cores: {os.cpu_count()}")
    print()
    if args.only_phone:
        phone()
        return 0
    print("| photo | style | strokes | per layer (R: strokes, s) | floor s | cold s | warm s | strokes/s | peak MB |")
    print("|---|---|---:|---|---:|---:|---:|---:|---:|")
    for size in args.sizes.split(","):
        for style in args.styles.split(","):
            repeat = 1 if size == "8" else args.repeat
            proc = subprocess.run([sys.executable, __file__, "--one", size, style, "--repeat", str(repeat)],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                print(f"| {size} MP | {style} | failed: {proc.stderr.strip().splitlines()[-1:]} |")
                continue
            r = json.loads(proc.stdout)
            layers = "; ".join(f"{rad:g}: {n}, {sec:.2f}" for rad, n, sec in r["layers"])
            print(f"| {r['width']}x{r['height']} ({size} MP) | {style} | {r['strokes']} | {layers} | {r['floor_s']:.3f} | "
                  f"{r['first_s']:.3f} | {r['best_s']:.3f} | {r['strokes'] / r['best_s']:,.0f} | {r['peak_mb']:.0f} |", flush=True)
    print()
    print("cold: the first full-size painting in a fresh process after a 64x64 warm-up; warm: best of the rest.")
    print("floor: GPU canvas made and read back + one blur and gradient of the photo (paid by any painting of that size).")
    if not args.no_phone:
        print()
        phone()
    return 0


if __name__ == "__main__":
    sys.exit(main())
