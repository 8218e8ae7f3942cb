"""A painting laid down again from its record: strokes.json and params.json of an ``impasto paint`` folder.

:class:`Replay` paints the recorded strokes in their order onto one canvas, as many at a time as asked
(:meth:`Replay.advance`), so a film or a slider shows the painting as it grows without ever painting it
again from the first stroke. At scale 1 the replay gives the folder's ``painting.png`` and
``height.png`` bit for bit (the painter draws each stroke with :func:`~impasto.painter.record.lay_down`,
as the replay does, from the numbers strokes.json holds). At a scale ``k`` (:func:`repaint`) every
stroke's points, radius and pressure wave are ``k`` times larger on a canvas ``k`` times larger: the
painting for print, with its relief, without painting the photo anew. What cannot scale is the brush
texture: it is the same 256 x 64 texels per stroke whatever the stroke's size, so at a large scale
the bristle ridges are the same ridges, magnified (smoother than a brush of finer bristles would be).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..validate import check_number
from .brush import BRUSH_VARIANTS, brush_textures
from .layers import CANVAS_COLOR, LayerStats, Painting, finished
from .params import MAX_PAINT_PIXELS, PaintParams
from .record import FILL_ROUNDS, Batch, dried, lay_down, read_strokes, scaled

__all__ = ["Record", "read_record", "stroke_count", "Replay", "replay", "repaint", "MAX_SCALE"]

#: The largest scale :func:`repaint` takes.
MAX_SCALE = 16.0


@dataclass
class Record:
    """What a painting folder records of how it was painted: its parameters, size (width, height), number of
    layers, the strokes (:class:`~impasto.painter.record.Batch` es, in paint order) and the finished
    painting's height scale."""

    params: PaintParams
    size: tuple[int, int]
    layers: int
    batches: list[Batch]
    height_scale: float  # the finished painting's (params.json's)

    @property
    def stroke_count(self) -> int:
        return sum(len(b) for b in self.batches)


def read_record(folder) -> Record:
    """The :class:`Record` of the painting folder ``folder`` (its params.json and strokes.json), every
    stroke checked; a folder that records no strokes (a captured relief, a bare heightfield) is refused
    by name."""
    from ..folder import PARAMS_FILE, read_params

    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{str(folder)!r} is not a folder: give the folder 'impasto paint' wrote")
    data = read_params(folder)
    if data is None or not (folder / "strokes.json").exists():
        lacks = PARAMS_FILE if data is None else "strokes.json"
        raise InputError(f"folder {str(folder)!r} records no strokes (it lacks {lacks}): only a folder 'impasto paint' wrote "
                         "can be laid down again (a captured relief was never painted)")
    params_path = f"{str(folder / PARAMS_FILE)!r}"
    if not isinstance(data.get("params"), dict) or not isinstance(data.get("layers"), list) or not data["layers"]:
        raise InputError(f"{params_path} is not the params.json of an 'impasto paint' folder (it lacks params or layers)")
    try:
        params = PaintParams.from_dict(data["params"])
    except InputError as exc:
        raise InputError(f"{params_path}: params: {exc}") from None
    size = data.get("size")
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and v >= 1 for v in size)):
        raise InputError(f"{params_path}: size must be [width, height] in pixels; got {size!r}")
    w, h = size
    scale = data.get("height_scale")
    if not isinstance(scale, (int, float)) or isinstance(scale, bool) or not 0 <= scale < float("inf"):
        raise InputError(f"{params_path}: height_scale must be a number of object units, 0 or more; got {scale!r}")
    layers = len(data["layers"])
    batches = read_strokes(folder / "strokes.json", (w, h), layers, BRUSH_VARIANTS)
    return Record(params, (w, h), layers, batches, float(scale))


def stroke_count(folder) -> int | None:
    """How many strokes the painting folder ``folder`` says it records (its params.json's count, read without
    reading strokes.json: for a viewer's slider, which reads the record only once it is moved); None where
    it records none."""
    from ..folder import read_params

    folder = Path(folder)
    if not (folder / "strokes.json").is_file():
        return None
    try:
        count = (read_params(folder) or {}).get("strokes")
    except InputError:
        return None
    return count if type(count) is int and count > 0 else None


