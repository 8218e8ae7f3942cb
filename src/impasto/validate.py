"""The one place where user input is checked.

Each function raises :class:`~impasto.errors.InputError` whose message names the parameter, what a
valid value looks like and what came, e.g. ``height must be a 2-D array of shape (H, W); got shape
(512, 512, 4)``.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

import numpy as np

from .errors import InputError

__all__ = [
    "RANGES",
    "check_range",
    "check_choice",
    "check_finite_array",
    "check_number",
    "check_vector",
    "parse_vector",
    "parse_size",
    "parse_color255",
    "as_painting",
    "as_height",
]


#: The range of every numeric setting, by parameter name: keyword bounds for :func:`check_number` (and
#: :func:`check_vector`, for each coordinate). Written once: the settings classes, the exports and the
#: command line's options all check against these, and the wide ones only keep results from
#: overflowing, vanishing or making no picture.
RANGES: dict[str, dict[str, Any]] = {
    "height_scale": dict(minimum=-100.0, maximum=100.0),  # object units per unit of height; the painting is 1 unit tall
    "midlevel": dict(minimum=-1000.0, maximum=1000.0),  # height that stays on the surface
    "azimuth": dict(minimum=-1e6, maximum=1e6),  # degrees, counter-clockwise from +x
    "elevation": dict(minimum=-90.0, maximum=90.0),  # degrees above the painting's plane
    "distance": dict(minimum=0.0, exclusive_minimum=True, maximum=1e4),  # a perspective eye's, object units
    "fov": dict(minimum=0.0, exclusive_minimum=True, maximum=179.0),  # vertical field of view, degrees
    "zoom": dict(minimum=1e-3, maximum=1e3),  # magnification of the framed view
    "position": dict(minimum=-1e4, maximum=1e4),  # a point light's or a pan's coordinates, object units
    "light_distance": dict(minimum=0.25, maximum=1e4),  # a capture's near lights from the painting's centre, painting heights
    "light": dict(minimum=0.0, maximum=100.0),  # ambient, and each channel of diffuse and specular
    "shininess": dict(minimum=0.0, maximum=1e4),  # Blinn-Phong exponent
    "blend": dict(minimum=0.0, maximum=1.0),  # decal blend: 1 = painting, 0 = lighting only
    "light_size": dict(minimum=0.0, maximum=90.0),  # the light's angular diameter, degrees (soft shadows)
    "grid": dict(minimum=1, maximum=4096, integer=True),  # mesh segments along the painting's height
    "export_grid": dict(minimum=1, maximum=8192, integer=True),  # the same, of an exported mesh
    "samples": dict(minimum=1, maximum=16, integer=True),  # multisampling samples per pixel
    "quality": dict(minimum=1, maximum=100, integer=True),  # a JPEG's or WebP's quality
}


def check_range(name: str, value, key: str | None = None, **kw) -> float:
    """:func:`check_number` within ``RANGES[key]`` (``key`` defaults to ``name``); ``kw`` narrows or adds
    to those bounds (``text=True`` for what was typed)."""
    return check_number(name, value, **{**RANGES[key or name], **kw})


def check_choice(name: str, value: str, choices: Iterable[str]) -> str:
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{name} must be one of {', '.join(choices)}; got {value!r}")
    return value


def check_number(
    name: str,
    value,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: bool = False,
    integer: bool = False,
    text: bool = False,
) -> float:
    """Check a finite real number within bounds; return it as float (or int if ``integer``).

    A string is a number only where ``text`` says it was typed (the command line); from the API or a
    settings file, ``"0.5"`` is refused like any other string."""
    try:
        if isinstance(value, bool) or (isinstance(value, (str, bytes)) and not text):
            raise TypeError
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be a number; got {value!r}") from None
    if not math.isfinite(number):
        raise InputError(f"{name} must be a finite number; got {value!r}")
    if integer:
        if number != int(number):
            raise InputError(f"{name} must be a whole number; got {value!r}")
        number = int(number)
    if minimum is not None:
        if exclusive_minimum and not number > minimum:
            raise InputError(f"{name} must be greater than {minimum:g}; got {value!r}")
        if not exclusive_minimum and number < minimum:
            raise InputError(f"{name} must be at least {minimum:g}; got {value!r}")
    if maximum is not None and number > maximum:
        raise InputError(f"{name} must be at most {maximum:g}; got {value!r}")
    return number


def check_vector(name: str, value, length: int = 3, *, minimum: float | None = None,
                 maximum: float | None = None) -> tuple[float, ...]:
    """Check a sequence of ``length`` finite numbers (each within ``minimum``..``maximum`` if given)."""
    if isinstance(value, str):
        return parse_vector(name, value, length, minimum=minimum, maximum=maximum)
    try:
        if isinstance(value, (bytes, dict)) or any(isinstance(v, (bool, str, bytes)) for v in value):
            raise TypeError
        items = [float(v) for v in value]
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be {length} numbers; got {value!r}") from None
    if len(items) != length:
        raise InputError(f"{name} must be {length} numbers; got {len(items)} ({value!r})")
    for v in items:
        if not math.isfinite(v):
            raise InputError(f"{name} must be finite numbers; got {value!r}")
        if minimum is not None and v < minimum:
            raise InputError(f"{name} must be numbers of at least {minimum:g}; got {value!r}")
        if maximum is not None and v > maximum:
            raise InputError(f"{name} must be numbers of at most {maximum:g}; got {value!r}")
    return tuple(items)


def parse_vector(name: str, text: str, length: int = 3, *, minimum: float | None = None,
                 maximum: float | None = None) -> tuple[float, ...]:
    """Parse ``"X,Y,Z"`` (commas, optional spaces) into a tuple of floats."""
    parts = [p for p in text.replace(" ", "").split(",")]
    example = ",".join(["1"] * length)
    try:
        items = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{name} must be {length} comma-separated numbers such as {example}; got {text!r}") from None
    if len(items) != length:
        raise InputError(f"{name} must be {length} comma-separated numbers such as {example}; got {text!r}")
    return check_vector(name, items, length, minimum=minimum, maximum=maximum)


def parse_size(name: str, value) -> tuple[int, int]:
    """Parse an image size ``"WxH"`` (or a ``(W, H)`` pair) of positive whole numbers."""
    if isinstance(value, str):
        parts = value.lower().split("x")
        try:
            if len(parts) != 2:
                raise ValueError
            w, h = int(parts[0]), int(parts[1])
        except ValueError:
            raise InputError(f"{name} must be WIDTHxHEIGHT in pixels, such as 1024x768; got {value!r}") from None
    else:
        try:
            if isinstance(value, (str, bytes, dict)) or len(value) != 2:
                raise TypeError
            w, h = (int(check_number(name, v, integer=True)) for v in value)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be (width, height) in pixels; got {value!r}") from None
    if w <= 0 or h <= 0:
        raise InputError(f"{name} must be positive, such as 1024x768; got {w}x{h}")
    if w > 16384 or h > 16384:
        raise InputError(f"{name} must be at most 16384 pixels a side; got {w}x{h}")
    return w, h


def parse_color255(name: str, value) -> tuple[float, float, float]:
    """An sRGB colour as ``"R,G,B"`` in 0..255 or ``"#rrggbb"``; returned as three floats in [0, 1]."""
    if isinstance(value, str) and value.startswith("#"):
        text = value[1:]
        if len(text) != 6:
            raise InputError(f"{name} must be R,G,B in 0..255 or #rrggbb; got {value!r}")
        try:
            r, g, b = (float(int(text[i : i + 2], 16)) for i in (0, 2, 4))
        except ValueError:
            raise InputError(f"{name} must be R,G,B in 0..255 or #rrggbb; got {value!r}") from None
    else:
        r, g, b = check_vector(name, value, 3, minimum=0.0)
        if max(r, g, b) > 255:
            raise InputError(f"{name} must be R,G,B in 0..255 or #rrggbb; got {value!r}")
    return r / 255.0, g / 255.0, b / 255.0


def check_finite_array(name: str, array: np.ndarray, *, ndim: Sequence[int], what: str) -> np.ndarray:
    """Check the array's dimensionality, that it is not empty and holds no NaN or infinity."""
    if array.ndim not in ndim:
        raise InputError(f"{name} must be {what}; got an array of shape {array.shape}")
    if array.size == 0 or 0 in array.shape:
        raise InputError(f"{name} must not be empty; got an array of shape {array.shape}")
    if np.issubdtype(array.dtype, np.floating) and not np.isfinite(array).all():
        bad = int((~np.isfinite(array)).sum())
        raise InputError(f"{name} holds {bad} NaN or infinite value(s); heights must be finite")
    return array


