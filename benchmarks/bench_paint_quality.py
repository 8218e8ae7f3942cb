"""Painter quality benchmark: colour fidelity, calm flat areas and paint build-up, per photo and style.

The photos are real ones that ship with scikit-image (``pip install scikit-image``; nothing is
downloaded), each scaled to a longest side of 600 px (Lanczos):

- held out (never tuned on): ``astronaut`` (a face), ``rocket`` (outdoors, thin lattice towers and
  masts), ``motorcycle`` (``motorcycle_left``: an interior scene with spokes and clutter);
- tuned on: ``coffee`` (impasto's demo photo) and ``chelsea`` (a cat).

Columns, per photo and style (seed 0):

- ``err``: mean per-pixel RGB Euclidean distance (sRGB 0..441) between the painting and the photo;
  ``err s4``: the same after a Gaussian blur of sigma 4 px of both (colour apart from stroke texture);
- ``strokes``: strokes painted (every layer, gap-closing strokes included);
- ``turn``: the median turning angle (degrees) between successive control-point steps of the first
  layer's strokes, at control points in the flattest 30 % of the photo (gradient magnitude of the
  luminance blurred with sigma R/2, R the first radius);
- ``lower``: the largest share, over the later layers, of the pixels a layer covers that end up lower
  than before it (``LayerStats.lowered``);
- ``s``: seconds of painting (warm, in this process).

    python benchmarks/bench_paint_quality.py
    python benchmarks/bench_paint_quality.py --photos astronaut --styles impressionist
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

HELD_OUT = ("astronaut", "rocket", "motorcycle")
TUNED = ("coffee", "chelsea")
STYLES = ("impressionist", "expressionist", "colorist-wash", "pointillist")


def load_photo(name: str, max_side: int = 600) -> np.ndarray:
    """A scikit-image sample photo as uint8 (H, W, 3), longest side ``max_side``."""
    from PIL import Image

    try:
        import skimage
    except ImportError:
        sys.exit("bench_paint_quality needs scikit-image for its photos: python3 -m pip install scikit-image")
    file = {"motorcycle": "motorcycle_left.png", "rocket": "rocket.jpg"}.get(name, f"{name}.png")
    with Image.open(Path(skimage.__file__).parent / "data" / file) as im:
        im = im.convert("RGB")
        k = max_side / max(im.size)
        if k < 1:
            im = im.resize((round(im.width * k), round(im.height * k)), Image.LANCZOS)
        return np.asarray(im)


def _gauss(img: np.ndarray, sigma: float) -> np.ndarray:
    from scipy.ndimage import gaussian_filter

    img = np.asarray(img, np.float64)
    return gaussian_filter(img, sigma=(sigma, sigma, 0) if img.ndim == 3 else sigma, mode="nearest")


def colour_error(painting: np.ndarray, photo: np.ndarray, sigma: float = 0.0) -> float:
    a, b = painting.astype(np.float64), photo.astype(np.float64)
    if sigma > 0:
        a, b = _gauss(a, sigma), _gauss(b, sigma)
    return float(np.linalg.norm(a - b, axis=2).mean())


def flat_turning(result, photo: np.ndarray) -> float:
    """Median turning angle (degrees) of first-layer strokes at control points in the flattest 30 %."""
    radius = result.params.radii[0]
    lum = _gauss(photo.astype(np.float64) @ np.array([0.30, 0.59, 0.11]), radius / 2)
    gy, gx = np.gradient(lum)
    mag = np.hypot(gx, gy)
    flat = mag <= np.quantile(mag, 0.30)
    h, w = mag.shape
    angles = []
    for batch, layer in ((b.strokes, b.layer) for b in result.batches):
        if layer != 0:
            continue
        for k in range(len(batch)):
            p = batch.points[k, : batch.count[k]].astype(np.float64)
            if len(p) < 3:
                continue
            d = np.diff(p, axis=0)
            a = np.arctan2(d[:, 1], d[:, 0])
            turn = np.abs((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)
            at = p[1:-1]
            r = np.clip(at[:, 1].astype(int), 0, h - 1)
            c = np.clip(at[:, 0].astype(int), 0, w - 1)
            angles.append(np.degrees(turn[flat[r, c]]))
    angles = np.concatenate(angles) if angles else np.zeros(0)
    return float(np.median(angles)) if angles.size else float("nan")


def measure(photo: np.ndarray, style: str) -> dict:
    from impasto.painter import paint

    t = time.perf_counter()
    r = paint(photo, style=style, seed=0)
    seconds = time.perf_counter() - t
    lowered = [s.lowered for s in r.stats[1:]]
    return {
        "err": colour_error(r.painting, photo), "err4": colour_error(r.painting, photo, 4.0),
        "strokes": r.stroke_count, "turn": flat_turning(r, photo),
        "lower": max(lowered) if lowered else 0.0, "seconds": seconds,
        "per_layer": [s.strokes for s in r.stats],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--photos", default=",".join(HELD_OUT + TUNED))
    ap.add_argument("--styles", default=",".join(STYLES))
    args = ap.parse_args(argv)

    from impasto.gl import get_context
    from impasto.painter import paint

    info = get_context().info
    print(f"renderer: {info['GL_RENDERER']}; CPU cores: {os.cpu_count()}")
    paint(np.full((64, 64, 3), 128, np.uint8))  # compile the shaders before timing
    print()
    print("| photo | set | style | err | err s4 | strokes (per layer) | turn deg | lower % | s |")
    print("|---|---|---|---:|---:|---|---:|---:|---:|")
    for name in args.photos.split(","):
        photo = load_photo(name)
        kind = "held out" if name in HELD_OUT else "tuned"
        for style in args.styles.split(","):
            m = measure(photo, style)
            layers = ", ".join(str(n) for n in m["per_layer"])
            print(f"| {name} {photo.shape[1]}x{photo.shape[0]} | {kind} | {style} | {m['err']:.1f} | {m['err4']:.1f} | "
                  f"{m['strokes']} ({layers}) | {m['turn']:.1f} | {100 * m['lower']:.1f} | {m['seconds']:.2f} |", flush=True)
    print()
    print("err: mean RGB distance painting-photo (0..441); err s4: the same after a sigma-4 blur of both;")
    print("turn: median turning angle of first-layer strokes in the flattest 30 % of the photo;")
    print("lower: the most, over later layers, of the pixels a layer covers that end up lower than before it.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
