"""A default painting and heightfield made by impasto itself (nothing is downloaded).

:func:`demo_painting` paints a small landscape with a few hundred straight brush strokes,
each leaving relief: thick where it starts, thinning as it runs out, with bristle ridges along its
length; later strokes cover earlier ones (their heights are composited by opacity, not summed).
"""

from __future__ import annotations

import numpy as np

__all__ = ["demo_painting"]


def _landscape(rows: int, cols: int) -> np.ndarray:
    """A simple landscape in linear-ish RGB [0, 1], (rows, cols, 3): sky, sun, hills, field."""
    y, x = np.mgrid[0:rows, 0:cols].astype(np.float64)
    yn, xn = y / rows, x / cols
    img = np.empty((rows, cols, 3))
    sky = np.stack([0.35 + 0.5 * yn, 0.55 + 0.35 * yn, 0.95 - 0.15 * yn], -1)
    img[:] = sky
    sun = (xn - 0.72) ** 2 + ((yn - 0.22) * rows / cols) ** 2 < 0.006
    img[sun] = (1.0, 0.85, 0.35)
    hill1 = yn > 0.55 + 0.08 * np.sin(xn * 7.0 + 1.0)
    img[hill1] = np.stack([0.25 + 0.1 * xn, 0.55 - 0.1 * yn, 0.25 + 0 * xn], -1)[hill1]
    hill2 = yn > 0.68 + 0.05 * np.sin(xn * 11.0 + 3.0)
    img[hill2] = np.stack([0.2 + 0.1 * np.sin(xn * 20), 0.42 + 0 * xn, 0.18 + 0 * xn], -1)[hill2]
    field = yn > 0.82 + 0.02 * np.sin(xn * 5.0)
    img[field] = np.stack([0.75 - 0.1 * yn, 0.5 + 0 * xn, 0.2 + 0.1 * xn], -1)[field]
    return np.clip(img, 0, 1)


def demo_painting(size: tuple[int, int] = (480, 320), seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Paint the demo landscape.

    Parameters
    ----------
    size : (width, height)
    seed : int
        The same seed gives the same painting, bit for bit.

    Returns
    -------
    painting : ndarray of shape (H, W, 3), uint8, sRGB
    height : ndarray of shape (H, W), float32 in [0, 1]
    """
    cols, rows = size
    rng = np.random.default_rng(seed)
    source = _landscape(rows, cols)
    canvas = np.full((rows, cols, 3), 0.92)
    height = np.zeros((rows, cols))
    scale = rows / 320.0
    for radius, count in ((9.0, 500), (5.0, 900), (3.0, 1400)):
        r = radius * scale
        for _ in range(count):
            cy, cx = rng.uniform(0, rows), rng.uniform(0, cols)
            iy, ix = int(min(cy, rows - 1)), int(min(cx, cols - 1))
            colour = np.clip(source[iy, ix] + rng.normal(0, 0.03, 3), 0, 1)
            # strokes follow the landscape's bands: mostly horizontal, tilted a little
            angle = rng.normal(0.0, 0.35) + (0.6 if source[iy, ix, 2] < 0.4 else 0.0) * rng.choice([-1, 1])
            length = rng.uniform(3, 7) * r
            d = np.array([np.cos(angle), np.sin(angle)])
            ext = int(length + 2 * r) + 2
            y0, y1 = max(0, iy - ext), min(rows, iy + ext + 1)
            x0, x1 = max(0, ix - ext), min(cols, ix + ext + 1)
            yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float64)
            px, py = xx - cx, yy - cy
            along = px * d[0] + py * d[1]  # from -length/2 to length/2
            across = -px * d[1] + py * d[0]
            t = np.clip(along / length + 0.5, 0.0, 1.0)
            dist = np.hypot(np.maximum(np.abs(along) - length / 2, 0.0), across)
            alpha = np.clip(r - dist + 0.5, 0.0, 1.0)  # anti-aliased edge
            if not alpha.any():
                continue
            thickness = (1.0 - 0.7 * t) * np.sqrt(np.clip(1.0 - (across / r) ** 2, 0.0, 1.0))
            ridges = 0.75 + 0.25 * np.cos(across * (2.6 / scale) + rng.uniform(0, 6.3))
            h = np.clip(0.35 * thickness * ridges + 0.15, 0, 1)
            a = alpha[:, :, None]
            canvas[y0:y1, x0:x1] = colour * a + canvas[y0:y1, x0:x1] * (1 - a)
            height[y0:y1, x0:x1] = h * alpha + height[y0:y1, x0:x1] * (1 - alpha)
    painting = np.clip(np.rint(canvas * 255.0), 0, 255).astype(np.uint8)
    return painting, np.clip(height, 0, 1).astype(np.float32)
