"""Photo in, painting and heightfield out: Hertzmann's layered painter (1998) with paint texture (2002).

For each brush radius R, largest first:

1. the reference is the photo blurred (in float) with sigma = ``blur * R``; strokes follow its edges
   through a smoothed orientation field (:class:`~impasto.painter.strokes.DirectionField`), so flat
   areas get long, calm strokes that follow the nearest forms instead of the noise;
2. over a grid of step g = ``grid * R``, every cell whose mean colour error against the canvas exceeds
   the layer's threshold (:func:`layer_threshold`: T as Hertzmann's code applies it, stricter for finer
   layers) starts a stroke at its worst pixel (the first layer: every cell, at a random pixel);
3. the strokes are traced against the canvas (:func:`~impasto.painter.strokes.trace_strokes`): they stop
   where the canvas already matches (the paper), where the reference departs from their colour by more
   than the threshold (so first-layer strokes do not overshoot edges), and before turning more than
   40 degrees; each is painted with the mean reference colour under it, jittered, in shuffled order;
4. after the first layer, cells with a pixel no stroke reached get more strokes until none is left.

Heights: each stroke carries the brush's opacity and height maps, its own bristle layout (variant and
side), paint load and a slow pressure wave along it, composited "over" the canvas as
:data:`~impasto.painter.params.COMPOSITING` says: a stroke hidden under later ones of its layer leaves no
relief, as in Hertzmann (2002), and paint builds up bounded by the number of layers, not of strokes.
"""

from __future__ import annotations

import concurrent.futures
import time
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from ..errors import InputError
from ..io import height_16bit, read_painting, scaled_down
from ..validate import as_height, as_painting
from .brush import brush_textures
from .params import DEFAULT_STYLE, MAX_PAINT_PIXELS, PaintParams, style_params
from .record import FILL_ROUNDS, Batch, dried, lay_down, rounded
from .strokes import DirectionField, blurred, jitter_colors, luminance_gradient, path_colors, place_strokes, trace_strokes

__all__ = ["paint", "Painting", "LayerStats", "MIN_PAINT_SIDE", "layer_threshold", "finished"]

#: The smallest photo side the painter takes, in pixels.
MIN_PAINT_SIDE = 4
#: Photos of at most this many pixels have their next layer prepared while a layer paints.
_LOOKAHEAD_PIXELS = 1_000_000
#: How much a stroke's paint load varies (its relief is multiplied by 1 +- this, uniformly per stroke).
_LOAD_SPREAD = 0.25
#: The most a stroke turns from its first step, degrees (see :func:`~impasto.painter.strokes.trace_strokes`).
_MAX_TURN = 40.0
#: The bare canvas (primed white) seen through translucent strokes.
CANVAS_COLOR = (246, 243, 236)


@dataclass
class LayerStats:
    """What one layer did: its radius, strokes (including gap-closing ones), seconds, and the mean colour
    distance (sRGB 0..255) between the canvas and the unblurred photo after it."""

    radius: float
    strokes: int
    seconds: float
    error: float | None  # None: not measured (a replay has no photo)
    lowered: float = 0.0  # of the pixels this layer covered, the share whose paint ended up lower than before it


