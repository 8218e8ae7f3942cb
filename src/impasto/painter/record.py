"""The record of a painting: every stroke as it was laid down, in ``strokes.json``, enough to lay it down again.

A :class:`Batch` is the strokes the painter sends to the canvas at once (a layer, or a round of the first
layer's gap-closing strokes), each with everything that decides its paint: its control points, colour,
opacity and radius, and its brush: the texture variant, the side it is laid (``mirror``), its paint
load and the phase and period of the pressure wave along it. :func:`lay_down` draws strokes of a batch
onto a :class:`~impasto.gl.canvas.StrokeCanvas`; the painter draws with it, and so does a replay
(:mod:`impasto.painter.replay`), which is why a replay gives the painting bit for bit.

What ``strokes.json`` keeps is rounded (points to 0.01 px, colours to 0.1, the brush's numbers to
:data:`DECIMALS`), and the painter rounds each stroke so (:func:`rounded`) *before* it paints it: the
file holds exactly what was painted. :func:`strokes_json_text` writes the file, :func:`read_strokes`
reads it back and checks every stroke, naming the first that is wrong.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import decimal_strings, read_text_file
from .ribbons import ribbon_chunks
from .strokes import StrokeLayer, blurred

__all__ = ["Batch", "DECIMALS", "PRESSURE", "STROKES_FORMAT", "MAX_POINTS", "rounded", "scaled", "lay_down", "dried",
           "strokes_json_text", "read_strokes", "max_strokes"]

#: The amplitude of the pressure wave along a stroke (relief x (1 +- this)).
PRESSURE = 0.2
#: Decimals strokes.json keeps of each number of a stroke (the painter paints them so rounded).
DECIMALS = {"points": 2, "color": 1, "load": 4, "phase": 4, "period": 2}
#: strokes.json's format: 2 records each stroke's brush too (a file without it cannot be replayed).
STROKES_FORMAT = 2
#: The most control points a stroke may have (``max_length`` is at most 1000 steps after the first).
MAX_POINTS = 1001
#: Rounds of gap-closing strokes the first layer may get after its first batch (the painter's).
FILL_ROUNDS = 8


@dataclass
class Batch:
    """Strokes composited onto the canvas at once, in paint order.

    strokes : the strokes (their points, count, colour sRGB 0..255 and radius)
    layer : the layer (0 = the largest brush)
    fill : gap-closing strokes (the first layer's later rounds): they lie at the layer's full base height
    variant : (S,) int32 brush texture variant; mirror : (S,) float32, +-1 (the side the texture is laid)
    load : (S,) paint load (relief x load); phase, period : (S,) the pressure wave along the stroke,
        ``1 + PRESSURE sin(phase + 2 pi s / period)`` at arc length ``s`` (px)
    opacity : (S,) float, each stroke's opacity (the painter's ``alpha``)
    """

    strokes: StrokeLayer
    layer: int
    fill: bool
    variant: np.ndarray
    mirror: np.ndarray
    load: np.ndarray
    phase: np.ndarray
    period: np.ndarray
    opacity: np.ndarray

    def __len__(self) -> int:
        return len(self.strokes)


def _round(values, decimals: int, dtype) -> np.ndarray:
    # what strokes.json writes (decimal_strings rounds so) and a reader parses back: float64 k / 10**d
    return np.round(np.asarray(values, np.float64), decimals).astype(dtype)


def rounded(batch: Batch) -> Batch:
    """``batch`` with every number as strokes.json keeps it (:data:`DECIMALS`): what is painted is what is written."""
    d = DECIMALS
    s = batch.strokes
    strokes = StrokeLayer(_round(s.points, d["points"], np.float32), s.count, _round(s.color, d["color"], np.float32), s.radius)
    return dataclasses.replace(batch, strokes=strokes, load=_round(batch.load, d["load"], np.float64),
                               phase=_round(batch.phase, d["phase"], np.float64),
                               period=_round(batch.period, d["period"], np.float64))


def scaled(batch: Batch, k: float) -> Batch:
    """``batch`` on a canvas ``k`` times larger: points, radius and the pressure wave's period times ``k``
    (rounded again, so that the larger painting's strokes.json holds what it was painted with)."""
    s = batch.strokes
    strokes = StrokeLayer(s.points.astype(np.float64) * k, s.count, s.color, s.radius * k)
    return rounded(dataclasses.replace(batch, strokes=strokes, period=batch.period * k))


def dried(height: np.ndarray, radius: float) -> np.ndarray:
    """The paint a layer of brush ``radius`` lies on: the heights (px) of the layers before, their valleys
    narrower than the brush bridged (``max(h, blur(h, R / 2))``)."""
    return np.maximum(height, blurred(height, 0.5 * radius))


def lay_down(canvas, batch: Batch, index: int, batches: int, *, relief: float, buildup: float, lo: int = 0,
             hi: int | None = None, progress=None) -> None:
    """Composite strokes ``lo:hi`` of ``batch`` onto ``canvas`` (a :class:`~impasto.gl.canvas.StrokeCanvas`).

    ``index`` is the batch's place among at most ``batches`` (it draws in depth slice ``index``, nearer than
    every batch before it); ``relief`` and ``buildup`` are the painter's. A batch drawn in pieces, in
    order, gives the same bits as drawn whole. Within a layer, base heights rise with paint order to
    ``buildup x relief x R``, so a stroke laid over a neighbour of its layer shows its edge as a step;
    gap-closing strokes lie at the full base.
    """
    s = len(batch)
    hi = s if hi is None else min(int(hi), s)
    if hi <= lo:
        return
    thickness = relief * batch.strokes.radius
    fraction = np.ones(s) if batch.fill else np.arange(s) / s
    base = buildup * thickness * fraction
    near, far = 1.0 - (index + 1) / batches, 1.0 - index / batches
    depth = far - (far - near) * (np.arange(s) + 1) / (s + 1)
    part = slice(lo, hi)
    canvas.draw(batch.strokes.take(part), ribbon_chunks, alpha=batch.opacity[part], depth=depth[part], base=base[part],
                thickness=(thickness * batch.load)[part], variant=batch.variant[part].astype(np.float32),
                mirror=batch.mirror[part], phase=batch.phase[part], frequency=1.0 / batch.period[part], pressure=PRESSURE,
                progress=None if progress is None else (lambda done: progress(lo + done)))


# ---------------------------------------------------------------------- strokes.json

#: Strokes formatted at once by :func:`strokes_json_text` (its temporary strings stay a few MB).
_JSON_CHUNK = 2048


def _header(size: tuple[int, int], brush: str) -> dict:
    return {
        "format": STROKES_FORMAT,
        "width": int(size[0]),
        "height": int(size[1]),
        "coordinates": "image pixels: x to the right, y down, origin at the top-left corner of the image",
        "color": "sRGB 0..255",
        "curve": "clamped uniform cubic B-spline through the control points, radius in pixels, round caps",
        "brush": brush,
        "pressure": f"relief x (1 + {PRESSURE} sin(pressure_phase + 2 pi s / pressure_period)), s the arc length in pixels",
        "batches": "strokes sent to the canvas at once; a layer's batches after its first close gaps and lie at its full base",
    }


def strokes_json_text(batches: list[Batch], size: tuple[int, int], brush: str) -> str:
    """strokes.json's text for ``batches`` of a ``size`` = (width, height) painting with brush preset ``brush``:
    a header and every stroke (order, layer, batch, radius, colour, opacity, brush variant, mirror, load,
    pressure phase and period, points) in paint order. It is the text ``json.dumps(..., separators=(",", ":"))``
    gives for that dict, character for character (a test compares them), several times faster: the
    numbers come from tables, a chunk of strokes at a time."""
    d = DECIMALS
    parts = []
    order = 0
    for index, batch in enumerate(batches):
        layer = batch.strokes
        fixed = f'"layer":{batch.layer},"batch":{index},"radius":{json.dumps(layer.radius)},'
        for first in range(0, len(batch), _JSON_CHUNK):  # a chunk at a time: the strings of a whole batch are big
            part = slice(first, first + _JSON_CHUNK)
            pts = decimal_strings(layer.take(part).points, d["points"])  # padded to the chunk's longest stroke only
            pairs = ("[" + pts[..., 0] + "," + pts[..., 1] + "]").tolist()  # (strokes, L) of "[x,y]"
            cols = decimal_strings(layer.color[part], d["color"]).tolist()
            loads = decimal_strings(batch.load[part], d["load"]).tolist()
            phases = decimal_strings(batch.phase[part], d["phase"]).tolist()
            periods = decimal_strings(batch.period[part], d["period"]).tolist()
            variants = batch.variant[part].tolist()
            mirrors = batch.mirror[part].tolist()
            opacities = batch.opacity[part].tolist()
            for k, n in enumerate(layer.count[part].tolist()):
                points = ",".join(pairs[k][:n])
                c = cols[k]
                parts.append(f'{{"order":{order},{fixed}"color":[{c[0]},{c[1]},{c[2]}],"opacity":{json.dumps(float(opacities[k]))},'
                             f'"brush_variant":{int(variants[k])},"mirror":{int(mirrors[k])},"load":{loads[k]},'
                             f'"pressure_phase":{phases[k]},"pressure_period":{periods[k]},"points":[{points}]}}')
                order += 1
    head = _header(size, brush)
    return json.dumps(head, separators=(",", ":"))[:-1] + ',"strokes":[' + ",".join(parts) + "]}"


def max_strokes(size: tuple[int, int], layers: int) -> int:
    """The most strokes a painting of ``size`` pixels and ``layers`` layers can have: a stroke a pixel for each
    layer and each of the first layer's gap-closing rounds (the finest grid is a pixel)."""
    return int(size[0]) * int(size[1]) * (int(layers) + FILL_ROUNDS)


#: The largest strokes.json read, in bytes (a 36-megapixel painting's is a few hundred MB).
MAX_STROKES_FILE = 2_000_000_000
_FIELDS = ("order", "layer", "batch", "radius", "color", "opacity", "brush_variant", "mirror", "load",
           "pressure_phase", "pressure_period", "points")


#: The types a number of strokes.json parses to (a JSON true or false is not one).
_NUMBERS = (int, float)


def _number(value) -> bool:
    return type(value) in _NUMBERS


def read_strokes(path, size: tuple[int, int], layers: int, variants: int) -> list[Batch]:
    """The batches recorded in the strokes.json at ``path`` of a painting of ``size`` = (width, height) pixels
    with ``layers`` layers (its params.json's) and a brush of ``variants`` texture variants, every stroke
    checked: an error names the file, the first stroke that is wrong, what it holds and what was expected."""
    path = Path(path)
    name = f"strokes file {str(path)!r}"
    if not path.exists():
        raise InputError(f"{name} does not exist: a folder of 'impasto paint' holds one (a captured relief has no strokes)")
    text = read_text_file(path, "strokes file", MAX_STROKES_FILE)  # a regular file (a pipe or /dev/zero is refused)
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{name} is not valid JSON: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("strokes"), list):
        raise InputError(f"{name} must hold an object with a list of strokes")
    if data.get("format") != STROKES_FORMAT:
        raise InputError(f"{name} does not record its strokes' brushes (it has no \"format\": {STROKES_FORMAT}): it was written "
                         "by an older impasto; paint the photo again to replay it")
    w, h = int(size[0]), int(size[1])
    if (data.get("width"), data.get("height")) != (w, h):
        raise InputError(f"{name} is for a {data.get('width')}x{data.get('height')} painting; its params.json says {w}x{h}")
    strokes = data["strokes"]
    most = max_strokes(size, layers)
    if len(strokes) > most:
        raise InputError(f"{name} holds {len(strokes):,} strokes; a {w}x{h} painting of {layers} layers holds at most {most:,}")
    if not strokes:
        raise InputError(f"{name} holds no strokes")
    batches: list[Batch] = []
    rows: list[dict] = []

    def close():
        if rows:
            batches.append(_batch(rows, len(batches) > 0 and batches[-1].layer == rows[0]["layer"]))
            rows.clear()

    for i, s in enumerate(strokes):
        what = f"{name}: stroke {i}"
        _check_stroke(s, i, what, layers, variants, w, h)
        if rows and s["batch"] != rows[0]["batch"]:
            if s["batch"] != rows[0]["batch"] + 1:
                raise InputError(f"{what} is in batch {s['batch']}, after batch {rows[0]['batch']}; batches go 0, 1, 2, ... in order")
            if s["layer"] < rows[0]["layer"]:
                raise InputError(f"{what} is in layer {s['layer']}, after layer {rows[0]['layer']}; layers go in order")
            close()
        elif rows and (s["layer"], s["radius"]) != (rows[0]["layer"], rows[0]["radius"]):
            raise InputError(f"{what} has layer {s['layer']} and radius {s['radius']}, but its batch {s['batch']} has layer "
                             f"{rows[0]['layer']} and radius {rows[0]['radius']}")
        elif not rows and s["batch"] != len(batches):
            raise InputError(f"{what} is in batch {s['batch']}; expected batch {len(batches)} (batches go 0, 1, 2, ... in order)")
        rows.append(s)
    close()
    return batches


