"""Known answers the tests compare impasto with, written independently of it: the sRGB curves, an
analytic heightfield with its exact slopes, and the angle between normals."""

import numpy as np


def srgb_encode(x):
    x = np.asarray(x, dtype=np.float64)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(np.maximum(x, 0), 1 / 2.4) - 0.055)


def srgb_decode(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def sine_height(rows=96, cols=128, periods=(2.0, 3.0), amplitude=0.5):
    """h = 0.5 + A sin(2 pi px u) sin(2 pi py v) at texel centres (row 0 at the top, v up).

    Returns h and its analytic slopes dh/du, dh/dv per texture-coordinate unit, all (rows, cols).
    """
    v = 1.0 - (np.arange(rows) + 0.5) / rows  # texture v of each row (row 0 at the top)
    u = (np.arange(cols) + 0.5) / cols
    U, V = np.meshgrid(u, v)
    kx, ky = 2 * np.pi * periods[0], 2 * np.pi * periods[1]
    h = 0.5 + amplitude * np.sin(kx * U) * np.sin(ky * V)
    dh_du = amplitude * kx * np.cos(kx * U) * np.sin(ky * V)
    dh_dv = amplitude * ky * np.sin(kx * U) * np.cos(ky * V)
    return h, dh_du, dh_dv


def angle_deg(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))


def shapes(w=120, h=80, seed=3):
    """Discs of saturated colours on a softly waving blue: much for every layer to correct, and a
    gradient almost everywhere (as in a photo)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w, 3), np.float64)
    img[:] = (30, 60, 160)
    img += (25 * np.sin(xx / 7.0 + 0.5 * np.sin(yy / 5.0)))[..., None]
    for _ in range(14):
        cx, cy, r = rng.uniform(0, w), rng.uniform(0, h), rng.uniform(3, 14)
        img[(xx - cx) ** 2 + (yy - cy) ** 2 < r * r] = rng.uniform(0, 255, 3)
    img[:, (xx[0] // 9) % 2 == 0] *= 0.8
    return img.astype(np.uint8)
