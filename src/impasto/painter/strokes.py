"""Stroke placement and tracing (Hertzmann 1998), in NumPy, all strokes of a layer at once.

Coordinates are image pixels: ``x`` to the right, ``y`` down, pixel ``(row r, col c)`` covers
``[c, c+1) x [r, r+1)`` and its centre is ``(c + 0.5, r + 0.5)``. Colours are sRGB 0..255, as the paper
measures its thresholds.

Every stroke of a layer is traced against the same canvas (the one left by the layers before), as in
the paper's ``paintLayer``, so a layer's strokes are independent and can be traced together: each step
of :func:`trace_strokes` moves every stroke still growing by one control point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "StrokeLayer",
    "blurred",
    "gaussian_blur",
    "gaussian_blur_1d",
    "luminance_gradient",
    "stroke_directions",
    "DirectionField",
    "place_strokes",
    "trace_strokes",
    "jitter_colors",
    "path_colors",
    "bspline_samples",
    "bspline_beziers",
]


@dataclass
class StrokeLayer:
    """The strokes of one layer, in paint order.

    points : (S, P, 2) float32, control points (x, y); rows past ``count`` repeat the last point
    count : (S,) int32, control points per stroke (>= 1)
    color : (S, 3) float32, sRGB 0..255 after jitter
    radius : float, pixels
    """

    points: np.ndarray
    count: np.ndarray
    color: np.ndarray
    radius: float

    def __len__(self) -> int:
        return int(self.count.shape[0])

    def take(self, order: np.ndarray | slice) -> "StrokeLayer":
        """The strokes ``order``, padded only to the longest of them (rows past a stroke's count are its
        last point repeated, so what they draw is the same)."""
        count = self.count[order]
        width = int(count.max(initial=1))
        return StrokeLayer(self.points[order][:, :width], count, self.color[order], self.radius)


#: Gaussian kernels reach ``_TRUNCATE`` standard deviations each way.
_TRUNCATE = 3.0
#: (rows along the blurred axis, columns across it) of one tile of :func:`gaussian_blur_1d`'s work.
_TILE = (64, 512)


def gaussian_blur_1d(a: np.ndarray, sigma: float, axis: int) -> np.ndarray:
    """``a`` blurred along ``axis`` by a Gaussian of std ``sigma``, edges mirrored (``d c b a | a b c d``).

    The same numbers as ``scipy.ndimage.gaussian_filter1d(a, sigma, axis, mode="reflect", truncate=3)``,
    bit for bit (a test compares them): the kernel is normalised in float64 and the taps are summed in
    float64 in scipy's order, each symmetric pair first. Written here because importing scipy.ndimage
    costs every painting process about a second. The work goes in tiles of :data:`_TILE` (rows along the
    axis, columns across it) that stay in the processor's cache, which makes it about as fast as scipy's.
    """
    r = int(_TRUNCATE * float(sigma) + 0.5)
    taps = np.exp(-0.5 / (sigma * sigma) * np.arange(-r, r + 1, dtype=np.float64) ** 2)
    taps /= taps.sum()
    moved = np.moveaxis(a, axis, 0)
    n = moved.shape[0]
    x = np.ascontiguousarray(moved).reshape(n, -1)
    index = np.mod(np.arange(-r, n + r), 2 * n)  # mirrored, as often as the kernel is longer than the axis
    index = np.where(index >= n, 2 * n - 1 - index, index)
    out = np.empty(x.shape, dtype=a.dtype)
    rows, cols = _TILE
    for c0 in range(0, x.shape[1], cols):
        c1 = min(x.shape[1], c0 + cols)
        for r0 in range(0, n, rows):
            k = min(n, r0 + rows) - r0
            block = x[index[r0 : r0 + k + 2 * r], c0:c1].astype(np.float64)
            acc = block[r : r + k] * taps[r]
            pair = np.empty_like(acc)
            for j in range(1, r + 1):
                np.add(block[r + j : r + j + k], block[r - j : r - j + k], out=pair)
                pair *= taps[r + j]
                acc += pair
            out[r0 : r0 + k, c0:c1] = acc
    return np.ascontiguousarray(np.moveaxis(out.reshape(moved.shape), 0, axis))  # C order, as scipy returns it


def gaussian_blur(a: np.ndarray, sigma: tuple) -> np.ndarray:
    """A separable Gaussian blur of ``a`` with std ``sigma[k]`` px along axis k (0: that axis untouched)."""
    for axis, s in enumerate(sigma):
        if s > 1e-15:
            a = gaussian_blur_1d(a, s, axis)
    return a


def blurred(photo: np.ndarray, sigma: float) -> np.ndarray:
    """The reference image of a layer: ``photo`` (uint8 or float, (H, W, 3), or any (H, W[, C])) blurred
    by a Gaussian of std ``sigma`` px across rows and columns, in float (an 8-bit blur would leave smooth
    areas with steps and exactly zero gradient); wide blurs go through a coarser grid (:func:`_smooth`).

    Returns float32 of the same shape, in the input's units; edges are mirrored.
    """
    img = np.asarray(photo, dtype=np.float32)
    if sigma <= 0:
        return img.copy()
    if img.ndim == 2:
        return _smooth(img[..., None], sigma)[..., 0]
    return _smooth(img, sigma)


def luminance_gradient(ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sobel gradient ``(d/dx, d/dy)`` of the luminance ``0.30 R + 0.59 G + 0.11 B`` (the paper's), edges clamped."""
    lum = ref @ np.array([0.30, 0.59, 0.11], dtype=np.float32)
    p = np.pad(lum, 1, mode="edge")
    dx = p[:, 2:] - p[:, :-2]
    dy = p[2:, :] - p[:-2, :]
    gx = (dx[:-2] + 2 * dx[1:-1] + dx[2:]) * 0.125
    gy = (dy[:, :-2] + 2 * dy[:, 1:-1] + dy[:, 2:]) * 0.125
    return gx, gy


