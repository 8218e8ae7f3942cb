"""Cross-check ``impasto capture`` on photos impasto did not make: Blender's Cycles photographs impasto's
glTF export of a painting under one sun per photo, and the capture's normals and heights are compared
with the painting's own.

Blender runs as a Python module in its own virtual environment (bpy pins numpy 1.26):

    python3 -m venv /tmp/bpyenv && /tmp/bpyenv/bin/pip install bpy==5.0.1
    python tools/blender_capture.py --blender-python /tmp/bpyenv/bin/python [--photo PHOTO | --painting DIR]
        [--photos 12] [--roughness 0.4] [--samples 16] [--seed 0] [--light-distance D] [--brighter]
        [--one-side] [--out DIR]

The painting (default: scikit-image's ``chelsea`` photo painted, seed 0) is exported as glTF (the
displaced grid with its normal map and colours); Cycles renders it on the CPU with an orthographic front
camera, its Principled BSDF at ``--roughness`` (specular as imported: IOR 1.5), in the dark, lit by one
sun per photo (``--photos`` of them at random azimuths, or with ``--one-side`` within half a turn, and 25
to 60 degrees high; with ``--light-distance D``, point lights D painting heights from the centre in those
directions instead) and a few samples (noise), with the Standard view transform and an exposure that
clips only the highlights. Each photo is kept as the PNG Cycles writes and beside it as a JPEG of quality
90 with 4:2:0 chroma, as cameras save them; two photos are made 1.5 times brighter with ``--brighter``.

For each set the capture's normals are compared with the painting's (mean angle over the interior, as
they are and with both blurred by about a pixel: Cycles' pixel filter blurs finer detail), and its heights
with the painting's (correlation as they are and with the best plane taken out of each). A table is
printed; the photos are left in ``--out``.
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
                node.inputs["Roughness"].default_value = job["roughness"]
                node.inputs["Metallic"].default_value = 0.0
for k, shot in enumerate(job["shots"]):
    if job["distance"]:
        lamp_data = bpy.data.lights.new(f"point{k}", "POINT")
        lamp_data.energy = shot["energy"]
        lamp_data.shadow_soft_size = 0.01
        lamp = bpy.data.objects.new(f"point{k}", lamp_data)
        lamp.location = to_blender([job["distance"] * c for c in shot["light"]])
    else:
        lamp_data = bpy.data.lights.new(f"sun{k}", "SUN")
        lamp_data.energy = shot["energy"]
        lamp_data.angle = math.radians(0.5)
        lamp = bpy.data.objects.new(f"sun{k}", lamp_data)
        lamp.rotation_euler = (-to_blender(shot["light"]).normalized()).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(lamp)
    scene.render.filepath = shot["out"]
    bpy.ops.render.render(write_still=True)
    bpy.data.objects.remove(lamp)
"""


def _default_painting(out: Path) -> Path:
    from impasto.cli import main as impasto

    try:
        from skimage import data
    except ImportError:
        sys.exit("the default painting is scikit-image's chelsea photo: pip install scikit-image, or give --photo or --painting")
    from PIL import Image

    photo = out / "chelsea.png"
    Image.fromarray(data.chelsea()).save(photo)
    folder = out / "painted"
    impasto(["paint", str(photo), "-o", str(folder), "--seed", "0", "--no-preview"])
    return folder


def _jpeg(path: Path, quality: int = 90) -> Path:
    """The photo at ``path`` saved beside it as a camera saves it: JPEG, 4:2:0 chroma."""
    from PIL import Image

    out = path.with_suffix(".jpg")
    with Image.open(path) as im:
        im.convert("RGB").save(out, "JPEG", quality=quality, subsampling=2)
    return out


def _blurred(n: np.ndarray) -> np.ndarray:
    k = np.array([0.25, 0.5, 0.25])
    p = np.pad(n, ((1, 1), (1, 1), (0, 0)), mode="edge")
    p = k[0] * p[:-2] + k[1] * p[1:-1] + k[2] * p[2:]
    p = k[0] * p[:, :-2] + k[1] * p[:, 1:-1] + k[2] * p[:, 2:]
    return p / np.linalg.norm(p, axis=-1, keepdims=True)


def _deplaned(z: np.ndarray) -> np.ndarray:
    yy, xx = np.mgrid[0:z.shape[0], 0:z.shape[1]]
    a = np.stack([xx.ravel(), yy.ravel(), np.ones(xx.size)], 1).astype(np.float64)
    coef, *_ = np.linalg.lstsq(a, z.ravel(), rcond=None)
    return z.ravel() - a @ coef


