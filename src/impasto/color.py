"""sRGB in NumPy (IEC 61966-2-1), the same transfer functions as ``impasto.glsl``'s: photos and paintings
are sRGB, lighting is linear."""

from __future__ import annotations

import numpy as np

__all__ = ["srgb_to_linear", "linear_to_srgb"]


def srgb_to_linear(c) -> np.ndarray:
    """sRGB values in [0, 1] to linear light, float64, same shape."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(x) -> np.ndarray:
    """Linear light (clipped to [0, 1]) to sRGB values in [0, 1], float64, same shape."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
