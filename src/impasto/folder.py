"""The painting folder: what ``impasto paint`` writes, and everything that reads one back.

Files: ``painting.png`` (sRGB), ``height.png`` (16-bit grey, h in [0, 1]), ``normal.png`` (OpenGL
convention, at the painting's own height scale), ``strokes.json``, ``strokes.svg``, ``params.json``
and ``preview.png`` (the painting rendered by impasto's renderer under a raking light,
:func:`impasto.render.preview_image`).

Its one rule for readers: a folder gives its height scale. The ``params.json`` beside a
``height.png`` records the relief it was painted with, and every command that takes the folder (or
its ``height.png``) uses that scale unless one is given (:func:`choose_height_scale`); a heightfield from
elsewhere gets :data:`~impasto.scene.DEFAULT_HEIGHT_SCALE`.

The folder is written through :class:`impasto.outputs.Outputs`: it switches from the old painting to
the new one as a whole, and a failure leaves no half-written painting behind. Writing needs no OpenGL:
the preview is made by the caller (:func:`impasto.render.preview_image`) and handed in.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from ._version import __version__
from .errors import InputError
from .heightfield import normal_map
from .io import height_png_bytes, png_bytes, read_data_file, read_height, read_painting_mode
from .outputs import Outputs
from .painter.layers import CANVAS_COLOR
from .painter.params import COMPOSITING, JITTER_RULE, PaintParams
from .painter.record import strokes_json_text
from .painter.strokes import bspline_beziers
from .scene import DEFAULT_HEIGHT_SCALE
from .validate import as_height, as_painting, check_range

if TYPE_CHECKING:
    from .painter import Painting

__all__ = ["FOLDER_FILES", "PAINTING_FILE", "HEIGHT_FILE", "PARAMS_FILE", "Inputs", "is_painting_folder", "folder_inputs",
           "read_params", "recorded_height_scale", "choose_height_scale", "resolve_inputs", "input_paths", "paint_params_file",
           "write_painting_folder", "folder_contents"]

#: The two files every painting folder holds (painted or captured), and the one that records its height scale.
PAINTING_FILE, HEIGHT_FILE, PARAMS_FILE = "painting.png", "height.png", "params.json"
#: What ``impasto paint`` writes into a painting folder, in that order.
FOLDER_FILES = (PAINTING_FILE, HEIGHT_FILE, "normal.png", "strokes.json", "strokes.svg", PARAMS_FILE, "preview.png")


# ---------------------------------------------------------------------- reading


def folder_inputs(folder) -> tuple[Path, Path]:
    """The painting and heightfield files of the painting folder ``folder``, or an error naming what it lacks."""
    folder = Path(folder)
    painting, height = folder / PAINTING_FILE, folder / HEIGHT_FILE
    missing = [x.name for x in (painting, height) if not x.exists()]
    if missing:
        raise InputError(f"folder {str(folder)!r} is not an impasto painting folder: it lacks {', '.join(missing)}")
    return painting, height


def is_painting_folder(path) -> bool:
    """Whether ``path`` is a folder holding a painting and its heightfield (painted or captured)."""
    path = Path(path)
    return (path / PAINTING_FILE).is_file() and (path / HEIGHT_FILE).is_file()


def read_params(folder) -> dict | None:
    """The ``params.json`` of a painting folder, or None if it has none."""
    path = Path(folder) / PARAMS_FILE
    if not path.exists():
        return None
    return read_data_file(path, "painting folder file")


def recorded_height_scale(height) -> tuple[float | None, str | None]:
    """The height scale that the ``params.json`` beside a painting folder's ``height.png`` records (the
    relief it was painted with) and that file's path; (None, None) for other heightfields (and arrays)."""
    if not isinstance(height, (str, os.PathLike)) or Path(height).name != HEIGHT_FILE:
        return None, None
    folder = Path(height).parent
    params = read_params(folder)
    scale = params.get("height_scale") if params else None
    if scale is None:
        return None, None
    where = str(folder / PARAMS_FILE)
    return check_range(f"height_scale in {where!r}", scale, "height_scale", minimum=0), where


def choose_height_scale(given: float | None, recorded: float | None) -> float:
    """The folder rule: the height scale ``given``, else the one the folder ``recorded``, else the default."""
    return given if given is not None else recorded if recorded is not None else DEFAULT_HEIGHT_SCALE


@dataclass(frozen=True)
class Inputs:
    """The painting and heightfield a render starts from, with where they came from."""

    painting: np.ndarray
    height: np.ndarray
    painting_name: str
    height_name: str
    height_scale: float | None = None  # from a painting folder's params.json, if it gives one
    height_scale_source: str | None = None  # that params.json
    warnings: tuple[str, ...] = ()  # likely mistakes that are not errors: swapped files, another aspect


