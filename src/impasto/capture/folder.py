"""The painting folder of a capture: what ``impasto capture`` writes."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..folder import HEIGHT_FILE, PAINTING_FILE, PARAMS_FILE
from .fit import Capture, fit_method

#: The files of a captured painting folder (``impasto.folder``'s, with capture.json).
#: What ``impasto capture`` writes: a painting folder (:mod:`impasto.folder`) with the capture's own files.
CAPTURE_FILES = (PAINTING_FILE, HEIGHT_FILE, "normal.png", PARAMS_FILE, "capture.json", "confidence.png", "preview.png")




def capture_folder_contents(c: Capture, photos, *, height_scale: float | None = None,
                            lights_from: str | None = None) -> dict[str, bytes | str]:
    """The files of the painting folder of capture ``c`` (:data:`CAPTURE_FILES`, by name), encoded:
    ``painting.png`` (the albedo), ``height.png``, ``normal.png``, ``params.json`` (its height scale:
    ``height_scale`` if given, else the recovered one), ``capture.json`` (the photos, lights, their
    source ``lights_from`` (default: ``c.lights_from``), residuals, warnings), ``confidence.png`` and
    ``preview.png``; every other command takes the folder."""
    import json

    from .._version import __version__
    from ..heightfield import encode_normal_map
    from ..io import height_png_bytes, png_bytes
    from ..render import preview_image

    scale = height_scale if height_scale is not None else c.height_scale
    painting = c.painting
    params = {"impasto": __version__, "source": "capture", "size": [painting.shape[1], painting.shape[0]],
              "height_scale": scale, "midlevel": c.midlevel, "recovered_height_scale": c.height_scale,
              "method": fit_method(c.fit, c.keep_low_frequencies)}
    record = {"photos": [str(p) for p in photos], "lights": c.lights.tolist(), "lights_from": lights_from or c.lights_from,
              "sphere": None if c.sphere is None else [round(v, 3) for v in c.sphere],
              "residuals": [round(float(r), 6) for r in c.residuals], "excluded": [round(float(e), 4) for e in c.excluded],
              "shadowed": [round(float(e), 4) for e in c.shadowed], "highlighted": [round(float(e), 4) for e in c.highlighted],
              "gains": [round(float(g), 4) for g in c.gains], "fit": c.fit,
              "light_positions": None if c.light_positions is None else np.round(c.light_positions, 6).tolist(),
              "low_confidence_pixels": low_confidence_pixels(c), "colour_fitted": round(float(c.colour_fitted), 4),
              "warnings": c.warnings}
    return {PAINTING_FILE: png_bytes(painting), HEIGHT_FILE: height_png_bytes(c.height),
            "normal.png": png_bytes(encode_normal_map(c.normals, "opengl", 8)),
            PARAMS_FILE: json.dumps(params, indent=2), "capture.json": json.dumps(record, indent=2),
            "confidence.png": png_bytes(np.clip(np.rint(c.confidence * 255), 0, 255).astype(np.uint8)),
            "preview.png": png_bytes(preview_image(painting, c.height, scale))}


def low_confidence_pixels(c: Capture) -> int:
    """How many pixels of capture ``c`` have a confidence under 0.3 (``capture.json`` says it)."""
    return int((c.confidence < 0.3).sum())


def check_capture_folder(out_dir, photos) -> None:
    """Refuse an output folder that holds the photos themselves: its painting.png, normal.png and the rest
    would be taken for photos of the painting by the next capture of that folder."""
    folder = os.path.realpath(out_dir)
    for photo in photos:
        if isinstance(photo, (str, os.PathLike)) and os.path.dirname(os.path.realpath(photo)) == folder:
            raise InputError(f"output folder {str(out_dir)!r} holds the photos ({str(photo)!r}): the painting folder written "
                             "there would be taken for photos by the next capture; choose another folder")


def write_capture_folder(c: Capture, out_dir, photos, **options) -> list[Path]:
    """Write the painting folder of capture ``c`` into ``out_dir`` (made if missing; other files in it are
    kept), as a whole or not at all; returns the files. ``options``: :func:`capture_folder_contents`'s."""
    from ..outputs import Outputs

    check_capture_folder(out_dir, photos)
    with Outputs(inputs={"photo": [Path(p) for p in photos if isinstance(p, (str, os.PathLike))]}) as out:
        folder = out.folder(out_dir, owned=CAPTURE_FILES)
        return [out.write(folder / name, data) for name, data in capture_folder_contents(c, photos, **options).items()]