def _check_stroke(s, i: int, what: str, layers: int, variants: int, w: int, h: int) -> None:
    """The fields of stroke ``i``, their types and ranges, and its points."""
    if not isinstance(s, dict):
        raise InputError(f"{what} must be an object; got {type(s).__name__}")
    missing = [f for f in _FIELDS if f not in s]
    if missing:
        raise InputError(f"{what} lacks {', '.join(repr(m) for m in missing)}")

    def bad(field, expected):
        raise InputError(f"{what}: {field} must be {expected}; got {_short(s[field])}")

    if s["order"] != i or not isinstance(s["order"], int):
        bad("order", f"{i} (strokes are listed in paint order)")
    for field, top in (("layer", layers - 1), ("batch", layers + FILL_ROUNDS - 1), ("brush_variant", variants - 1)):
        if not isinstance(s[field], int) or isinstance(s[field], bool) or not 0 <= s[field] <= top:
            bad(field, f"a whole number from 0 to {top}")
    side = max(w, h)
    if not _number(s["radius"]) or not 0.5 <= s["radius"] <= side:
        bad("radius", f"a number of pixels from 0.5 to {side} (the painting's longer side)")
    color = s["color"]
    if not (isinstance(color, list) and len(color) == 3 and all(_number(c) and 0 <= c <= 255 for c in color)):
        bad("color", "three numbers from 0 to 255 (sRGB)")
    if not _number(s["opacity"]) or not 0 < s["opacity"] <= 1:
        bad("opacity", "a number in (0, 1]")
    if s["mirror"] not in (-1, 1) or isinstance(s["mirror"], bool):
        bad("mirror", "1 or -1")
    if not _number(s["load"]) or not 0 <= s["load"] <= 100:
        bad("load", "a number from 0 to 100")
    if not _number(s["pressure_phase"]) or not abs(s["pressure_phase"]) <= 1e6:  # (NaN and infinities fail)
        bad("pressure_phase", "a finite number of radians")
    if not _number(s["pressure_period"]) or not 0.01 <= s["pressure_period"] <= 1e9:
        bad("pressure_period", "a number of pixels from 0.01 to 1e9")
    points = s["points"]
    if not isinstance(points, list) or not 1 <= len(points) <= MAX_POINTS:
        bad("points", f"a list of 1 to {MAX_POINTS} points [x, y]")
    x0, x1, y0, y1 = -w, 2 * w, -h, 2 * h  # (NaN fails the range too; a huge integer is compared exactly)
    for p in points:
        if (type(p) is not list or len(p) != 2 or type(p[0]) not in _NUMBERS or type(p[1]) not in _NUMBERS
                or not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1)):
            _bad_point(p, what, w, h)


