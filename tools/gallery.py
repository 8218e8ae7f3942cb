"""Remake the painter's pictures in docs/: the four styles on the bundled photo, and a face at 200 %.

    python tools/gallery.py docs                   # paint_styles.png, paint_face.png, paint_crop.png
    python tools/gallery.py /tmp/old --raw          # the paintings alone (to compare two versions)
    python tools/gallery.py docs --before /tmp/old  # also paint_before_after.png: photo | before | now

The face is scikit-image's ``astronaut`` (``pip install scikit-image``; held out: the painter was never
tuned on it). Previews are impasto's renderer under the folder preview's raking light.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image

STYLES = ("impressionist", "expressionist", "colorist-wash", "pointillist")
FACE = (slice(40, 240), slice(150, 350))  # rows, cols of the astronaut's face


def _face_photo() -> np.ndarray:
    import skimage

    with Image.open(Path(skimage.__file__).parent / "data" / "astronaut.png") as im:
        return np.asarray(im.convert("RGB"))


def _x2(a: np.ndarray) -> np.ndarray:
    return np.asarray(Image.fromarray(a).resize((a.shape[1] * 2, a.shape[0] * 2), Image.NEAREST))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--raw", action="store_true", help="write only the paintings (coffee_STYLE.png, face.png)")
    ap.add_argument("--before", type=Path, help="a folder written by --raw with an earlier version")
    args = ap.parse_args(argv)

    from impasto.folder import preview_image
    from impasto.painter import paint
    from impasto.samples import demo_photo

    def _preview(p):
        return preview_image(p.painting, p.height, p.height_scale)

    args.out.mkdir(parents=True, exist_ok=True)
    photo = demo_photo()
    face = _face_photo()
    painted = {s: paint(photo, style=s, seed=0) for s in STYLES}
    face_p = paint(face, style="impressionist", seed=0)
    if args.raw:
        for s, p in painted.items():
            Image.fromarray(p.painting).save(args.out / f"coffee_{s}.png")
        Image.fromarray(face_p.painting).save(args.out / "face.png")
        return 0
    # four styles: painting | raking-light preview, one row each
    rows = [np.concatenate([p.painting, _preview(p)], axis=1) for p in painted.values()]
    Image.fromarray(np.concatenate(rows, axis=0)).save(args.out / "paint_styles.png", optimize=True)
    # the bundled photo's impressionist painting at 100 %: photo | painting | preview
    imp = painted["impressionist"]
    Image.fromarray(np.concatenate([photo, imp.painting, _preview(imp)], axis=1)).save(args.out / "paint_crop.png", optimize=True)
    # a held-out face at 200 %: photo | painting | preview
    crop = lambda a: _x2(a[FACE])
    Image.fromarray(np.concatenate([crop(face), crop(face_p.painting), crop(_preview(face_p))], axis=1)).save(
        args.out / "paint_face.png", optimize=True)
    if args.before:
        old = lambda name: np.asarray(Image.open(args.before / name).convert("RGB"))
        top = np.concatenate([photo, old("coffee_impressionist.png"), imp.painting], axis=1)
        bottom = np.concatenate([crop(face), crop(old("face.png")), crop(face_p.painting)], axis=1)
        bottom = np.asarray(Image.fromarray(bottom).resize((top.shape[1], round(bottom.shape[0] * top.shape[1] / bottom.shape[1])),
                                                         Image.LANCZOS))
        Image.fromarray(np.concatenate([top, bottom], axis=0)).save(args.out / "paint_before_after.png", optimize=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