class Replay:
    """The strokes of ``record`` laid down again in order onto one canvas, ``scale`` times the painting's size.

    :meth:`advance` lays down strokes up to a count, :meth:`canvas` reads what is there; :meth:`painting`
    the finished :class:`~impasto.painter.Painting`. Use it as a context manager (it holds GPU memory).
    """

    def __init__(self, record: Record, scale: float = 1.0, ctx=None):
        from ..gl.canvas import StrokeCanvas

        scale = float(check_number("scale", scale, minimum=1, maximum=MAX_SCALE))
        w, h = record.size
        size = (round(w * scale), round(h * scale))
        if abs(size[0] - w * scale) > 1e-6 or abs(size[1] - h * scale) > 1e-6:
            raise InputError(f"scale must make whole pixels of the {w}x{h} painting; got {scale:g} ({w * scale:g}x{h * scale:g})")
        if size[0] * size[1] > MAX_PAINT_PIXELS:
            raise InputError(f"scale {scale:g} makes a {size[0]}x{size[1]} painting, over the painter's limit of "
                             f"{MAX_PAINT_PIXELS:,} pixels; give a smaller scale")
        self.record, self.scale, self.size = record, scale, size
        self.batches = record.batches if scale == 1 else [scaled(b, scale) for b in record.batches]
        self.total = record.stroke_count
        #: Strokes laid down so far.
        self.done = 0
        self._batch, self._within = 0, 0  # where the next stroke is: its batch, and its place in it
        self._seconds = [0.0] * record.layers
        self._canvas = StrokeCanvas(size, brush_textures(record.params.brush), background=CANVAS_COLOR, ctx=ctx)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
        return False

    def release(self) -> None:
        self._canvas.release()

    def advance(self, count: int, progress=None) -> None:
        """Lay down strokes until ``count`` (at most :attr:`total`) are down; ``progress(done)`` as they go."""
        count = min(int(count), self.total)
        params = self.record.params
        while self.done < count:
            b = self.batches[self._batch]
            t0 = time.perf_counter()
            if self._within == 0 and b.layer > 0 and (self._batch == 0 or self.batches[self._batch - 1].layer != b.layer):
                # a new layer lies on the paint of those before, dried (as the painter laid it)
                self._canvas.set_below(dried(self._canvas.read_height(), b.strokes.radius))
            hi = min(len(b), self._within + count - self.done)
            start = self.done - self._within
            lay_down(self._canvas, b, self._batch, self.record.layers + FILL_ROUNDS, relief=params.relief, buildup=params.buildup,
                     lo=self._within, hi=hi, progress=None if progress is None else (lambda done, s=start: progress(s + done)))
            self._seconds[b.layer] += time.perf_counter() - t0
            self.done += hi - self._within
            self._within = hi
            if hi == len(b):
                self._batch, self._within = self._batch + 1, 0

    def canvas(self) -> tuple[np.ndarray, np.ndarray]:
        """What is on the canvas now: colour and coverage (H, W, 4) 0..1, and heights (H, W) in pixels."""
        return self._canvas.read_color(), self._canvas.read_height()

    def surface(self) -> tuple[np.ndarray, np.ndarray]:
        """What is on the canvas now as a painting (H, W, 3) uint8 and heights in [0, 1] at the finished
        painting's height scale (the record's; 16-bit steps, as height.png holds them): what a film frame
        renders."""
        rgba, height = self.canvas()
        painting, normal, _, _ = finished(rgba, height, self.record.height_scale)
        return painting, normal

    def painting(self) -> Painting:
        """The painting as the strokes laid so far leave it (all of them: the folder's), with the
        record's parameters (brush radii in pixels scaled) and one :class:`LayerStats` a layer (its
        error against the photo is not known: None)."""
        rgba, height = self.canvas()
        painting, normal, scale, coverage = finished(rgba, height)
        params = self.record.params
        if params.radii_unit == "px" and self.scale != 1:
            params = params.replace(radii=tuple(r * self.scale for r in params.radii))
        counts = [0] * self.record.layers
        radii = [0.0] * self.record.layers
        for b in self.batches:
            counts[b.layer] += len(b)
            radii[b.layer] = b.strokes.radius
        stats = [LayerStats(radii[k], counts[k], self._seconds[k], None) for k in range(self.record.layers)]
        return Painting(painting, normal, scale, coverage, list(self.batches), params, stats)


def replay(folder, scale: float = 1.0, *, strokes: int | None = None, progress=None) -> Painting:
    """The painting folder ``folder`` laid down again from its strokes.json and params.json, ``scale`` times
    as large (:class:`Replay`); ``strokes``: only the first that many (default all); ``progress(done, total)``."""
    record = read_record(folder)
    with Replay(record, scale) as r:
        total = r.total if strokes is None else int(check_number("strokes", strokes, minimum=0, maximum=r.total, integer=True))
        r.advance(total, None if progress is None else (lambda done: progress(done, total)))
        return r.painting()


def repaint(folder, scale: float = 2.0, *, progress=None) -> Painting:
    """The painting of folder ``folder`` painted again ``scale`` times larger from its recorded strokes (no
    photo and no layer search: the strokes are known): the same strokes, in the same order, their points,
    radii and pressure waves scaled. Write it with :func:`impasto.folder.write_painting_folder`."""
    return replay(folder, scale, progress=progress)
