"""Acquire: paint a photo with brush strokes (Hertzmann 1998) and record the relief they leave
(Hertzmann 2002), so that any photo becomes a painting with a heightfield.

``paint(photo, style=..., seed=...)`` returns a :class:`Painting`; :func:`impasto.folder.write_painting_folder`
writes what ``impasto paint`` writes. :func:`impasto.painter.replay.repaint` lays a painted folder's recorded
strokes down again, at any scale.
"""

from .layers import Painting, paint
from .params import BRUSHES, MAX_PAINT_PIXELS, STYLES, PaintParams, style_params

__all__ = ["paint", "Painting", "PaintParams", "STYLES", "BRUSHES", "MAX_PAINT_PIXELS", "style_params"]
