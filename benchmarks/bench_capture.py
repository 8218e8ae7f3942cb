"""Photometric stereo: seconds for N photos of one size (normals, albedo, heights), beside the floor of
reading the same photos, and megapixel-images per second.

    python benchmarks/bench_capture.py [--photos 24] [--size 1224x816]

The photos are rendered once by impasto (the bundled photo painted, scaled, lit from N directions 15 to 60
degrees high, default material without ambient), with a shiny black sphere (a tenth of the height across)
drawn in a corner, and written as 8-bit PNGs and as JPEGs of quality 90 with 4:2:0 chroma (as cameras
save them); the capture reads them back, given the lights or finding them from the sphere.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--photos", type=int, default=24)
    ap.add_argument("--size", default="1224x816")
    args = ap.parse_args()
    w, h = map(int, args.size.split("x"))
    work = Path(tempfile.mkdtemp(prefix="impasto-bench-capture-"))
    try:
        _run(args, w, h, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _run(args, w, h, work: Path) -> None:
    import numpy as np
    from PIL import Image

    from impasto import Light, Material, RenderSettings
    from impasto.capture import capture, read_photo, write_lp
    from impasto.cli import main as cli
    from impasto.folder import resolve_inputs
    from impasto.gl import Renderer
    from impasto.samples import demo_photo_path

    cli(["paint", str(demo_photo_path()), "-o", str(work / "painted"), "--no-preview"])
    inputs = resolve_inputs(work / "painted")
    painting = np.asarray(Image.fromarray(inputs.painting).resize((w, h), Image.LANCZOS))
    height = np.asarray(Image.fromarray(inputs.height).resize((w, h), Image.BICUBIC), np.float32)
    r = Renderer(painting, height)
    radius = h / 20
    cx, cy = w - 2 * radius, h - 2 * radius
    yy, xx = np.mgrid[0:h, 0:w]
    nx, ny = (xx + 0.5 - cx) / radius, -(yy + 0.5 - cy) / radius
    disc = nx * nx + ny * ny < 1
    normal = np.stack([nx, ny, np.sqrt(np.clip(1 - nx * nx - ny * ny, 0, 1))], -1)[disc]
    names, lights = [], []
    for k in range(args.photos):
        L = Light.raking(360.0 * k / args.photos, 15.0 + 45.0 * ((k * 7) % args.photos) / max(1, args.photos - 1))
        img = r.render(RenderSettings(mode="normal", height_scale=inputs.height_scale, light=L, samples=1,
                                      material=Material(ambient=0.0)))
        half = (np.asarray(L.direction) + [0, 0, 1]) / np.linalg.norm(np.asarray(L.direction) + [0, 0, 1])
        shine = 0.05 * np.clip(normal @ L.direction, 0, 1) + np.clip(normal @ half, 0, 1) ** 400
        img[disc] = np.clip(np.rint(255 * np.clip(shine, 0, 1) ** (1 / 2.2)), 0, 255).astype(np.uint8)[:, None]
        Image.fromarray(img).save(work / f"p{k:02d}.png")
        Image.fromarray(img).save(work / f"p{k:02d}.jpg", quality=90, subsampling=2)
        names.append(work / f"p{k:02d}.png")
        lights.append(L.direction)
    r.release()
    write_lp(work / "lights.lp", names, lights)

    def timed(work):
        t = time.perf_counter()
        result = work()
        return time.perf_counter() - t, result

    jpegs = [p.with_suffix(".jpg") for p in names]
    floor, _ = timed(lambda: [read_photo(p) for p in names])
    seconds, _ = timed(lambda: capture(names, np.array(lights)))
    luminance, _ = timed(lambda: capture(names, np.array(lights), dichromatic=False))
    auto, found = timed(lambda: capture(names))
    jpeg_floor, _ = timed(lambda: [read_photo(p) for p in jpegs])
    jpeg_seconds, _ = timed(lambda: capture(jpegs, np.array(lights)))
    err = np.degrees(np.arccos(np.clip((found.lights * np.array(lights)).sum(1), -1, 1))).max()
    mp = args.photos * w * h / 1e6
    print(f"machine: {os.cpu_count()} cores")
    print()
    print(f"| {args.photos} photos of {w}x{h} ({w * h / 1e6:.2f} MP) | seconds | megapixel-images / s |")
    print("|:---|---:|---:|")
    print(f"| reading the photos (floor) | {floor:.2f} | {mp / floor:.1f} |")
    print(f"| capture: normals, albedo, heights (each photo decoded once) | {seconds:.2f} | {mp / seconds:.1f} |")
    print(f"| the same, every pixel fitted on luminance (dichromatic off) | {luminance:.2f} | {mp / luminance:.1f} |")
    print(f"| the same, the lights from the sphere it finds (worst light {err:.1f} degrees off) | {auto:.2f} | {mp / auto:.1f} |")
    print(f"| reading the JPEGs (floor) | {jpeg_floor:.2f} | {mp / jpeg_floor:.1f} |")
    print(f"| capture from the JPEGs (luminance, highlights told by colour) | {jpeg_seconds:.2f} | {mp / jpeg_seconds:.1f} |")
    print()
    print(f"sphere: true {cx:.1f},{cy:.1f},{radius:.1f}; found " + ",".join(f"{v:.1f}" for v in found.sphere))


if __name__ == "__main__":
    main()
