"""Stroke ribbons: the triangles the GPU canvas draws for a layer's strokes (tessellated in NumPy).

Each stroke becomes a ribbon along its B-spline centre line, one pixel wider than its radius, with a
square extension at both ends for the round caps (:class:`impasto.gl.canvas.StrokeCanvas` turns the
distance to the centre line into coverage). The painter hands these to the canvas, which knows only
vertices and triangles.
"""

from __future__ import annotations

import numpy as np

from .strokes import StrokeLayer, bspline_samples

__all__ = ["tessellate", "ribbon_chunks"]


def _samples_per_span(radius: float) -> int:
    """Centre-line samples between control points (spaced one radius apart): one up to R = 8 px.

    llvmpipe's cost grows with the triangle count (about 1 us each) far more than with the pixels, so
    the ribbon is as coarse as the look of a bend allows: at 1 sample per span the B-spline's knot
    points, side by side with 2 samples per span, looked the same at 250 %."""
    return int(min(8, max(1, np.ceil(radius / 8.0))))


def tessellate(layer: StrokeLayer, first_id: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Ribbons of a layer's strokes.

    Returns ``(vertices, triangles)``: vertices (V, 6) float32 ``x, y, s, across, length, stroke id``
    (pixels: ``s`` the arc length along the centre line, ``length`` the stroke's; ids from ``first_id``)
    and triangles (T, 3) uint32. Stroke ``k`` gets ``2 (n_k + 2)`` vertices: its
    ``n_k`` centre-line samples plus one cap point before and after, each pushed to both sides.
    """
    r = layer.radius
    half = r + 1.0
    per_span = _samples_per_span(r)
    samples, n = bspline_samples(layer, per_span)
    s_count, m = samples.shape[:2]
    if per_span == 1:
        # drop the knots R/6 from each end (the tripled end points' short first and last spans) and, for
        # dots, every sample: a dot is one quad between its two cap points
        j = np.arange(m)[None, :]
        dot = (layer.count == 1)[:, None]
        keep = (j < n[:, None]) & ~dot & (j != 1) & (j != (n - 2)[:, None])
        order = np.argsort(~keep, axis=1, kind="stable")
        samples = np.take_along_axis(samples, order[:, :, None], axis=1)
        n = keep.sum(axis=1).astype(np.int32)
        # rows past n repeat the last kept point (or the dot's centre)
        last = samples[np.arange(s_count), np.maximum(n - 1, 0)]
        samples = np.where((j < n[:, None])[:, :, None], samples, last[:, None, :])
    seg = np.linalg.norm(np.diff(samples, axis=1), axis=2)
    arc = np.concatenate([np.zeros((s_count, 1), np.float32), np.cumsum(seg, axis=1)], axis=1)
    length = arc[:, -1]
    j = np.arange(m)[None, :]
    nxt = np.minimum(j + 1, (n - 1)[:, None])
    prv = np.maximum(j - 1, 0)
    tangent = np.take_along_axis(samples, nxt[:, :, None], 1) - np.take_along_axis(samples, prv[:, :, None], 1)
    tl = np.linalg.norm(tangent, axis=2, keepdims=True)
    tangent = np.where(tl > 1e-6, tangent / np.maximum(tl, 1e-12), np.array([1.0, 0.0], np.float32))
    rows = np.arange(s_count)
    # centre line with a cap point before the first sample and after the last: (S, M + 2)
    centre = np.empty((s_count, m + 2, 2), np.float32)
    tang = np.empty_like(centre)
    along = np.empty((s_count, m + 2), np.float32)
    centre[:, 1:-1], tang[:, 1:-1], along[:, 1:-1] = samples, tangent, arc
    centre[:, 0] = samples[:, 0] - tangent[:, 0] * half
    tang[:, 0] = tangent[:, 0]
    along[:, 0] = -half
    t_end = tangent[rows, n - 1]
    centre[rows, n + 1] = samples[rows, n - 1] + t_end * half
    tang[rows, n + 1] = t_end
    along[rows, n + 1] = length + half
    valid = np.arange(m + 2)[None, :] < (n + 2)[:, None]
    c, t, a = centre[valid], tang[valid], along[valid]
    ids = np.repeat(rows + first_id, n + 2).astype(np.float32)
    normal = np.stack([-t[:, 1], t[:, 0]], axis=1)
    vert = np.empty((c.shape[0], 2, 6), np.float32)
    vert[:, 0, :2] = c + normal * half
    vert[:, 1, :2] = c - normal * half
    vert[:, :, 2] = a[:, None]
    vert[:, 0, 3], vert[:, 1, 3] = half, -half
    vert[:, :, 4] = np.repeat(length, n + 2)[:, None]
    vert[:, :, 5] = ids[:, None]
    # quads between consecutive points of the same stroke
    point = np.arange(c.shape[0])
    last_of_stroke = np.cumsum(n + 2) - 1
    starts = np.setdiff1d(point[:-1], last_of_stroke, assume_unique=True) if point.size else point
    q = 2 * starts.astype(np.uint32)
    tris = np.stack([q, q + 1, q + 2, q + 1, q + 3, q + 2], axis=1).reshape(-1, 3)
    return vert.reshape(-1, 6), tris


#: Control points a chunk of :func:`ribbon_chunks` holds at most, its strokes padded to its longest: a
#: chunk of strokes of the usual few points is ``chunk`` strokes; one that holds a stroke of 1000 points
#: is cut shorter, so that one long stroke among many short ones cannot multiply the memory.
CHUNK_POINTS = 1 << 20


def ribbon_chunks(layer: StrokeLayer, chunk: int):
    """``(hi, vertices, triangles)`` for strokes ``lo:hi`` of ``layer``, ``chunk`` strokes at a time (fewer
    where they are long: :data:`CHUNK_POINTS`), in order (stroke ids count from 0 over the whole layer):
    what :meth:`impasto.gl.canvas.StrokeCanvas.draw` draws."""
    s = len(layer)
    lo = 0
    while lo < s:
        widest = np.maximum.accumulate(layer.count[lo:lo + chunk].astype(np.int64))
        fits = np.flatnonzero(widest * np.arange(1, widest.size + 1) <= CHUNK_POINTS)
        hi = lo + max(1, int(fits[-1]) + 1 if fits.size else 1)
        vertices, triangles = tessellate(layer.take(slice(lo, hi)), first_id=lo)
        yield hi, vertices, triangles
        lo = hi
