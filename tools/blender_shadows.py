"""Cross-check impasto's shadows against an independent path tracer: Blender's Cycles rendering impasto's
own glTF export, lighting only, under a low sun.

Blender runs as a Python module in its own virtual environment (bpy pins numpy 1.26):

    python3 -m venv /tmp/bpyenv && /tmp/bpyenv/bin/pip install bpy==5.0.1
    python tools/blender_shadows.py --blender-python /tmp/bpyenv/bin/python [--painting DIR] [--elevations 12,25]

For each sun elevation: the painting folder (default: the bundled photo painted at 600x400, seed 0) is
exported with a white base colour, Cycles renders it on the CPU with an orthographic front camera, a sun
lamp (no ambient light, diffuse only: the principled BSDF's specular off) and the Standard view
transform; impasto renders the same view with ``--blend 0`` (lighting only), ambient and specular 0, with
shadows off, on (marched, as ``impasto render`` does) and on from the horizon map (as the viewer and
films do once the light has moved enough). Both are blurred by about a pixel (the two renderers filter pixels differently) and
compared by correlation over the painting. A table is printed; the images are left in ``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from blender_scene import SCENE

BLENDER_SCRIPT = SCENE + r"""
for mat in bpy.data.materials:
    if mat.use_nodes:
        for node in mat.node_tree.nodes:
            if node.type == "BSDF_PRINCIPLED":
                node.inputs["Specular IOR Level"].default_value = 0.0  # diffuse only, as impasto's side
light = to_blender(job["light"]).normalized()
sun = bpy.data.lights.new("sun", "SUN")
sun.energy = job["energy"]
sun.angle = math.radians(job["light_size"])
lamp = bpy.data.objects.new("sun", sun)
lamp.rotation_euler = (-light).to_track_quat("-Z", "Y").to_euler()
scene.collection.objects.link(lamp)
scene.render.filepath = job["out"]
bpy.ops.render.render(write_still=True)
"""


def _blur(img: np.ndarray, sigma: float = 1.0) -> np.ndarray:
    from impasto.painter.strokes import gaussian_blur_1d

    return gaussian_blur_1d(gaussian_blur_1d(img.astype(np.float64), sigma, 0), sigma, 1)


def _grey(path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("L"), np.float64)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blender-python", required=True, help="the python of a venv with bpy installed")
    ap.add_argument("--painting", help="a painting folder (default: the bundled photo, painted)")
    ap.add_argument("--elevations", default="12,25", help="sun elevations in degrees")
    ap.add_argument("--azimuth", type=float, default=135.0)
    ap.add_argument("--samples", type=int, default=64, help="Cycles samples per pixel")
    ap.add_argument("--out", default=None, help="folder for the images (default: a temporary one)")
    args = ap.parse_args()

    from impasto.cli import main as impasto
    from impasto.io import read_painting

    out = Path(args.out or tempfile.mkdtemp(prefix="impasto-blender-"))
    out.mkdir(parents=True, exist_ok=True)
    folder = Path(args.painting) if args.painting else out / "painted"
    if not args.painting:
        from impasto.samples import demo_photo_path

        impasto(["paint", str(demo_photo_path()), "-o", str(folder), "--seed", "0", "--no-preview"])
    h, w = read_painting(folder / "painting.png").shape[:2]
    white = out / "white"
    white.mkdir(exist_ok=True)
    from PIL import Image

    Image.fromarray(np.full((h, w, 3), 255, np.uint8)).save(white / "painting.png")
    (white / "height.png").write_bytes((folder / "height.png").read_bytes())
    (white / "params.json").write_bytes((folder / "params.json").read_bytes())
    glb = out / "white.glb"
    impasto(["export", str(white), "-o", str(glb), "--grid", "256"])
    mask = np.ones((h, w), bool)
    mask[:3, :] = mask[-3:, :] = mask[:, :3] = mask[:, -3:] = False  # the edges: the two renderers' borders differ

    import impasto as impasto_api
    from impasto.folder import resolve_inputs
    from impasto.gl import Renderer

    inputs = resolve_inputs(white)
    looked_up = Renderer(inputs.painting, inputs.height, horizons=True)
    rows = []
    for elevation in (float(e) for e in args.elevations.split(",")):
        az, el = math.radians(args.azimuth), math.radians(elevation)
        light = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
        cycles = out / f"cycles_{elevation:g}.png"
        job = {"glb": str(glb), "out": str(cycles), "size": [w, h], "samples": args.samples, "light": light,
               "energy": 2.0, "light_size": 0.5, "ortho_scale": max(w / h, 1.0)}
        subprocess.run([args.blender_python, "-c", BLENDER_SCRIPT, json.dumps(job)], check=True,
                       stdout=subprocess.DEVNULL)
        ref = _blur(_grey(cycles))
        scores = {}
        for shadows in ("off", "on"):
            mine = out / f"impasto_{elevation:g}_{shadows}.png"
            impasto(["render", str(white), "-o", str(mine), "--blend", "0", "--ambient", "0", "--specular", "0,0,0",
                     "--light-azimuth", str(args.azimuth), "--light-elevation", str(elevation), "--shadows", shadows,
                     "--light-size", "0.5", "--occlusion", "off", "--camera", "top"])
            a = _blur(_grey(mine))
            scores[shadows] = float(np.corrcoef(a[mask], ref[mask])[0, 1])
        # the same view with the shadows looked up in the horizon map (what the viewer and films use)
        settings = impasto_api.build_settings(
            blend=0.0, ambient=0.0, specular=(0.0, 0.0, 0.0), light_azimuth=args.azimuth, light_elevation=elevation,
            shadows=True, light_size=0.5, occlusion=False, camera="top", size=(w, h), height_scale=inputs.height_scale)
        mine = out / f"impasto_{elevation:g}_horizon_map.png"
        Image.fromarray(looked_up.render(settings)).save(mine)
        a = _blur(_grey(mine))
        scores["map"] = float(np.corrcoef(a[mask], ref[mask])[0, 1])
        rows.append((elevation, scores["off"], scores["on"], scores["map"]))
    looked_up.release()
    print(f"| sun elevation | correlation with Cycles, shadows off | shadows on (marched) | from the horizon map |   (images in {out})")
    print("|---:|---:|---:|---:|")
    for elevation, off, on, looked in rows:
        print(f"| {elevation:g} deg | {off:.3f} | {on:.3f} | {looked:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
