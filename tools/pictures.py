"""Remake every picture in docs/, and record what each was made from in docs/pictures.json.

    python tools/pictures.py            # the stale ones (all are made, about 20 s; needs scikit-image and xvfb)
    python tools/pictures.py --all      # replace every one
    python tools/pictures.py --check    # only say which are stale (what tests/test_docs.py asserts)

Each picture is listed in :data:`PICTURES` with the files it is made from. ``docs/pictures.json`` holds,
for each, a hash of those files as they were when it was made (Python by its syntax tree without
docstrings, so a comment or a docstring changes nothing; everything else by its bytes) and the hash of
the picture written. A test recomputes both: a picture whose inputs have changed since, or that is not
the file this script wrote, is stale, and the test says to run this script.

The pictures:

- the demo's own renders (``impasto demo``): ``render_oblique.png``, ``fig3.png``, ``fig4.png``,
  ``contact_sheet.png`` (the paper's figures on the bundled photo's painting);
- the painter's: ``paint_crop.png`` (photo | painting | raking-light preview), ``paint_styles.png`` (the
  four styles), ``paint_face.png`` (scikit-image's ``astronaut``, a face the painter was never tuned on,
  at 200 %);
- ``viewer.png``: the viewer's window with its settings panel, under Xvfb.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
RECORD = DOCS / "pictures.json"

_PAINTER = ["src/impasto/painter/*.py", "src/impasto/gl/canvas.py", "src/impasto/shaders/stroke.*", "src/impasto/data/*.png"]
_RENDERER = ["src/impasto/gl/*.py", "src/impasto/shaders/*", "src/impasto/shaders/*/*", "src/impasto/render.py",
             "src/impasto/scene.py", "src/impasto/camera.py", "src/impasto/mesh.py", "src/impasto/heightfield.py",
             "src/impasto/color.py", "src/impasto/folder.py", "tools/pictures.py"]
#: Each picture in docs/ and the files (globs, from the repository's root) it is made from.
PICTURES = {
    "render_oblique.png": _PAINTER + _RENDERER + ["src/impasto/demo.py"],
    "fig3.png": _PAINTER + _RENDERER + ["src/impasto/figures.py", "src/impasto/demo.py"],
    "fig4.png": _PAINTER + _RENDERER + ["src/impasto/figures.py", "src/impasto/demo.py"],
    "contact_sheet.png": _PAINTER + _RENDERER + ["src/impasto/figures.py", "src/impasto/demo.py"],
    "paint_crop.png": _PAINTER + _RENDERER,
    "paint_styles.png": _PAINTER + _RENDERER,
    "paint_face.png": _PAINTER + _RENDERER,
    "viewer.png": _PAINTER + _RENDERER + ["src/impasto/viewer.py", "src/impasto/navigation.py"],
}
STYLES = ("impressionist", "expressionist", "colorist-wash", "pointillist")
FACE = (slice(40, 240), slice(150, 350))  # rows, cols of the astronaut's face
VIEWER_SIZE = (1280, 720)


def _code(path: Path) -> bytes:
    """What of ``path`` can change a picture: a Python file's syntax tree less its docstrings, else its bytes."""
    if path.suffix != ".py":
        return path.read_bytes()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


def inputs_hash(name: str) -> str:
    """The hash of the files picture ``name`` is made from, as they are now."""
    files = sorted({p for pattern in PICTURES[name] for p in ROOT.glob(pattern) if p.is_file()})
    digest = hashlib.sha256()
    for p in files:
        digest.update(p.relative_to(ROOT).as_posix().encode() + b"\0" + hashlib.sha256(_code(p)).digest())
    return digest.hexdigest()


def file_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def stale() -> list[str]:
    """The pictures whose record does not match: inputs changed since they were made, or not the file made."""
    record = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    out = []
    for name in PICTURES:
        entry = record.get(name, {})
        path = DOCS / name
        if not path.exists() or entry.get("inputs") != inputs_hash(name) or entry.get("sha256") != file_hash(path):
            out.append(name)
    return out


# ---------------------------------------------------------------------- making them


def _x2(a):
    import numpy as np
    from PIL import Image

    return np.asarray(Image.fromarray(a).resize((a.shape[1] * 2, a.shape[0] * 2), Image.NEAREST))