def _bad_point(p, what: str, w: int, h: int):
    """The error for a point that is no ``[x, y]`` of two finite numbers, or lies far outside the painting."""
    if type(p) is list and len(p) == 2 and all(type(v) in _NUMBERS and (type(v) is int or math.isfinite(v)) for v in p):
        raise InputError(f"{what}: point {_short(p)} lies far outside the {w}x{h} painting")
    raise InputError(f"{what}: each point must be [x, y], two finite numbers of pixels; got {_short(p)}")


def _short(value) -> str:
    """``repr(value)`` cut to a line (a hostile file's number may have thousands of digits)."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _batch(rows: list[dict], fill: bool) -> Batch:
    n = max(len(r["points"]) for r in rows)
    count = np.array([len(r["points"]) for r in rows], np.int32)
    points = np.empty((len(rows), n, 2), np.float32)  # each value as float64 parses it, then rounded to float32
    for k, r in enumerate(rows):
        pts = r["points"]
        points[k, : len(pts)] = np.array(pts, np.float64)
        points[k, len(pts):] = points[k, len(pts) - 1]  # rows past count repeat the last point
    strokes = StrokeLayer(points, count, np.array([r["color"] for r in rows], np.float64).astype(np.float32),
                          float(rows[0]["radius"]))

    def column(field, dtype):
        return np.array([r[field] for r in rows], dtype)

    return Batch(strokes, int(rows[0]["layer"]), fill, column("brush_variant", np.int32), column("mirror", np.float32),
                 column("load", np.float64), column("pressure_phase", np.float64), column("pressure_period", np.float64),
                 column("opacity", np.float64))