# ---------------------------------------------------------------------- arrays


def as_painting(array, name: str = "painting") -> np.ndarray:
    """Return a painting as ``uint8 (H, W, 3)`` sRGB.

    Parameters
    ----------
    array : array_like of shape (H, W), (H, W, 3) or (H, W, 4)
        ``uint8`` or ``uint16`` (scaled to 8 bits) or float in [0, 1]. Grey is repeated into three
        channels; an alpha channel is composited over white.
    """
    arr = np.asarray(array)
    check_finite_array(name, arr, ndim=(2, 3), what="an image of shape (H, W), (H, W, 3) or (H, W, 4)")
    if arr.ndim == 3 and arr.shape[2] not in (1, 2, 3, 4):
        raise InputError(f"{name} must have 1, 3 or 4 channels; got shape {arr.shape}")
    if arr.dtype == np.uint8 and arr.ndim == 3 and arr.shape[2] == 3:
        return np.ascontiguousarray(arr)  # already what the renderer takes: no conversion
    if arr.dtype == np.uint8:
        f = arr.astype(np.float32) / 255.0
    elif arr.dtype == np.uint16:
        f = arr.astype(np.float32) / 65535.0
    elif np.issubdtype(arr.dtype, np.floating):
        f = arr.astype(np.float32)
        if f.min() < 0.0 or f.max() > 1.0:
            raise InputError(f"{name} as floats must lie in [0, 1]; got values from {f.min():g} to {f.max():g}")
    elif arr.dtype == np.bool_:
        f = arr.astype(np.float32)
    else:
        raise InputError(f"{name} must be uint8, uint16 or float; got dtype {arr.dtype}")
    if f.ndim == 2:
        f = f[:, :, None]
    if f.shape[2] in (2, 4):  # grey+alpha or RGBA: composite over white
        alpha = f[:, :, -1:]
        f = f[:, :, :-1] * alpha + (1.0 - alpha)
    if f.shape[2] == 1:
        f = np.repeat(f, 3, axis=2)
    return np.ascontiguousarray(np.clip(np.rint(f * 255.0), 0, 255).astype(np.uint8))