def scores(c, true_normals: np.ndarray, true_z: np.ndarray, border: int = 8) -> dict:
    """A capture ``c`` against the painting: mean normal angle (as is, and both blurred by a pixel) and
    height correlation (as is, and with the best plane out of each), over the interior."""
    inner = (slice(border, -border), slice(border, -border))
    angle = lambda a, b: float(np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))[inner].mean())  # noqa: E731
    z = (c.height_scale * (c.height - c.midlevel))[inner].astype(np.float64)
    t = true_z[inner].astype(np.float64)
    return {"normals": angle(c.normals, true_normals), "blurred": angle(_blurred(c.normals), _blurred(true_normals)),
            "heights": float(np.corrcoef(z.ravel(), t.ravel())[0, 1]),
            "heights, plane out": float(np.corrcoef(_deplaned(z), _deplaned(t))[0, 1])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blender-python", required=True, help="the python of a venv with bpy installed")
    ap.add_argument("--photo", help="a photo to paint and capture (default: scikit-image's chelsea)")
    ap.add_argument("--painting", help="a painting folder instead of a photo")
    ap.add_argument("--photos", type=int, default=12)
    ap.add_argument("--roughness", type=float, default=0.4)
    ap.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel")
    ap.add_argument("--seed", type=int, default=0, help="the lights' and the noise's seed")
    ap.add_argument("--exposure", type=float, default=0.0, help="Blender's exposure, in stops")
    ap.add_argument("--light-distance", type=float, default=0.0,
                    help="point lights this many painting heights from the centre (default: suns)")
    ap.add_argument("--brighter", action="store_true", help="make two of the photos 1.5 times brighter")
    ap.add_argument("--one-side", action="store_true",
                    help="the lights from one side only (azimuths within half a turn), as a hand-held light is moved")
    ap.add_argument("--out", default=None, help="folder for the photos (default: a temporary one)")
    args = ap.parse_args()

    from impasto.capture import capture
    from impasto.cli import main as impasto
    from impasto.folder import resolve_inputs
    from impasto.heightfield import DEFAULT_NORMAL_FILTER, normals
    from impasto.io import read_painting

    out = Path(args.out or tempfile.mkdtemp(prefix="impasto-blender-capture-"))
    out.mkdir(parents=True, exist_ok=True)
    if args.painting:
        folder = Path(args.painting)
    elif args.photo:
        folder = out / "painted"
        impasto(["paint", args.photo, "-o", str(folder), "--seed", "0", "--no-preview"])
    else:
        folder = _default_painting(out)
    inputs = resolve_inputs(folder)
    h, w = inputs.painting.shape[:2]
    glb = out / "painting.glb"
    impasto(["export", str(folder), "-o", str(glb), "--grid", str(min(512, h))])

    rng = np.random.default_rng(args.seed)
    azimuths, elevations = rng.uniform(0, 180 if args.one_side else 360, args.photos), rng.uniform(25, 60, args.photos)
    shots, lights = [], []
    for k, (az, el) in enumerate(zip(np.radians(azimuths), np.radians(elevations))):
        light = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
        # a sun's strength is irradiance (W/m^2); a point light's power gives the same at the painting's centre
        sun = 3.0 * (1.5 if args.brighter and k in (1, 4) else 1.0)
        energy = sun * 4 * math.pi * args.light_distance ** 2 if args.light_distance else sun
        shots.append({"light": light, "energy": energy, "out": str(out / f"cycles_{k:02d}.png")})
        lights.append(light)
    job = {"glb": str(glb), "shots": shots, "size": [w, h], "samples": args.samples, "seed": args.seed,
           "roughness": args.roughness, "exposure": args.exposure, "ortho_scale": max(w / h, 1.0),
           "distance": args.light_distance}
    subprocess.run([args.blender_python, "-c", BLENDER_SCRIPT, json.dumps(job)], check=True, stdout=subprocess.DEVNULL)

    true_normals = normals(inputs.height, inputs.height_scale, DEFAULT_NORMAL_FILTER)
    true_z = inputs.height_scale * inputs.height
    pngs = [Path(s["out"]) for s in shots]
    jpegs = [_jpeg(p) for p in pngs]
    clipped = float(np.mean([np.mean(read_painting(p).max(axis=2) >= 255) for p in pngs]))
    options = {"light_distance": args.light_distance} if args.light_distance else {}
    rows = []
    for name, photos, more in (("PNG", pngs, {}), ("JPEG q90 4:2:0", jpegs, {}),
                               ("JPEG q90 4:2:0, --dichromatic off", jpegs, {"dichromatic": False})):
        c = capture(photos, np.array(lights), **options, **more)
        rows.append((name, scores(c, true_normals, true_z)))
    print(f"{args.photos} Cycles photos of {folder} ({w}x{h}), roughness {args.roughness:g}, {args.samples} samples, "
          f"{'point lights at %g' % args.light_distance if args.light_distance else 'suns'}"
          f"{', two photos 1.5x brighter' if args.brighter else ''}{', lights from one side' if args.one_side else ''}; "
          f"{clipped:.2%} of pixels clipped; photos in {out}")
    print("| photos | normals (deg) | both blurred 1 px | heights | heights, plane out |")
    print("|---|---:|---:|---:|---:|")
    for name, s in rows:
        print(f"| {name} | {s['normals']:.2f} | {s['blurred']:.2f} | {s['heights']:.3f} | {s['heights, plane out']:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
