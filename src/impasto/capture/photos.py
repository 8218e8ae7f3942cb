"""Photos decoded for the capture: sRGB to linear light (16-bit and float kept), and their luminance."""

from __future__ import annotations

import warnings
from functools import cache
from pathlib import Path

import numpy as np

from ..color import srgb_to_linear


def linear_light(img: np.ndarray) -> np.ndarray:
    """An image as linear light in [0, 1], float32 (H, W, 3): sRGB decoded; 16-bit and float kept."""
    a = np.asarray(img)
    if a.ndim == 2:
        a = np.repeat(a[..., None], 3, axis=2)
    a = a[..., :3]
    if a.dtype == np.uint8:
        return _srgb_table(8)[a]
    if a.dtype == np.uint16:
        return _srgb_table(16)[a]
    return np.clip(a.astype(np.float32), 0, None)  # float: taken as linear already


@cache
def _srgb_table(bits: int) -> np.ndarray:
    """sRGB decoding of every ``bits``-bit value, looked up instead of computed per pixel (made when first
    needed: every impasto command imports this module, and the 16-bit table costs a few milliseconds)."""
    return srgb_to_linear(np.arange(2 ** bits) / (2 ** bits - 1)).astype(np.float32)


#: Rec. 709 luminance of linear RGB.
LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)


def linear_luminance(img: np.ndarray) -> np.ndarray:
    return linear_light(img) @ LUMA


def read_photo(path) -> np.ndarray:
    from ..io import _image_to_array, _open_image

    img = _open_image(Path(path), "photo")
    try:
        return _image_to_array(img)
    finally:
        img.close()


def colour_subsampled(path) -> bool:
    """Whether the photo at ``path`` stores its colour at a lower resolution than its luminance: a JPEG
    written with 4:2:0 or 4:2:2 chroma, as cameras and phones write them."""
    from PIL import Image, JpegImagePlugin

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as img:
                return img.format == "JPEG" and JpegImagePlugin.get_sampling(img) in (1, 2)
    except Exception:  # an unreadable or oversized photo (a DecompressionBombError is none of OSError's)
        return False  # (read_photo says what is wrong with it)