#: Gradients (sRGB levels per pixel) well below this count as no gradient in :func:`stroke_directions`.
_GRADIENT_FLOOR = 0.05


def stroke_directions(gradient: tuple[np.ndarray, np.ndarray], radius: float) -> np.ndarray:
    """The direction strokes follow: the edge tangent of a smoothed structure tensor, (H, W, 2) unit (x, y).

    The structure tensor ``J = G_sigma * (g g^T)`` of the luminance gradient ``g`` is taken at two scales,
    ``radius`` (the local forms) and ``4 radius`` (their surroundings), each divided by its trace (plus a
    small floor) so that it says how *coherent* the orientation is there, not how strong the edge is;
    their sum, with the wider scale at half weight, decides. A coherent local orientation wins, however
    weak (a sky's slow gradient gives horizontal strokes along its bands); where the local gradients are
    noise their normalised tensor is nearly isotropic and the surroundings' orientation takes over, so a
    flat area takes the direction of the nearest forms (Kang et al. 2007 and Hays & Essa 2004
    interpolate in the same spirit). Where the photo has no gradient at all the strokes run horizontally.
    The eigenvector of the smaller eigenvalue runs along the edges, as the paper's gradient normal does;
    its sign is arbitrary (a stroke keeps its own).
    """
    return DirectionField(gradient, radius).array()


