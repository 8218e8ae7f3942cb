"""Data that ships with impasto: the photo ``impasto demo`` paints (see ``data/README.md``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["demo_photo_path", "demo_photo"]


def demo_photo_path() -> Path:
    """Path of the bundled demo photo: "Coffee cup" by Rachel Michetti (CC0), 600 x 400 sRGB."""
    return Path(str(resources.files("impasto").joinpath("data", "coffee.png")))


def demo_photo() -> np.ndarray:
    """The bundled demo photo as ``uint8 (400, 600, 3)`` sRGB."""
    from .io import read_painting

    return read_painting(demo_photo_path())
