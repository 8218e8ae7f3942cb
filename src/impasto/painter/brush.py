"""Brush textures: the opacity map and height map every stroke carries (Hertzmann 2002).

The painter varies more per stroke than the texture (:mod:`impasto.painter.layers`): the side the
texture is laid (mirrored across), the paint load and a pressure wave along the stroke. A dot (a
stroke of no length) takes the texture's profile across, turned round its centre, so it is round.

A texture is laid along the stroke: ``x`` in [0, 1] runs from the tip of the start cap to the tip of
the end cap (arc length), ``y`` in [-1, 1] runs across the stroke (radius units). Each preset makes a
few variants (different bristle layouts) so neighbouring strokes do not repeat; all are made from a
seeded generator, never downloaded.

Presets:

- ``bristle``: ridges left by the bristles along the stroke, paint pushed up at the edges, a blob
  where the brush touches down, thinning as the paint runs out, and bristles that dry out one by one
  at the tail (broken opacity); each variant has its own bristle count, spacing, ridge depth, edge,
  blob and thinning.
- ``round``: a smooth dome across the stroke that thins along it (soft, for dots).
- ``knife``: a flat plateau with sharp ridges at the edges and a lip where the knife lifts off.

Heights are in [0, 1] (1 = the stroke's full thickness); opacity in [0, 1].
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..validate import check_choice
from .params import BRUSHES

__all__ = ["brush_textures", "BRUSH_SHAPE", "BRUSH_VARIANTS"]

#: Texels along and across the stroke.
BRUSH_SHAPE = (256, 64)
BRUSH_VARIANTS = 8


def _smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def _load(x, start_blob=0.35, thinning=0.55):
    """Paint left on the canvas along the stroke: a blob at touch-down, then thinning."""
    return (1.0 - thinning * x) + start_blob * np.exp(-(((x - 0.08) / 0.07) ** 2))


def _bristle(x, y, rng):
    # each variant is its own brush: how many bristles, how much paint it pushes aside and lays down
    n = int(rng.integers(16, 29))
    centres = np.linspace(-1.0, 1.0, n) + rng.uniform(-0.5, 0.5, n) / n
    widths = rng.uniform(0.6, 1.3, n) / n
    amps = rng.uniform(0.3, 1.0, n)
    wobble = rng.uniform(0.0, 0.03, n)
    phase = rng.uniform(0, 2 * np.pi, n)
    cycles = rng.uniform(1.5, 4.0, n)
    dry_end = rng.uniform(0.7, 1.0, n)  # where each bristle runs out of paint
    ridges = np.zeros(np.broadcast_shapes(x.shape, y.shape))
    wet = np.zeros_like(ridges)
    for c, w, a, wb, ph, cy, end in zip(centres, widths, amps, wobble, phase, cycles, dry_end):
        yc = c + wb * np.sin(2 * np.pi * cy * x + ph)
        g = np.exp(-(((y - yc) / w) ** 2))
        ridges = np.maximum(ridges, a * g)
        wet = np.maximum(wet, g * _smoothstep(end + 0.06, end - 0.06, x))
    ay = np.abs(y)
    edge = rng.uniform(0.15, 0.4) * np.exp(-(((ay - 0.82) / 0.1) ** 2))  # paint pushed aside by the brush
    taper = 0.45 + 0.55 * _smoothstep(1.0, 0.75, ay)  # the edge is a step down to the paint below, not a groove
    load = _load(x, start_blob=rng.uniform(0.15, 0.45), thinning=rng.uniform(0.4, 0.65))
    height = load * (0.5 + rng.uniform(0.25, 0.45) * ridges + edge) * taper
    body = _smoothstep(0.95, 0.6, x)  # the front of the stroke is solid, the tail breaks up
    opacity = np.clip(body + (1 - body) * np.clip(2.5 * wet, 0, 1), 0, 1)
    return opacity, height


def _round(x, y, rng):
    dome = np.sqrt(np.clip(1.0 - y * y, 0.0, 1.0))
    grain = 1.0 + 0.04 * np.sin(2 * np.pi * (rng.uniform(5, 9) * y + rng.uniform(0, 1)))
    return np.ones_like(x), _load(x, start_blob=0.2, thinning=0.35) * dome * grain


def _knife(x, y, rng):
    ay = np.abs(y)
    plateau = 0.6 + 0.05 * np.sin(2 * np.pi * (rng.uniform(1.5, 3.0) * x + rng.uniform(0, 1)))
    ridge = 0.45 * np.exp(-(((ay - 0.9) / 0.05) ** 2))
    lip = 0.4 * np.exp(-(((x - 0.93) / 0.03) ** 2))
    height = (plateau + ridge + lip) * (1.0 - 0.2 * x) * _smoothstep(1.0, 0.94, ay)
    return np.ones_like(x), height


#: Each maker takes ``x`` (along, 1) in [0, 1] from the start tip, ``y`` (1, across) in [-1, 1] and the
#: random stream; it returns opacity and height, each of a shape that broadcasts to (along, across).
_MAKERS = {"bristle": _bristle, "round": _round, "knife": _knife}
assert set(_MAKERS) == set(BRUSHES)


def brush_textures(name: str = "bristle", variants: int = BRUSH_VARIANTS, shape=BRUSH_SHAPE, seed: int = 2002) -> np.ndarray:
    """The textures of preset ``name``.

    Returns
    -------
    ndarray of shape (variants, along, across, 2), float32
        Channel 0 is opacity, channel 1 height, both in [0, 1]; axis 1 runs along the stroke
        (x = 0 at the start tip), axis 2 across it (y = -1 to 1).
    """
    check_choice("brush", name, BRUSHES)
    return _brush_textures(name, variants, tuple(shape), seed).copy()  # made once per process


@lru_cache(maxsize=8)
def _brush_textures(name: str, variants: int, shape: tuple[int, int], seed: int) -> np.ndarray:
    along, across = shape
    # a column and a row that broadcast to the texture: what depends on one of them alone is made once
    x = np.linspace(0.0, 1.0, along)[:, None]
    y = np.linspace(-1.0, 1.0, across)[None, :]
    rng = np.random.default_rng([seed, BRUSHES.index(name)])
    out = np.empty((variants, along, across, 2), dtype=np.float32)
    for k in range(variants):
        opacity, height = _MAKERS[name](x, y, rng)
        out[k, :, :, 0] = np.clip(opacity, 0, 1)
        out[k, :, :, 1] = np.clip(height, 0, None)
    out[..., 1] /= max(float(out[..., 1].max()), 1e-12)
    return out