class DirectionField:
    """:func:`stroke_directions` of ``gradient`` at ``radius``, looked up where strokes go (:meth:`at`).

    Where both of its blurs are wide (:data:`_COARSE_SIGMA`) the smoothed tensors are kept on their
    coarse grids and each lookup interpolates them at its pixel, with the same arithmetic as the whole
    field: a phone photo's field is never made at full size (seconds and about 60 bytes a pixel),
    since its strokes look it up at a few tens of thousands of points.
    """

    _SCALES = ((1.0, 1.0), (4.0, 0.5))  # (blur in radii, weight)

    def __init__(self, gradient: tuple[np.ndarray, np.ndarray], radius: float):
        gx, gy = (np.asarray(g, np.float32) for g in gradient)
        self.shape = gx.shape
        j = np.stack([gx * gx, gx * gy, gy * gy], axis=2)
        self.grids: list[tuple[float, int, np.ndarray]] = []  # (weight, factor, coarse tensors) when kept coarse
        self.field: np.ndarray | None = None  # the whole field when made at full size
        if all(k * radius >= _COARSE_SIGMA for k, _ in self._SCALES):
            self.grids = [(weight, f, _coarse(j, sigma, f)) for k, weight in self._SCALES
                          for sigma, f in [(k * radius, int(k * radius // 4))]]
        else:
            total = np.zeros_like(j)
            for k, weight in self._SCALES:
                total += self._normalised(_smooth(j, k * radius), weight)
            self.field = self._directions(total)

    @staticmethod
    def _normalised(js: np.ndarray, weight: float) -> np.ndarray:
        return weight * js / (js[..., :1] + js[..., 2:] + _GRADIENT_FLOOR**2)

    @staticmethod
    def _directions(total: np.ndarray) -> np.ndarray:
        a, b, c = total[..., 0], total[..., 1], total[..., 2]
        theta = 0.5 * np.arctan2(2.0 * b, a - c) + 0.5 * np.pi  # the major axis (the gradient), turned a quarter
        theta = np.where(np.hypot(a - c, 2.0 * b) <= 1e-6, 0.0, theta)  # no orientation at all: horizontal
        return np.stack([np.cos(theta), np.sin(theta)], axis=-1).astype(np.float32)

    @classmethod
    def given(cls, field: np.ndarray) -> "DirectionField":
        """A field given whole, (H, W, 2) unit (x, y)."""
        self = cls.__new__(cls)
        self.field = np.asarray(field, np.float32)
        self.shape, self.grids = self.field.shape[:2], []
        return self

    def array(self) -> np.ndarray:
        """The whole field, (H, W, 2) float32 unit (x, y)."""
        if self.field is not None:
            return self.field
        h, w = self.shape
        total = np.zeros((h, w, 3), np.float32)
        for weight, f, small in self.grids:
            total = total + self._normalised(_upsample(small, f, h, w), weight)
        return self._directions(total)

    def at(self, points: np.ndarray) -> np.ndarray:
        """The direction at the pixels holding ``points`` (N, 2) (x, y), clamped to the image: (N, 2)."""
        if self.field is not None:
            return _sample(self.field, points)
        h, w = self.shape
        c = np.clip(points[:, 0].astype(np.int64), 0, w - 1)
        r = np.clip(points[:, 1].astype(np.int64), 0, h - 1)
        total = np.zeros((len(points), 3), np.float32)
        for weight, f, small in self.grids:
            y0, y1, wy = _bilinear_axis(r, f, small.shape[0])
            x0, x1, wx = _bilinear_axis(c, f, small.shape[1])
            left = small[y0, x0] * (1 - wy)[:, None] + small[y1, x0] * wy[:, None]
            right = small[y0, x1] * (1 - wy)[:, None] + small[y1, x1] * wy[:, None]
            total = total + self._normalised(left * (1 - wx)[:, None] + right * wx[:, None], weight)
        return self._directions(total)


#: Blurs of at least this std (px) are done on a coarser grid (:func:`_smooth`); below it, exactly.
_COARSE_SIGMA = 12.0


def _smooth(a: np.ndarray, sigma: float) -> np.ndarray:
    """A Gaussian blur of std ``sigma`` px of ``a`` (H, W, C).

    From sigma = :data:`_COARSE_SIGMA` (where a direct 6-sigma kernel over every pixel starts to cost more
    than the rest of a layer: seconds on a phone photo) it is done on a grid ``floor(sigma / 4)`` times
    coarser: block means, the rest of the blur, and bilinear back. The result is smooth at that scale, so
    this changes it by well under 1 % of its range.
    """
    if sigma < _COARSE_SIGMA:
        return gaussian_blur(a, (sigma, sigma, 0))
    f = int(sigma // 4)
    return _upsample(_coarse(a, sigma, f), f, a.shape[0], a.shape[1])


def _coarse(a: np.ndarray, sigma: float, f: int) -> np.ndarray:
    """``a`` (H, W, C) blurred by ``sigma`` px on a grid of ``f`` px blocks: (ceil(H / f), ceil(W / f), C)."""
    h, w, c = a.shape
    hc, wc = -(-h // f), -(-w // f)
    padded = np.pad(a, ((0, hc * f - h), (0, wc * f - w), (0, 0)), mode="edge")
    small = padded.reshape(hc, f, wc, f, c).mean(axis=(1, 3))
    # a block mean is a box of variance (f^2 - 1) / 12 px^2: the Gaussian adds the rest
    rest = np.sqrt(max(sigma * sigma - (f * f - 1) / 12.0, 0.0)) / f
    return gaussian_blur(small, (rest, rest, 0))


#: Rows :func:`_upsample` makes at a time.
_UPSAMPLE_ROWS = 256


def _bilinear_axis(index: np.ndarray, f: int, m: int):
    """Pixels ``index`` along an axis, on a grid of ``f`` px blocks of ``m`` blocks (block centres at
    ``f k + (f - 1) / 2``): the blocks either side and the weight of the second."""
    t = np.clip((index - (f - 1) / 2.0) / f, 0, m - 1)
    i0 = np.minimum(t.astype(np.int64), m - 1)
    return i0, np.minimum(i0 + 1, m - 1), (t - i0).astype(np.float32)


def _upsample(small: np.ndarray, f: int, h: int, w: int) -> np.ndarray:
    """Bilinear from a grid of ``f`` px blocks (block centres at ``f k + (f - 1) / 2``) back to (h, w, C)."""
    y0, y1, wy = _bilinear_axis(np.arange(h), f, small.shape[0])
    x0, x1, wx = _bilinear_axis(np.arange(w), f, small.shape[1])
    out = np.empty((h, w) + small.shape[2:], np.result_type(small, wy))
    for r0 in range(0, h, _UPSAMPLE_ROWS):  # a band at a time: its temporaries stay small on a phone photo
        b = slice(r0, r0 + _UPSAMPLE_ROWS)
        rows = small[y0[b]] * (1 - wy[b])[:, None, None] + small[y1[b]] * wy[b][:, None, None]
        out[b] = rows[:, x0] * (1 - wx)[None, :, None] + rows[:, x1] * wx[None, :, None]
    return out


def _cells(a: np.ndarray, step: int, fill) -> np.ndarray:
    """View (H, W) as (rows of cells, cols of cells, step*step), padding the border cells with ``fill``."""
    h, w = a.shape
    hc, wc = -(-h // step), -(-w // step)
    p = np.full((hc * step, wc * step), fill, dtype=a.dtype)
    p[:h, :w] = a
    return p.reshape(hc, step, wc, step).transpose(0, 2, 1, 3).reshape(hc, wc, step * step)


def _cell_pixels(index: np.ndarray, rows: np.ndarray, cols: np.ndarray, step: int) -> np.ndarray:
    """Pixel centres (x, y) of in-cell positions ``index`` in cells (rows, cols)."""
    y = rows * step + index // step
    x = cols * step + index % step
    return np.stack([x + 0.5, y + 0.5], axis=1).astype(np.float32)


def place_strokes(error: np.ndarray | None, step: int, threshold: float, rng: np.random.Generator,
                  *, shape: tuple[int, int] | None = None, need: np.ndarray | None = None) -> np.ndarray:
    """Stroke starts over a grid of ``step`` px cells, as (S, 2) pixel centres (x, y).

    ``error`` (H, W) is the colour distance between the reference and the canvas. A cell whose mean
    error exceeds ``threshold`` gets a stroke at its worst pixel. ``error=None`` is the unpainted
    canvas (infinitely wrong everywhere): every cell gets a stroke at a random pixel of the cell
    (``shape`` gives the size). ``need`` (H, W) bool restricts starts to cells with a needy pixel,
    placed at the needy pixel nearest the cell's centre (used to close gaps in the first layer).
    """
    if need is not None:
        h, w = need.shape
        cells = _cells(need, step, False)
        rows, cols = np.nonzero(cells.any(axis=2))
        k = np.arange(step * step)
        centre = (step - 1) / 2
        dist = (k // step - centre) ** 2 + (k % step - centre) ** 2
        score = np.where(cells[rows, cols], -dist[None, :], -np.inf)
        return _cell_pixels(score.argmax(axis=1), rows, cols, step)
    if error is None:
        if shape is None:
            raise ValueError("place_strokes needs shape for the unpainted canvas (error=None)")
        h, w = shape
        hc, wc = -(-h // step), -(-w // step)
        rows, cols = np.divmod(np.arange(hc * wc), wc)
        # a random pixel of the cell, kept inside the image for border cells
        ry = rng.integers(0, np.minimum(step, h - rows * step))
        rx = rng.integers(0, np.minimum(step, w - cols * step))
        return _cell_pixels(ry * step + rx, rows, cols, step)
    cells = _cells(error, step, np.float32(np.nan))
    with np.errstate(invalid="ignore"):
        mean = np.nanmean(cells, axis=2)
    rows, cols = np.nonzero(mean > threshold)
    worst = np.nanargmax(cells[rows, cols], axis=1)
    return _cell_pixels(worst, rows, cols, step)


def _sample(img: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Nearest-pixel lookup of ``img`` at points ``p`` (N, 2) (x, y), clamped to the image."""
    h, w = img.shape[:2]
    c = np.clip(p[:, 0].astype(np.int64), 0, w - 1)
    r = np.clip(p[:, 1].astype(np.int64), 0, h - 1)
    return img[r, c]


def trace_strokes(starts: np.ndarray, color: np.ndarray, radius: float, ref: np.ndarray, canvas: np.ndarray | None,
                  directions: "DirectionField | np.ndarray | None", *, curvature: float, min_length: int, max_length: int,
                  departure: float | None = None, max_turn: float | None = None) -> StrokeLayer:
    """Grow curved strokes from ``starts`` (the paper's ``makeSplineStroke``, for all at once).

    Each step moves a stroke ``radius`` px along ``directions`` (a :class:`DirectionField` or the
    (H, W, 2) array of one;
    the sign that keeps the stroke's direction), filtered by ``curvature``. A stroke stops after
    ``max_length`` steps or where the next point would leave the image. After ``min_length`` steps it
    also stops where the canvas already matches the reference better than the stroke's colour (the
    paper's rule; ``canvas=None`` is the unpainted canvas, which never matches) and, with ``departure``
    given, before a point where the reference departs from ``color`` (S, 3) by more than ``departure``:
    so it does not run over an edge into a region of another colour, also on the bare canvas where the
    paper's rule cannot fire. (The painter traces with the reference colour where a stroke starts and
    jitters afterwards, as Hertzmann's code does.) ``directions`` may be None for dots (``max_length`` 0). With
    ``max_turn`` (degrees) given, it stops before a
    point that would turn it further than that from its first step: one movement of the hand, which
    does not follow the field round a bend into the forms it was laid beside.
    """
    s = starts.shape[0]
    h, w = ref.shape[:2]
    if max_length > 0 and directions is None:
        raise ValueError("trace_strokes needs directions for strokes longer than a dot")
    if isinstance(directions, np.ndarray):
        directions = DirectionField.given(directions)
    pts = np.empty((s, max_length + 1, 2), dtype=np.float32)
    pts[:, 0] = starts
    count = np.ones(s, dtype=np.int32)
    last = np.zeros((s, 2), dtype=np.float32)
    first_dir = np.zeros((s, 2), dtype=np.float32)
    active = np.arange(s)
    for i in range(1, max_length + 1):
        if active.size == 0:
            break
        p = pts[active, i - 1]
        if i > min_length and canvas is not None:
            r = _sample(ref, p)
            done = np.linalg.norm(r - _sample(canvas, p), axis=1) < np.linalg.norm(r - color[active], axis=1)
            keep = ~done
            active, p = active[keep], p[keep]
        assert directions is not None  # strokes longer than a dot have directions (checked above)
        d = directions.at(p)
        lp = last[active]
        d = np.where((np.sum(lp * d, axis=1) < 0)[:, None], -d, d)
        first = ~np.any(lp != 0, axis=1)  # the first step has no direction to filter against
        d = np.where(first[:, None], d, curvature * d + (1.0 - curvature) * lp)
        n = np.linalg.norm(d, axis=1)
        keep = n > 1e-6
        active, p, d = active[keep], p[keep], d[keep] / n[keep, None]
        q = p + radius * d
        keep = (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)
        active, q, d = active[keep], q[keep], d[keep]
        if max_turn is not None and i > 1:
            keep = np.sum(first_dir[active] * d, axis=1) >= np.cos(np.radians(max_turn))
            active, q, d = active[keep], q[keep], d[keep]
        if departure is not None and i > min_length:
            keep = np.linalg.norm(_sample(ref, q) - color[active], axis=1) <= departure
            active, q, d = active[keep], q[keep], d[keep]
        pts[active, i] = q
        last[active] = d
        if i == 1:
            first_dir[active] = d
        count[active] += 1
    # pad each stroke with its last point, so every row is a valid (clamped) control polygon
    idx = np.minimum(np.arange(max_length + 1)[None, :], (count - 1)[:, None])
    pts = np.take_along_axis(pts, idx[:, :, None], axis=1)
    return StrokeLayer(pts, count, color.astype(np.float32), float(radius))


def path_colors(layer: StrokeLayer, ref: np.ndarray) -> np.ndarray:
    """The mean reference colour under each stroke's control points, (S, 3) float32.

    A painter mixes a stroke's colour for the stretch it will cover: on a slow gradient (a sky) the
    mean keeps the stroke's colour near every pixel it paints, where the colour at its start drifts off.
    """
    s, p = layer.points.shape[:2]
    under = _sample(ref, layer.points.reshape(-1, 2)).reshape(s, p, -1)
    valid = np.arange(p)[None, :] < layer.count[:, None]
    total = np.einsum("sp,spc->sc", valid.astype(np.float32), under)
    return (total / layer.count[:, None]).astype(np.float32)


def _rgb_to_hsv(rgb: np.ndarray) -> np.ndarray:
    mx, mn = rgb.max(axis=1), rgb.min(axis=1)
    delta = mx - mn
    safe = np.where(delta > 0, delta, 1.0)
    r, g, b = rgb.T
    hue = np.where(mx == r, ((g - b) / safe) % 6, np.where(mx == g, (b - r) / safe + 2, (r - g) / safe + 4)) / 6.0
    hue = np.where(delta > 0, hue, 0.0)
    sat = np.where(mx > 0, delta / np.where(mx > 0, mx, 1.0), 0.0)
    return np.stack([hue, sat, mx], axis=1)


def _hsv_to_rgb(hsv: np.ndarray) -> np.ndarray:
    h, s, v = hsv.T
    k = (np.array([5.0, 3.0, 1.0])[None, :] + h[:, None] * 6.0) % 6.0
    return v[:, None] - v[:, None] * s[:, None] * np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)


def jitter_colors(color: np.ndarray, rng: np.random.Generator, *, hue=0.0, saturation=0.0, value=0.0,
                  red=0.0, green=0.0, blue=0.0) -> np.ndarray:
    """Stroke colours (S, 3) sRGB 0..255 with the paper's random jitters, added (convention in :mod:`.params`).

    Every jitter is additive, as in Hertzmann's own code, so it reaches dark colours as much as light ones.
    """
    if not any((hue, saturation, value, red, green, blue)):
        return color
    u = rng.random((color.shape[0], 6)) - 0.5
    c = np.clip(color.astype(np.float64) / 255.0, 0, 1)
    if hue or saturation or value:
        hsv = _rgb_to_hsv(c)
        hsv[:, 0] = (hsv[:, 0] + hue * u[:, 0]) % 1.0
        hsv[:, 1] = np.clip(hsv[:, 1] + saturation * u[:, 1], 0, 1)
        hsv[:, 2] = np.clip(hsv[:, 2] + value * u[:, 2], 0, 1)
        c = _hsv_to_rgb(hsv)
    c = c + np.array([red, green, blue]) * u[:, 3:]
    return (np.clip(c, 0, 1) * 255.0).astype(np.float32)


# Uniform cubic B-spline basis, rows = powers t^0..t^3, columns = the span's four control points.
_BASIS = np.array([[1, 4, 1, 0], [-3, 0, 3, 0], [3, -6, 3, 0], [-1, 3, -3, 1]], dtype=np.float64) / 6.0


def _clamped(points: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Control polygons with the ends tripled, so the curve starts and ends at the end points: (S, P+4, 2)."""
    s, p, _ = points.shape
    first = points[:, :1]
    last = points[np.arange(s), count - 1][:, None]
    ext = np.concatenate([first, first, points, last, last], axis=1)
    # rows past count already repeat the last point; the span count per stroke is count + 1
    return ext


def bspline_samples(layer: StrokeLayer, per_span: int) -> tuple[np.ndarray, np.ndarray]:
    """The strokes' centre lines: clamped uniform cubic B-splines through their control points.

    Returns ``(samples, n)``: samples (S, M, 2) float32 with M = (P + 1) * per_span + 1 (rows past
    ``n`` repeat the end point) and ``n`` (S,) the valid samples per stroke, ``(count + 1) * per_span + 1``.
    """
    ctrl = _clamped(layer.points.astype(np.float64), layer.count)
    spans = ctrl.shape[1] - 3
    t = np.arange(per_span) / per_span
    weights = np.stack([t**0, t, t**2, t**3], axis=1) @ _BASIS  # (k, 4)
    windows = np.stack([ctrl[:, j:j + spans] for j in range(4)], axis=2)  # (S, spans, 4, 2)
    body = np.einsum("kj,snjd->snkd", weights, windows).reshape(ctrl.shape[0], spans * per_span, 2)
    n = (layer.count + 1) * per_span + 1
    end = np.take_along_axis(ctrl, (layer.count + 3)[:, None, None].repeat(2, axis=2), axis=1)  # the last point
    samples = np.concatenate([body, end], axis=1)
    idx = np.minimum(np.arange(samples.shape[1])[None, :], (n - 1)[:, None])
    samples = np.take_along_axis(samples, idx[:, :, None], axis=1)
    samples[np.arange(len(n)), n - 1] = end[:, 0]
    return samples.astype(np.float32), n.astype(np.int32)


def bspline_beziers(points: np.ndarray) -> np.ndarray:
    """Clamped B-splines as cubic Bezier segments (exact), for SVG.

    ``points`` (P, 2) for one stroke or (S, P, 2) for strokes padded with their last point; returns
    (P + 1, 4, 2) or (S, P + 1, 4, 2): segment ``j`` is the span between control points ``j - 1`` and
    ``j`` of the tripled-end polygon (a stroke of ``n`` points uses its first ``n + 1`` segments).
    """
    p = np.asarray(points, dtype=np.float64)
    one = p.ndim == 2
    if one:
        p = p[None]
    ctrl = np.concatenate([p[:, :1], p[:, :1], p, p[:, -1:], p[:, -1:]], axis=1)
    spans = ctrl.shape[1] - 3
    w = np.stack([ctrl[:, j:j + spans] for j in range(4)], axis=2)  # (S, spans, 4, 2)
    b0 = (w[:, :, 0] + 4 * w[:, :, 1] + w[:, :, 2]) / 6
    b1 = (2 * w[:, :, 1] + w[:, :, 2]) / 3
    b2 = (w[:, :, 1] + 2 * w[:, :, 2]) / 3
    b3 = (w[:, :, 1] + 4 * w[:, :, 2] + w[:, :, 3]) / 6
    out = np.stack([b0, b1, b2, b3], axis=2)
    return out[0] if one else out