def resolve_inputs(painting, height=None) -> Inputs:
    """Turn the user's painting/height arguments into arrays.

    ``painting`` and ``height`` may be paths or arrays; when ``painting`` is a folder written by
    ``impasto paint`` and ``height`` is None, its ``painting.png`` and ``height.png`` are used. The
    height scale a painting folder's ``params.json`` records is returned with them, also when its
    ``height.png`` is given as a file.
    """
    is_path = isinstance(painting, (str, os.PathLike))
    if height is None:
        if is_path and Path(painting).is_dir():
            painting, height = folder_inputs(painting)
        elif is_path and not Path(painting).exists():
            raise InputError(f"painting file or folder {str(painting)!r} does not exist")
        else:
            hint = ""
            if is_path and (Path(painting).parent / HEIGHT_FILE).is_file():
                hint = f" (its folder {str(Path(painting).parent)!r} has a height.png: give the folder instead)"
            raise InputError("a heightfield is needed: give PAINTING HEIGHT, or a folder written by 'impasto paint'" + hint)
    mode = None
    if isinstance(painting, (str, os.PathLike)):
        (p_arr, mode), p_name = read_painting_mode(Path(painting), "painting"), str(painting)
    else:
        p_arr, p_name = as_painting(painting), "painting array"
    if isinstance(height, (str, os.PathLike)):
        try:
            h_arr, h_name = read_height(height), str(height)
        except InputError as exc:
            if mode in _HEIGHT_MODES:  # a colour image refused as heights, after a grey one taken as the painting
                raise InputError(f"{exc}; the painting {str(painting)!r} looks like a heightfield ({mode}): "
                                 "are PAINTING and HEIGHT swapped?") from None
            raise
    else:
        h_arr, h_name = as_height(height), "height array"
    scale, source = recorded_height_scale(height)
    return Inputs(p_arr, h_arr, p_name, h_name, scale, source, _likely_mistakes(painting, mode, p_arr, h_arr))


#: Pillow modes of 16-bit and float images: what heightfields are, and paintings are not.
_HEIGHT_MODES = ("I;16", "I;16B", "I;16L", "I", "F")


def _likely_mistakes(painting, mode: str | None, p_arr: np.ndarray, h_arr: np.ndarray) -> tuple[str, ...]:
    """Warnings for inputs that are probably not what the user meant: a painting file that looks like a
    heightfield (16-bit or float, or named so), and a heightfield of another aspect than the painting."""
    notes = []
    if isinstance(painting, (str, os.PathLike)):
        path = Path(painting)
        named = path.stem.lower() in ("height", "heightfield", "heights")
        if mode in _HEIGHT_MODES or named:
            notes.append(f"the painting {str(path)!r} looks like a heightfield ({mode}{', named ' + path.name if named else ''}): "
                         "are PAINTING and HEIGHT swapped?")
    (ph, pw), (hh, hw) = p_arr.shape[:2], h_arr.shape
    if abs((pw / ph) / (hw / hh) - 1.0) > 0.01 and abs(round(hw * ph / hh) - pw) > 1:
        notes.append(f"the heightfield is {hw}x{hh} and the painting {pw}x{ph}: their aspects differ "
                     f"({hw / hh:.3g} vs {pw / ph:.3g}), so the relief is stretched to the painting")
    return tuple(notes)


def input_paths(painting, height=None) -> dict[str, list[Path]]:
    """The files a command reads for ``painting``/``height`` (paths, arrays or a painting folder), by
    role, for :class:`impasto.outputs.Outputs` to refuse an output that would overwrite one."""
    roles: dict[str, list[Path]] = {}
    if isinstance(painting, (str, os.PathLike)):
        p = Path(painting)
        if height is None and p.is_dir():
            roles["painting"] = [p / PAINTING_FILE]
            roles["heightfield"] = [p / HEIGHT_FILE]
            roles["painting's params"] = [p / PARAMS_FILE]
        else:
            roles["painting"] = [p]
    if isinstance(height, (str, os.PathLike)):
        roles["heightfield"] = [Path(height)]
    return roles


def paint_params_file(path) -> "PaintParams":
    """The paint parameters of an earlier painting, from its ``params.json`` or its folder (``--params``)."""
    given = Path(path)
    path = given / PARAMS_FILE if given.is_dir() else given
    data = read_data_file(path, "--params file")
    if not isinstance(data.get("params"), dict):
        raise InputError(f"--params {str(given)!r} is not the params.json of an 'impasto paint' folder")
    return PaintParams.from_dict(data["params"])


# ---------------------------------------------------------------------- writing


def _svg_chunks(strokes, chunk: int = 4096):
    """A layer's strokes a chunk at a time, each padded only to its own longest stroke."""
    for lo in range(0, len(strokes), chunk):
        yield strokes.take(slice(lo, lo + chunk))


