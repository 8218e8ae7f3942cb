"""The painter's parameters and Hertzmann's (1998) style presets.

Names follow the paper: ``threshold`` T, ``radii`` R1..Rn, ``curvature`` f_c, ``blur`` f_sigma,
``alpha``, ``grid`` f_g, ``min_length``/``max_length`` (control points after the first), and the colour
jitters j_h, j_s, j_v, j_r, j_g, j_b. Heights (Hertzmann 2002) add ``brush``, ``relief`` and ``buildup``.

Jitter convention (the paper does not give one; this is Hertzmann's own code's): every jitter is
added, ``j * (u - 1/2)`` with ``u`` uniform in [0, 1) per stroke: hue in turns, saturation, value and
each of R, G, B in units of their full range (0..1), then clipped. Added, not multiplied, it reaches
dark colours as much as light ones. The expressionist preset jitters *value* as the paper lists it
(Hertzmann's code sets saturation in its preset but passes the arguments swapped, so value is what it
jitters too).

Brush sizes are relative to the picture by default: ``radii`` in ``radii_unit = "%"`` are percent of the
photo's shorter side, so the same photo at 600x400 and at 4000x3000 gives the same painting, only sharper
(the presets' 2, 1, 0.5 % are Hertzmann's 8, 4, 2 px on a 400-pixel side). ``radii_unit = "px"`` takes
them as pixels whatever the size, as the paper does. :meth:`PaintParams.pixel_radii` resolves them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from ..validate import check_choice, check_number

__all__ = ["PaintParams", "STYLES", "DEFAULT_STYLE", "BRUSHES", "RADII_UNITS", "MAX_PAINT_PIXELS", "style_params"]

#: Brush textures impasto makes (see :mod:`impasto.painter.brush`).
BRUSHES = ("bristle", "round", "knife")

#: The style a painting takes unless told otherwise.
DEFAULT_STYLE = "impressionist"
#: How colour jitter is applied (:func:`impasto.painter.strokes.jitter_colors`), as ``params.json`` says it.
JITTER_RULE = ("added: hue + j_h (u - 1/2) turns; saturation, value, R, G and B + j (u - 1/2) of their full range, "
               "then clipped; u uniform in [0, 1) per stroke and channel")
#: How strokes combine on the canvas (:mod:`impasto.gl.canvas` does it), both channels by one opacity
#: ``a = alpha * coverage * brush opacity``: the colour, and the height in pixels (``below``: the dried paint of
#: the layers before; ``base``: rising with paint order within the layer to ``buildup * relief * R``).
COLOUR_OVER = "colour <- (1 - a) colour + a paint"
HEIGHT_OVER = "height <- (1 - a) height + a (below + base + load * pressure * relief * R * brush_height)"
#: The compositing as ``params.json`` says it.
COMPOSITING = (
    f"Strokes are composited in paint order with the 'over' operator by their opacity a = alpha * coverage * "
    f"brush opacity: {COLOUR_OVER}; {HEIGHT_OVER}. below is the paint of the earlier layers, dried (valleys narrower "
    "than R/2 bridged), so later paint lies on it and never engraves it; base rises with paint order within the "
    "layer from 0 to buildup * relief * R, so a stroke over a neighbour shows its edge as a step; a stroke hidden "
    "under later ones of its layer leaves no relief (Hertzmann 2002). Heights are in pixels, divided by the "
    "photo's height in pixels (object units) and normalised to [0, 1]; height_scale restores object units."
)
#: How ``radii`` are given: percent of the photo's shorter side, or pixels.
RADII_UNITS = ("%", "px")
#: The shorter side (pixels) at which relative radii are the paper's: the presets' 2, 1, 0.5 % are 8, 4, 2 px.
REFERENCE_SIDE = 400
#: The smallest brush radius a painting gets, pixels (relative radii on a small photo are raised to it).
MIN_PIXEL_RADIUS = 1.0

#: The largest photo ``impasto paint`` takes (width x height), stated in every refusal.
MAX_PAINT_PIXELS = 36_000_000


#: The range of every numeric paint parameter (keyword bounds for :func:`impasto.validate.check_number`),
#: written once: :class:`PaintParams` and the ``impasto paint`` options both check against it.
PARAM_RANGES: dict[str, dict[str, Any]] = {
    "threshold": dict(minimum=0, maximum=1000),
    "curvature": dict(minimum=0, maximum=1),
    "blur": dict(minimum=0, maximum=16),
    "alpha": dict(minimum=0, exclusive_minimum=True, maximum=1),
    "grid": dict(minimum=0, exclusive_minimum=True, maximum=16),
    "relief": dict(minimum=0, maximum=100),
    "buildup": dict(minimum=0, maximum=100),
    **{f"jitter_{c}": dict(minimum=0, maximum=4) for c in ("hue", "saturation", "value", "red", "green", "blue")},
    "radius": dict(minimum=0.5, maximum=256),  # pixels
    "radius_percent": dict(minimum=0.01, maximum=50),  # percent of the shorter side
    "min_length": dict(minimum=0, maximum=1000, integer=True),
    "max_length": dict(minimum=0, maximum=1000, integer=True),
    "seed": dict(minimum=0, maximum=2**63 - 1, integer=True),
    "max_side": dict(minimum=4, maximum=65536, integer=True),
}
_FLOAT_PARAMS = ("threshold", "curvature", "blur", "alpha", "grid", "relief", "buildup",
                 *(f"jitter_{c}" for c in ("hue", "saturation", "value", "red", "green", "blue")))


@dataclass(frozen=True)
class PaintParams:
    """Everything that decides a painting; written to ``params.json`` and read back from it.

    Brush radii are in ``radii_unit`` (percent of the photo's shorter side by default; see the module's
    notes), other lengths in brush radii or control points; colours are sRGB values 0..255 as in the paper.
    """

    style: str = DEFAULT_STYLE
    threshold: float = 100.0  # T: area error (RGB distance, 0..441) above which a cell is repainted (see layer_threshold)
    radii: tuple[float, ...] = (2.0, 1.0, 0.5)  # brush radii, painted largest first, in radii_unit
    radii_unit: str = "%"  # "%": percent of the photo's shorter side; "px": pixels
    curvature: float = 1.0  # f_c: 1 follows the gradient normal fully, 0 goes straight
    blur: float = 0.5  # f_sigma: reference blurred with sigma = blur * R
    alpha: float = 1.0  # stroke opacity
    grid: float = 1.0  # f_g: grid step = grid * R
    min_length: int = 4
    max_length: int = 16
    jitter_hue: float = 0.0
    jitter_saturation: float = 0.0
    jitter_value: float = 0.0
    jitter_red: float = 0.0
    jitter_green: float = 0.0
    jitter_blue: float = 0.0
    brush: str = "bristle"  # brush texture preset
    relief: float = 0.5  # paint thickness at the stroke's start, in units of its radius
    buildup: float = 0.5  # how far a layer's later strokes rise above its earlier ones, in units of their relief
    seed: int = 0
    max_side: int | None = None  # photos with a longer side are scaled down to it first (Lanczos); None: as they are

    def __post_init__(self):
        radii = self.radii
        if isinstance(radii, (int, float)):
            radii = (radii,)
        try:
            if isinstance(radii, (str, bytes, dict)):
                raise TypeError
            check_choice("radii_unit", self.radii_unit, RADII_UNITS)
            bounds = PARAM_RANGES["radius" if self.radii_unit == "px" else "radius_percent"]
            radii = tuple(float(check_number("radius", r, **bounds)) for r in radii)
            if len(radii) > 16:
                raise InputError(f"radii must name at most 16 brush radii; got {len(radii)}")
        except TypeError:
            raise InputError(f"radii must be a list of brush radii in pixels; got {self.radii!r}") from None
        if not radii:
            raise InputError("radii must name at least one brush radius; got none")
        object.__setattr__(self, "radii", tuple(sorted(set(radii), reverse=True)))
        for name in _FLOAT_PARAMS:  # stored as checked floats: "0.5" from a params.json is refused
            object.__setattr__(self, name, check_number(name, getattr(self, name), **PARAM_RANGES[name]))
        lo = check_number("min_length", self.min_length, **PARAM_RANGES["min_length"])
        hi = check_number("max_length", self.max_length, **PARAM_RANGES["max_length"])
        if lo > hi:
            raise InputError(f"min_length must not exceed max_length; got min_length {lo} > max_length {hi}")
        object.__setattr__(self, "min_length", lo)
        object.__setattr__(self, "max_length", hi)
        check_choice("radii_unit", self.radii_unit, RADII_UNITS)
        check_choice("brush", self.brush, BRUSHES)
        check_choice("style", self.style, STYLES)
        object.__setattr__(self, "seed", check_number("seed", self.seed, **PARAM_RANGES["seed"]))
        if self.max_side is not None:
            object.__setattr__(self, "max_side", check_number("max_side", self.max_side, **PARAM_RANGES["max_side"]))

    def pixel_radii(self, shape: tuple[int, ...]) -> tuple[float, ...]:
        """The brush radii in pixels for a photo of ``shape`` (rows, cols[, ...]), largest first, once each.

        Relative radii are ``radius / 100 * min(rows, cols)``, at least :data:`MIN_PIXEL_RADIUS`.
        """
        if self.radii_unit == "px":
            return self.radii
        side = min(int(shape[0]), int(shape[1]))
        return tuple(sorted({max(MIN_PIXEL_RADIUS, r * side / 100.0) for r in self.radii}, reverse=True))

    def reference_radius(self, radius: float, shape: tuple[int, ...]) -> float:
        """What the pixel radius ``radius`` of a photo of ``shape`` is on a :data:`REFERENCE_SIDE` side:
        itself for radii in pixels. The painter's thresholds go by it, so relative radii give the same
        painting at any size (see :func:`impasto.painter.layers.layer_threshold`)."""
        if self.radii_unit == "px":
            return radius
        return radius * REFERENCE_SIDE / min(int(shape[0]), int(shape[1]))

    def replace(self, **changes) -> "PaintParams":
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise InputError(f"unknown paint parameter(s) {', '.join(unknown)}; known: {', '.join(PARAM_NAMES)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["radii"] = list(self.radii)
        return d

    @classmethod
    def from_dict(cls, data: dict) -> "PaintParams":
        if not isinstance(data, dict):
            raise InputError(f"paint parameters must be a table of names and values; got {type(data).__name__}")
        unknown = sorted(set(data) - set(PARAM_NAMES))
        if unknown:
            raise InputError(f"unknown paint parameter(s) {', '.join(unknown)}; known: {', '.join(PARAM_NAMES)}")
        d = dict(data)
        if "radii" in d and "radii_unit" not in d:
            d["radii_unit"] = "px"  # written before radii could be relative: they were pixels
        if "radii" in d and isinstance(d["radii"], list):
            d["radii"] = tuple(d["radii"])
        return cls(**d)


PARAM_NAMES = tuple(f.name for f in dataclasses.fields(PaintParams))

#: Hertzmann (1998), section 4, table of styles (radii in percent of the shorter side: the paper's 8, 4, 2 px
#: on a 400-pixel side). The unnamed parameters keep the impressionist values.
STYLES: dict[str, dict] = {
    "impressionist": dict(threshold=100, radii=(2, 1, 0.5), curvature=1, blur=0.5, alpha=1, grid=1, min_length=4, max_length=16),
    "expressionist": dict(threshold=50, radii=(2, 1, 0.5), curvature=0.25, blur=0.5, alpha=0.7, grid=1, min_length=10, max_length=16,
                          jitter_value=0.5),
    "colorist-wash": dict(threshold=200, radii=(2, 1, 0.5), curvature=1, blur=0.5, alpha=0.5, grid=1, min_length=4, max_length=16,
                          jitter_red=0.3, jitter_green=0.3, jitter_blue=0.3),
    "pointillist": dict(threshold=100, radii=(1, 0.5), curvature=1, blur=0.5, alpha=1, grid=0.5, min_length=0, max_length=0,
                        jitter_hue=0.3, jitter_value=1.0, brush="round"),
}


def style_params(style: str = DEFAULT_STYLE, **overrides) -> PaintParams:
    """The preset ``style`` with ``overrides`` (parameters left None keep the preset's value).

    ``radii`` given without ``radii_unit`` are pixels (``radii=(16, 8, 4)``); the presets' are relative.
    """
    check_choice("style", style, STYLES)
    given = {k: v for k, v in overrides.items() if v is not None}
    if "radii" in given:
        given.setdefault("radii_unit", "px")
    values = {**STYLES[style], **given}
    values["style"] = style
    unknown = sorted(set(values) - set(PARAM_NAMES))
    if unknown:
        raise InputError(f"unknown paint parameter(s) {', '.join(unknown)}; known: {', '.join(PARAM_NAMES)}")
    return PaintParams(**values)