def layer_threshold(threshold: float, step: int) -> float:
    """The mean error threshold of a layer whose grid step is ``step`` px: ``T (step / n)^2``, ``n = 2 floor(step / 2) + 1``.

    Hertzmann's own painter sums the error over the ``n x n`` pixels centred on a grid point and compares
    the sum with ``T step^2``; this is that rule as a mean, so ``T`` means what it means there (for
    T = 100 and steps 8, 4, 2: 79, 64, 44; odd steps keep T). Finer layers are held to a stricter
    threshold, and fine detail is kept. With relative radii the painter takes the step a layer has on a
    400-pixel side (:meth:`~impasto.painter.params.PaintParams.reference_radius`), so that the rule does
    not change with the photo's size.
    """
    n = 2 * (int(step) // 2) + 1
    return float(threshold) * (step / n) ** 2


#: Rows of the photo a layer's statistics take at a time (their temporaries stay small on a phone photo).
_STATS_ROWS = 256


def _distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The colour distance ``|a - b|`` of two (H, W, 3) images, (H, W) float32, a band of rows at a time."""
    out = np.empty(a.shape[:2], np.float32)
    for r0 in range(0, a.shape[0], _STATS_ROWS):
        rows = slice(r0, r0 + _STATS_ROWS)
        out[rows] = np.linalg.norm(a[rows] - b[rows], axis=2)
    return out


def _layer_errors(photo, rgba, height, before_rgba, before_height) -> tuple[float, float]:
    """A layer's :class:`LayerStats` ``error`` and ``lowered``: the mean colour distance between the canvas
    ``rgba`` (H, W, 4, 0..1) and ``photo`` (H, W, 3) uint8, and of the pixels the layer changed, the share
    it left lower than ``before_height`` (0 for the first layer, ``before_rgba`` None)."""
    total, covered, lowered = 0.0, 0, 0
    for r0 in range(0, photo.shape[0], _STATS_ROWS):
        rows = slice(r0, r0 + _STATS_ROWS)
        total += float(np.linalg.norm(photo[rows].astype(np.float32) - rgba[rows, :, :3] * 255.0, axis=2).sum(dtype=np.float64))
        if before_rgba is not None:
            changed = (np.abs(rgba[rows] - before_rgba[rows]).max(axis=2) > 1e-6) | (np.abs(height[rows] - before_height[rows]) > 1e-6)
            covered += int(np.count_nonzero(changed))
            lowered += int(np.count_nonzero(changed & (height[rows] < before_height[rows] - 1e-4)))
    return total / (photo.shape[0] * photo.shape[1]), lowered / max(1, covered)


class _LayerTrace(NamedTuple):
    """What every stroke of a layer is traced against."""

    ref: np.ndarray  # (H, W, 3) float32, the blurred photo, sRGB 0..255
    canvas: np.ndarray | None  # (H, W, 3) the canvas before the layer, sRGB 0..255; None: bare
    directions: DirectionField | None  # where strokes go; None for dots
    threshold: float  # the layer's threshold (layer_threshold)


@dataclass
class Painting:
    """The result of :func:`paint`.

    painting : (H, W, 3) uint8, sRGB
    height : (H, W) float32 in [0, 1], in steps of 1/65535 (what ``height.png`` holds); multiplied by
        ``height_scale`` it is the paint's height in
        object units (the painting is 1 unit tall)
    height_scale : float
    coverage : (H, W) float32, how much paint covers each pixel (1 = opaque; the bare canvas is 0)
    batches : the strokes as sent to the canvas, in paint order (:class:`~impasto.painter.record.Batch`:
        each stroke with its brush; what strokes.json records)
    params : the :class:`PaintParams` used
    stats : one :class:`LayerStats` per layer
    """

    painting: np.ndarray
    height: np.ndarray
    height_scale: float
    coverage: np.ndarray
    batches: list[Batch]
    params: PaintParams
    stats: list[LayerStats] = field(default_factory=list)

    @property
    def stroke_count(self) -> int:
        return sum(len(b) for b in self.batches)


def _load_photo(photo, max_side: int | None = None) -> np.ndarray:
    if isinstance(photo, np.ndarray):
        img, name = as_painting(photo, "photo"), "photo array"
    else:
        img, name = read_painting(photo, role="photo"), f"photo {str(photo)!r}"
    if max_side is not None:
        img = scaled_down(img, max_side)
    h, w = img.shape[:2]
    if min(h, w) < MIN_PAINT_SIDE:
        raise InputError(f"{name} is {w}x{h} pixels; painting needs at least {MIN_PAINT_SIDE}x{MIN_PAINT_SIDE}")
    if h * w > MAX_PAINT_PIXELS:
        raise InputError(f"{name} is {w}x{h} = {w * h:,} pixels, over the painter's limit of {MAX_PAINT_PIXELS:,} pixels; "
                         "scale it down first (--max-side)")
    return img


def paint(photo, style: str = DEFAULT_STYLE, seed: int | None = None, *, params: PaintParams | None = None,
          progress: Callable[[str, dict], None] | None = None, **overrides) -> Painting:
    """Paint ``photo`` with brush strokes and record the relief they leave.

    Parameters
    ----------
    photo : path or array_like
        Any image Pillow reads, or an array (H, W[, 3|4]); grey and RGBA are fine (RGBA is composited
        over white). At least 4x4 and at most :data:`~impasto.painter.params.MAX_PAINT_PIXELS` pixels.
    style : one of :data:`~impasto.painter.params.STYLES`
    seed : int, optional
        The random seed (default: the preset's, 0). The same seed gives the same painting, bit for bit.
    params : PaintParams, optional
        Every parameter at once (then ``style``, ``seed`` and ``overrides`` must be left out).
    progress : callable(event, info), optional
        Called with ``("prepare", info)`` as a layer's reference is made, ``("trace", info)`` as its strokes
        are traced, ``("strokes", info)`` as strokes are sent to the canvas and ``("layer", info)`` after
        each layer; ``info`` has ``layer`` (1-based), ``layers``, ``radius`` (pixels), ``strokes`` (so far
        in this layer) and, for ``"layer"``, ``seconds``.
    **overrides
        Any :class:`PaintParams` field, e.g. ``radii=(16, 8, 4)``, ``threshold=50``, ``relief=0.8``.

    Returns
    -------
    Painting
    """
    if params is None:
        params = style_params(style, seed=seed, **overrides)
    elif overrides or seed is not None:
        raise InputError("give either params or style/seed/overrides, not both")
    img = _load_photo(photo, params.max_side)
    with _Painter(img, params, progress) as painter:
        return painter.run()


class _Painter:
    """One painting in progress: the GPU canvas, the random stream and the strokes so far."""

    def __init__(self, img: np.ndarray, params: PaintParams, progress):
        from ..gl.canvas import StrokeCanvas

        self.img, self.params, self.progress = img, params, progress
        h, w = img.shape[:2]
        self.radii = params.pixel_radii(img.shape)
        self.rng = np.random.default_rng(params.seed)
        # each layer's reference and direction field are the photo's alone: they are made on a worker
        # thread one layer ahead (numpy releases the GIL), the first while the brush and canvas are made
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)
        # each layer's reference and directions, made one layer ahead (None once used, or when not ahead)
        self.jobs: list[concurrent.futures.Future | None] = [self.pool.submit(self._prepare, self.radii[0])]
        # ahead by one layer only where it costs little memory: making a direction field takes ~80 bytes a
        # pixel, which on a large photo would raise the painting's peak memory while a layer paints
        self.ahead = h * w <= _LOOKAHEAD_PIXELS
        try:
            self.canvas = StrokeCanvas((w, h), brush_textures(params.brush), background=CANVAS_COLOR)
        except BaseException:
            self.pool.shutdown(wait=False, cancel_futures=True)
            raise
        self.layers = len(self.radii)
        self.batches_max = self.layers + FILL_ROUNDS
        self.result = Painting(np.empty(0), np.empty(0), 0.0, np.empty(0), [], params)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.pool.shutdown(wait=False, cancel_futures=True)  # an error mid-painting leaves no work queued
        self.canvas.release()
        return False

    def _prepare(self, radius: float):
        """A layer's reference (the photo blurred) and the direction its strokes follow."""
        params = self.params
        ref = blurred(self.img, params.blur * radius)
        # (dots never move: no directions needed)
        directions = DirectionField(luminance_gradient(ref), radius) if params.max_length > 0 else None
        return ref, directions

    def _report(self, event: str, layer: int, strokes: int, **extra) -> None:
        if self.progress is not None:
            self.progress(event, {"layer": layer + 1, "layers": self.layers, "radius": self.radii[layer],
                                  "strokes": strokes, **extra})

    def run(self) -> Painting:
        params, canvas, rng, result = self.params, self.canvas, self.rng, self.result
        img = self.img
        h, w = h_w = img.shape[:2]
        rgba: np.ndarray | None = None  # the canvas read back after each layer
        height = np.zeros((h, w), np.float32)
        jobs = self.jobs
        for li, radius in enumerate(self.radii):
            t0 = time.perf_counter()
            self._report("prepare", li, 0)
            job = jobs[li]
            ref, directions = job.result() if job is not None else self._prepare(radius)
            self._report("trace", li, 0)
            if li + 1 < len(self.radii):  # one layer ahead, no more: its arrays are the size of the photo
                jobs.append(self.pool.submit(self._prepare, self.radii[li + 1]) if self.ahead else None)
            step = max(1, int(round(params.grid * radius)))
            # the threshold of the grid this layer has at the size its radii are given for (relative radii:
            # a 400-pixel side), so a phone photo is held to what its 600x400 copy is
            threshold = layer_threshold(params.threshold, max(1, int(round(params.grid * params.reference_radius(radius, h_w)))))
            if li == 0:
                canvas_rgb = None
                starts = place_strokes(None, step, threshold, rng, shape=(h, w))
            else:
                assert rgba is not None  # read after the first layer
                canvas_rgb = rgba[..., :3] * 255.0
                starts = place_strokes(_distance(ref, canvas_rgb), step, threshold, rng)
                # the layer below has dried: new paint lies on it, bridging its valleys narrower than the brush
                canvas.set_below(dried(height, radius))
            trace = _LayerTrace(ref, canvas_rgb, directions, threshold)
            count = self._batch(li, starts, radius, trace, 0)
            for round_ in range(1, FILL_ROUNDS + 1 if li == 0 else 1):
                # close the first layer's gaps: cells holding a pixel no stroke reached, on a finer grid each round
                need = canvas.read_color()[..., 3] < 0.5 * params.alpha
                if not need.any():
                    break
                starts = place_strokes(None, max(1, step >> (round_ - 1)), 0.0, rng, need=need)
                count += self._batch(li, starts, radius, trace, count, fill=True)
            before_rgba, before_height = rgba, height
            rgba, height = canvas.read_color(), canvas.read_height()
            err, lowered = _layer_errors(img, rgba, height, before_rgba, before_height)
            del before_rgba, before_height, canvas_rgb, trace, ref, directions  # a phone photo's canvas is 200 MB a copy
            result.stats.append(LayerStats(radius, count, time.perf_counter() - t0, err, lowered))
            self._report("layer", li, count, seconds=result.stats[-1].seconds)
            jobs[li] = None  # this layer's reference is done with
        assert rgba is not None  # there is at least one radius (PaintParams checks)
        result.painting, result.height, result.height_scale, result.coverage = finished(rgba, height)
        return result

    def _batch(self, layer: int, starts, radius, trace: "_LayerTrace", before: int, fill: bool = False) -> int:
        """Trace strokes from ``starts``, shuffle them and composite them; returns how many."""
        params, rng = self.params, self.rng
        if len(starts) == 0:
            return 0
        ref = trace.ref
        h, w = ref.shape[:2]
        c = np.clip(starts[:, 0].astype(np.int64), 0, w - 1)
        r = np.clip(starts[:, 1].astype(np.int64), 0, h - 1)
        # traced with the reference colour where it starts; painted with the mean colour under its path,
        # jittered (as Hertzmann's code, which jitters after tracing)
        strokes = trace_strokes(starts, ref[r, c], radius, ref, trace.canvas, trace.directions,
                                curvature=params.curvature, min_length=params.min_length, max_length=params.max_length,
                                departure=trace.threshold, max_turn=_MAX_TURN)
        strokes.color = jitter_colors(path_colors(strokes, ref), rng, hue=params.jitter_hue,
                                      saturation=params.jitter_saturation, value=params.jitter_value,
                                      red=params.jitter_red, green=params.jitter_green, blue=params.jitter_blue)
        strokes = strokes.take(rng.permutation(len(strokes)))
        s = len(strokes)
        # each stroke its own brush: bristle layout, side, paint load and a slow pressure wave along it,
        # rounded as strokes.json keeps them (what is painted is what is recorded)
        variant = rng.integers(0, self.canvas.variants, s).astype(np.int32)
        mirror = rng.choice(np.array([-1.0, 1.0], np.float32), s)
        load = rng.uniform(1.0 - _LOAD_SPREAD, 1.0 + _LOAD_SPREAD, s)
        phase = rng.uniform(0.0, 2.0 * np.pi, s)
        period = radius * rng.uniform(3.0, 8.0, s)
        batch = rounded(Batch(strokes, layer, fill, variant, mirror, load, phase, period, np.full(s, params.alpha)))
        # batch k draws in the depth slice [1 - (k + 1) / N, 1 - k / N): every batch nearer than the last
        lay_down(self.canvas, batch, len(self.result.batches), self.batches_max, relief=params.relief, buildup=params.buildup,
                 progress=lambda done: self._report("strokes", layer, before + done))
        self.result.batches.append(batch)
        return s


def finished(rgba: np.ndarray, height: np.ndarray, scale: float | None = None) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """A painting from its canvas: ``(painting, height, height_scale, coverage)`` (see :class:`Painting`) from
    the canvas' colour and coverage ``rgba`` (H, W, 4, 0..1) and heights ``height`` (H, W, pixels), its
    heights divided by their highest (or by ``scale``, object units, clipped to 1: a painting not yet dry
    shown at the scale it will have)."""
    h, w = height.shape
    # (on all four channels: contiguous arithmetic, several times faster than on a view of three, and a
    # film of a painting as it grows makes a painting a frame)
    levels = np.asarray(rgba) * np.float32(255.0)
    np.rint(levels, out=levels)
    np.clip(levels, 0, 255, out=levels)
    painting = levels[..., :3].astype(np.uint8)
    units = np.maximum(height, 0.0) / float(h)
    scale = float(units.max()) if scale is None else float(scale)
    # the heights height.png holds (16-bit): what is rendered from memory (the preview, the demo) is what
    # a render of the folder shows
    normal = as_height(height_16bit(np.minimum(units / scale, 1.0))) if scale > 0 else np.zeros((h, w), np.float32)
    return painting, normal, scale, np.ascontiguousarray(rgba[..., 3])