def _face_photo():
    import numpy as np
    import skimage
    from PIL import Image

    with Image.open(Path(skimage.__file__).parent / "data" / "astronaut.png") as im:
        return np.asarray(im.convert("RGB"))


def _save(img, path: Path) -> None:
    from PIL import Image

    Image.fromarray(img).save(path, optimize=True)


def make_painter_pictures(out: Path) -> None:
    import numpy as np

    from impasto.painter import paint
    from impasto.render import preview_image
    from impasto.samples import demo_photo

    def preview(p):
        return preview_image(p.painting, p.height, p.height_scale)

    photo = demo_photo()
    painted = {s: paint(photo, style=s, seed=0) for s in STYLES}
    _save(np.concatenate([np.concatenate([p.painting, preview(p)], axis=1) for p in painted.values()], axis=0),
          out / "paint_styles.png")
    imp = painted["impressionist"]
    _save(np.concatenate([photo, imp.painting, preview(imp)], axis=1), out / "paint_crop.png")
    face = _face_photo()
    face_p = paint(face, style="impressionist", seed=0)
    crop = lambda a: _x2(a[FACE])  # noqa: E731
    _save(np.concatenate([crop(face), crop(face_p.painting), crop(preview(face_p))], axis=1), out / "paint_face.png")


def make_demo_pictures(out: Path, work: Path) -> Path:
    from impasto.cli import main

    folder = work / "demo"
    if main(["demo", "-o", str(folder)]) != 0:
        raise SystemExit("impasto demo failed")
    for name in ("render_oblique.png", "fig3.png", "fig4.png", "contact_sheet.png"):
        shutil.copyfile(folder / name, out / name)
    return folder


def viewer_shot(folder: Path, target: Path) -> None:
    """The viewer's window, settings panel shown, on the demo's painting (run under an X display)."""
    from impasto.folder import resolve_inputs
    from impasto.scene import Camera, RenderSettings
    from impasto.viewer import Viewer

    inputs = resolve_inputs(folder)
    start = RenderSettings(camera=Camera("oblique"), height_scale=inputs.height_scale, samples=1)
    v = Viewer(inputs.painting, inputs.height, start, size=VIEWER_SIZE, panel=True)
    for _ in range(4):
        v.frame()
    _save(v.read_screen(), target)
    v.pool.shutdown()
    v.renderer.release()
    v.wnd.destroy()


def make_viewer_picture(out: Path, folder: Path) -> None:
    w, h = VIEWER_SIZE
    subprocess.run(["xvfb-run", "-a", "-s", f"-screen 0 {w}x{h}x24", sys.executable, __file__, "--viewer-shot",
                    str(folder), str(out / "viewer.png")], check=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only list the stale pictures (exit 1 if any)")
    ap.add_argument("--all", action="store_true", help="replace every picture, not only the stale ones")
    ap.add_argument("--viewer-shot", nargs=2, metavar=("FOLDER", "PNG"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.viewer_shot:
        viewer_shot(Path(args.viewer_shot[0]), Path(args.viewer_shot[1]))
        return 0
    if args.check:
        names = stale()
        print("\n".join(f"stale: docs/{n}" for n in names) or "every picture in docs/ is up to date")
        return 1 if names else 0
    with tempfile.TemporaryDirectory(prefix="impasto-pictures-") as tmp:
        work = Path(tmp)
        made = work / "docs"
        made.mkdir()
        folder = make_demo_pictures(made, work)
        make_painter_pictures(made)
        make_viewer_picture(made, folder)
        replace = set(PICTURES) if args.all else set(stale())  # (the viewer's shows its frame time: it differs each run)
        record = json.loads(RECORD.read_text()) if RECORD.exists() else {}
        for name in PICTURES:
            if name in replace:
                shutil.copyfile(made / name, DOCS / name)
                record[name] = {"inputs": inputs_hash(name), "sha256": file_hash(DOCS / name)}
    RECORD.write_text(json.dumps({name: record[name] for name in PICTURES}, indent=2) + "\n")
    print(f"wrote {len(replace)} picture(s) to {DOCS}: {', '.join(sorted(replace)) or 'none was stale'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