def as_height(array, name: str = "height") -> np.ndarray:
    """Return a heightfield as ``float32 (H, W)``.

    Parameters
    ----------
    array : array_like of shape (H, W)
        ``uint8`` (divided by 255), ``uint16`` (divided by 65535) or float (as given, must be finite).
        An array of shape (H, W, C) is accepted only when its channels are equal (a grey image saved
        as RGB); a heightfield is one channel.
    """
    arr = np.asarray(array)
    check_finite_array(name, arr, ndim=(2, 3), what="a 2-D array of shape (H, W)")
    if arr.ndim == 3:
        channels = arr[:, :, : min(arr.shape[2], 3)]
        if not (channels == channels[:, :, :1]).all():
            raise InputError(
                f"{name} must be a 2-D array of shape (H, W) (one channel); got shape {arr.shape} "
                "with channels that differ"
            )
        arr = channels[:, :, 0]
    if arr.dtype == np.uint8:
        out = arr.astype(np.float32) / 255.0
    elif arr.dtype == np.uint16:
        out = arr.astype(np.float32) / 65535.0
    elif np.issubdtype(arr.dtype, np.floating) or arr.dtype == np.bool_:
        out = arr.astype(np.float32, copy=False)  # a float32 heightfield passes through uncopied
    else:
        raise InputError(f"{name} must be uint8, uint16 or float; got dtype {arr.dtype}")
    return np.ascontiguousarray(out)