def _strokes_svg(p: "Painting") -> str:
    """The strokes as SVG paths, in paint order. Coordinates are integers in tenths of a pixel (the
    viewBox is ten times the image), which keeps the file small and quick to write."""
    h, w = p.painting.shape[:2]
    bg = "rgb({},{},{})".format(*CANVAS_COLOR)
    alpha = p.params.alpha
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {10 * w} {10 * h}">',
        "<!-- impasto paint strokes: coordinates in tenths of a pixel; each stroke is a clamped uniform cubic "
        "B-spline written as Bezier segments -->",
        f'<rect width="{10 * w}" height="{10 * h}" fill="{bg}"/>',
        '<g fill="none" stroke-linecap="round" stroke-linejoin="round">',
    ]
    op = "" if alpha >= 1 else f' stroke-opacity="{alpha:g}"'
    fop = "" if alpha >= 1 else f' fill-opacity="{alpha:g}"'
    paths: dict[int, str] = {}  # one format string per span count: a stroke is formatted in one step
    for batch in (part for b in p.batches for part in _svg_chunks(b.strokes)):
        r10 = f"{10 * batch.radius:g}"
        width = f"{20 * batch.radius:g}"
        colors = np.clip(np.rint(batch.color), 0, 255).astype(int).tolist()
        bez = np.rint(10 * bspline_beziers(batch.points)).astype(np.int64)  # (S, spans, 4, 2)
        # per stroke: the start point, then each span's three further control points, x y each
        flat = np.concatenate([bez[:, 0, 0], bez[:, :, 1:].reshape(len(bez), -1)], axis=1).tolist()
        for k, n in enumerate(batch.count.tolist()):
            rgb = "rgb({},{},{})".format(*colors[k])
            if n == 1:
                x, y = flat[k][:2]
                out.append(f'<circle cx="{x}" cy="{y}" r="{r10}" fill="{rgb}" stroke="none"{fop}/>')
                continue
            fmt = paths.get(n)
            if fmt is None:
                fmt = paths[n] = "M%d,%d" + "C%d,%d %d,%d %d,%d" * (n + 1)
            d = fmt % tuple(flat[k][: 2 + 6 * (n + 1)])
            out.append(f'<path d="{d}" stroke="{rgb}" stroke-width="{width}"{op}/>')
    out.append("</g></svg>")
    return "\n".join(out) + "\n"


def _params_json(p: "Painting", source: str) -> dict:
    h, w = p.painting.shape[:2]
    return {
        "impasto": __version__,
        "source": source,
        "size": [w, h],
        "params": p.params.to_dict(),
        "height_scale": p.height_scale,
        "strokes": p.stroke_count,
        "layers": [{"radius": s.radius, "strokes": s.strokes, "seconds": round(s.seconds, 4),
                    "mean_error": None if s.error is None else round(s.error, 3)} for s in p.stats],
        "canvas_color": list(CANVAS_COLOR),
        "compositing": COMPOSITING,
        "jitter": JITTER_RULE,
    }


def folder_contents(p: "Painting", *, source: str = "array",
                    preview: "np.ndarray | Callable[[], np.ndarray] | None" = None) -> dict[str, bytes | str]:
    """The files of the folder for painting ``p``, by name (:data:`FOLDER_FILES`, in that order;
    without ``preview.png`` if ``preview`` is None), encoded and ready to write.

    ``preview`` is ``preview.png``'s picture, (H, W, 3) uint8, or a function that makes it (such as
    ``lambda: impasto.render.preview_image(p.painting, p.height, p.height_scale)``): called on this thread (the one
    with the OpenGL context) while
    worker threads encode the other files. Nothing here touches OpenGL itself.
    """
    import concurrent.futures

    def normal_png():
        return png_bytes(normal_map(p.height, max(p.height_scale, 0.0), "central", "opengl", 8))

    # zlib releases the GIL, and llvmpipe's draw of a preview leaves time for the strokes' formatting
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        jobs = {PAINTING_FILE: pool.submit(png_bytes, p.painting), HEIGHT_FILE: pool.submit(height_png_bytes, p.height),
                "normal.png": pool.submit(normal_png),
                "strokes.json": pool.submit(strokes_json_text, p.batches, (p.painting.shape[1], p.painting.shape[0]), p.params.brush),
                "strokes.svg": pool.submit(_strokes_svg, p),
                PARAMS_FILE: pool.submit(lambda: json.dumps(_params_json(p, source), indent=2))}
        if preview is not None:
            jobs["preview.png"] = pool.submit(png_bytes, preview() if callable(preview) else preview)
        files = {name: job.result() for name, job in jobs.items()}
    return files


def write_painting_folder(p: "Painting", out_dir, *, source: str = "array",
                          preview: "np.ndarray | Callable[[], np.ndarray] | None" = None,
                          outputs: Outputs | None = None) -> list[Path]:
    """Write the folder of :data:`FOLDER_FILES` for painting ``p``; returns the files, in that order.

    ``preview``: as for :func:`folder_contents` (None: no ``preview.png``). The folder switches to the
    new painting as a whole (:class:`impasto.outputs.Outputs`): files of other names in it are kept,
    files of those names that are not written (``preview.png`` without a preview) are gone.
    ``outputs``: the open :class:`~impasto.outputs.Outputs` of a command that registered ``out_dir``
    before its work (so a folder that cannot be written is said before a painting is made), which
    commits it with the rest; None: written here, at once.
    """
    if outputs is not None:
        return [outputs.write(Path(out_dir) / name, data) for name, data in folder_contents(p, source=source, preview=preview).items()]
    with Outputs() as out:
        return write_painting_folder(p, out.folder(out_dir, owned=FOLDER_FILES), source=source, preview=preview, outputs=out)
