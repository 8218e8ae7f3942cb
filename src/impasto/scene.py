"""Plain, OpenGL-free descriptions of what to draw: material, light, camera and render settings.

All positions and directions are in object space: the painting lies on z = 0, x to the right, y up,
z out of the painting towards the viewer; the painting is 1 unit tall (docs/DESIGN.md). Angles are in
degrees. Colours of the material are linear RGB; the background is sRGB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .errors import InputError
from .heightfield import DEFAULT_HEIGHT_SCALE, DEFAULT_NORMAL_FILTER, NORMAL_FILTERS
from .mesh import mesh_source
from .validate import RANGES, check_choice, check_range, check_vector, parse_size

__all__ = [
    "MODES",
    "DEFAULT_HEIGHT_SCALE",
    "WIREFRAME",
    "CAMERA_PRESETS",
    "SHADING",
    "Material",
    "Light",
    "DirectionalLight",
    "PointLight",
    "LIGHTS",
    "Camera",
    "CameraPose",
    "RenderSettings",
    "direction_from_angles",
    "light_angles",
]

#: Render modes (docs/DESIGN.md): geometry and normal used.
MODES = ("texture", "normal", "displacement", "both")
WIREFRAME = ("off", "overlay", "only")
CAMERA_PRESETS = ("top", "oblique", "grazing")
#: The default raking light: from the upper left, 50 degrees above the painting.
DEFAULT_LIGHT_AZIMUTH = 135.0
DEFAULT_LIGHT_ELEVATION = 50.0
#: What the fragment shader outputs: lit colour, or the shading normal as a colour (inspection view).
SHADING = ("lit", "normals")


def direction_from_angles(azimuth: float, elevation: float) -> tuple[float, float, float]:
    """Unit vector at ``azimuth`` (counter-clockwise from +x, in the painting's plane) and ``elevation``
    (above the plane; 90 = straight out of the painting)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    return (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))


def light_angles(light) -> tuple[float, float]:
    """The azimuth and elevation (degrees, as :func:`direction_from_angles` takes them) of a light: a
    directional light's direction, a point light's position seen from the painting's centre."""
    x, y, z = light.position if isinstance(light, PointLight) else light.direction
    n = math.sqrt(x * x + y * y + z * z) or 1.0
    return math.degrees(math.atan2(y, x)), math.degrees(math.asin(max(-1.0, min(1.0, z / n))))


@dataclass(frozen=True)
class Material:
    """The paper's Blinn-Phong material (``LMd``, ``LMs``, ``ambient``, ``shininess``, ``blend``).

    ``color = diffuse * (max(N.L, 0) V + ambient A) * mix(unpainted, decal, blend) + specular * spec * V``
    with ``spec = N.L > 0 ? max(N.H, 0) ** shininess : 0``, in linear RGB; ``V`` is the light's
    visibility past the relief and ``A`` the ambient occlusion (1 without shadows and occlusion:
    :attr:`RenderSettings.shadows`, :attr:`RenderSettings.occlusion`). ``blend = 0`` drops the decal
    (the paper's lighting-only view, Fig. 4c) for grey paint of albedo ``unpainted``: the paper's white
    (1) is lit past white by the default light (about 3/4 of the surface clipped at 255), 0.6 keeps every
    lit slope below it.
    """

    ambient: float = 0.2
    diffuse: tuple[float, float, float] = (1.0, 1.0, 1.0)
    specular: tuple[float, float, float] = (0.25, 0.25, 0.25)
    shininess: float = 32.0
    blend: float = 1.0
    unpainted: float = 0.6

    def __post_init__(self):
        object.__setattr__(self, "ambient", check_range("ambient", self.ambient, "light"))
        object.__setattr__(self, "diffuse", check_vector("diffuse", self.diffuse, 3, **RANGES["light"]))
        object.__setattr__(self, "specular", check_vector("specular", self.specular, 3, **RANGES["light"]))
        object.__setattr__(self, "shininess", check_range("shininess", self.shininess))
        object.__setattr__(self, "blend", check_range("blend", self.blend))
        object.__setattr__(self, "unpainted", check_range("unpainted", self.unpainted, "blend"))


@dataclass(frozen=True)
class DirectionalLight:
    """A light infinitely far away: ``direction`` points *towards* it (object space; normalised here)."""

    direction: tuple[float, float, float] = direction_from_angles(DEFAULT_LIGHT_AZIMUTH, DEFAULT_LIGHT_ELEVATION)
    kind: ClassVar[str] = "directional"

    def __post_init__(self):
        d = check_vector("light direction", self.direction, 3)
        length = math.hypot(*d)  # no overflow: 1e200,0,0 is +x, not the zero vector
        if length == 0:
            raise InputError("light direction must not be the zero vector; got 0,0,0")
        if abs(length - 1.0) > 4e-16:  # a unit vector is kept bit for bit (settings files round-trip)
            d = tuple(c / length for c in d)
        object.__setattr__(self, "direction", d)


@dataclass(frozen=True)
class PointLight:
    """A light at ``position`` (object space), as the paper's listings place theirs."""

    position: tuple[float, float, float] = (0.0, 0.0, 2.0)
    kind: ClassVar[str] = "point"

    def __post_init__(self):
        object.__setattr__(self, "position", check_vector("light position", self.position, 3, **RANGES["position"]))


#: The kinds of light, by the name settings files give them.
LIGHTS = {cls.kind: cls for cls in (DirectionalLight, PointLight)}


class Light:
    """Ways to make a light: :meth:`directional`, :meth:`raking` (a directional light given by its angles)
    and :meth:`point`; they return a :class:`DirectionalLight` or a :class:`PointLight`."""

    def __new__(cls, *args, **kwargs):
        raise TypeError("impasto.Light is not a light: use Light.directional, Light.raking or Light.point "
                        "(or DirectionalLight / PointLight)")

    @staticmethod
    def directional(direction) -> DirectionalLight:
        return DirectionalLight(direction)

    @staticmethod
    def raking(azimuth: float = DEFAULT_LIGHT_AZIMUTH, elevation: float = DEFAULT_LIGHT_ELEVATION) -> DirectionalLight:
        """A directional light from ``azimuth`` degrees, ``elevation`` degrees above the painting."""
        az = check_range("light azimuth", azimuth, "azimuth")
        el = check_range("light elevation", elevation, "elevation")
        return DirectionalLight(direction_from_angles(az, el))

    @staticmethod
    def point(position) -> PointLight:
        return PointLight(position)


@dataclass(frozen=True)
class CameraPose:
    """A :class:`Camera` resolved: its preset's values with the overrides applied.

    ``distance`` is the perspective eye's distance from the framed centre (object units), None where the
    preset frames the painting; an orthographic camera has none. ``zoom`` magnifies the framed view
    (2: everything twice as large), in either projection; ``pan`` moves the view along the image's
    right and up axes (object units).
    """

    preset: str
    azimuth: float
    elevation: float
    fov: float
    orthographic: bool
    distance: float | None
    zoom: float
    pan: tuple[float, float]


@dataclass(frozen=True)
class Camera:
    """A camera preset with optional overrides.

    ``top`` looks straight down the -z axis with an orthographic projection that frames the painting
    exactly; ``oblique`` and ``grazing`` are perspective views from in front of the painting's bottom
    edge (azimuth -90), 45 and 20 degrees above its plane. Presets frame the *flat* painting (or the
    undisplaced mesh), whatever the height scale, so that views at different height scales line up
    pixel for pixel.

    Overrides: ``azimuth``, ``elevation`` (degrees); ``distance``, the perspective eye's distance from
    the painting's centre (object units; the framing's scale is kept, so nearer is larger); ``fov``,
    the vertical field of view of a perspective view (degrees); ``zoom``, a magnification of the framed
    view (1: as framed), the top view's only zoom; ``pan``, the view moved along the image's right and
    up axes (object units), as a viewer's pan does.
    """

    preset: str = "top"
    azimuth: float | None = None
    elevation: float | None = None
    distance: float | None = None
    fov: float | None = None
    pan: tuple[float, float] | None = None
    zoom: float | None = None

    _DEFAULTS: ClassVar[dict[str, dict[str, Any]]] = {
        "top": dict(azimuth=-90.0, elevation=90.0, fov=30.0, orthographic=True),
        "oblique": dict(azimuth=-90.0, elevation=45.0, fov=30.0, orthographic=False),
        "grazing": dict(azimuth=-90.0, elevation=20.0, fov=30.0, orthographic=False),
    }

    def __post_init__(self):
        check_choice("camera", self.preset, CAMERA_PRESETS)
        if self.azimuth is not None:
            object.__setattr__(self, "azimuth", check_range("azimuth", self.azimuth))
        if self.elevation is not None:
            object.__setattr__(self, "elevation", check_range("elevation", self.elevation))
        if self.distance is not None:
            if self._DEFAULTS[self.preset]["orthographic"]:
                raise InputError(f"distance is a perspective camera's; the {self.preset} view is orthographic: "
                                 f"zoom it instead; got distance {self.distance!r}")
            object.__setattr__(self, "distance", check_range("distance", self.distance))
        if self.fov is not None:
            object.__setattr__(self, "fov", check_range("fov", self.fov))
        if self.pan is not None:
            object.__setattr__(self, "pan", check_vector("pan", self.pan, 2, **RANGES["position"]))
        if self.zoom is not None:
            object.__setattr__(self, "zoom", check_range("zoom", self.zoom))

    def resolved(self) -> CameraPose:
        """The preset's values with the overrides applied."""
        d = self._DEFAULTS[self.preset]
        pick = lambda name: getattr(self, name) if getattr(self, name) is not None else d[name]  # noqa: E731
        return CameraPose(self.preset, pick("azimuth"), pick("elevation"), pick("fov"), d["orthographic"],
                          self.distance, self.zoom if self.zoom is not None else 1.0,
                          self.pan if self.pan is not None else (0.0, 0.0))

    def replace(self, **changes) -> "Camera":
        """A copy with some overrides changed."""
        return replace(self, **changes)


@dataclass(frozen=True)
class RenderSettings:
    """Everything that decides one image, besides the painting and heightfield themselves.

    Attributes
    ----------
    mode : {"texture", "normal", "displacement", "both"}
        See the table in docs/DESIGN.md.
    height_scale : float
        Object units per unit of height; the painting is 1 unit tall.
    midlevel : float
        Height that stays on the surface: offset = height_scale * (h - midlevel).
    normal_filter : {"central", "sobel", "scharr", "paper"}
    grid : int or None
        Segments of the built-in mesh along the painting's height (None: ``default_grid``).
    mesh : str or Path
        A built-in's name, ``plane``, ``sphere``, ``cylinder`` or ``torus`` (a str), or a mesh file with UVs
        (a Path; any other string is taken as a file's path).
    size : (int, int) or None
        Output (width, height) in pixels; None: the painting's own size.
    samples : int
        Multisampling samples per pixel (1 = none). A straight-down view that the flat plane fills edge to
        edge has no edges to smooth and is drawn with one (:meth:`impasto.gl.Renderer.edgeless`).
    wireframe : {"off", "overlay", "only"}
    background : (float, float, float)
        sRGB in [0, 1].
    shading : {"lit", "normals"}
        ``normals`` shows the shading normal as a colour, ``(n + 1) / 2`` (inspection view).
    shadows : bool
        The relief casts shadows on itself from the light (modes with relief: ``normal``, ``displacement``,
        ``both``); exact on the plane (:func:`impasto.heightfield.light_visibility`).
    occlusion : bool
        Ambient light reaches crevices less than ridges (:func:`impasto.heightfield.ambient_occlusion`).
    light_size : float
        The light's angular diameter in degrees, for soft shadows (0: hard; 4: a studio lamp's).
    """

    mode: str = "both"
    height_scale: float = DEFAULT_HEIGHT_SCALE
    midlevel: float = 0.0
    normal_filter: str = DEFAULT_NORMAL_FILTER
    grid: int | None = None
    mesh: str | Path = "plane"
    size: tuple[int, int] | None = None
    samples: int = 4
    wireframe: str = "off"
    background: tuple[float, float, float] = (0.08, 0.08, 0.09)
    shading: str = "lit"
    shadows: bool = True
    occlusion: bool = True
    light_size: float = 4.0
    material: Material = field(default_factory=Material)
    light: DirectionalLight | PointLight = field(default_factory=DirectionalLight)
    camera: Camera = field(default_factory=Camera)

    def __post_init__(self):
        check_choice("mode", self.mode, MODES)
        object.__setattr__(self, "height_scale", check_range("height_scale", self.height_scale))
        object.__setattr__(self, "midlevel", check_range("midlevel", self.midlevel))
        check_choice("normal_filter", self.normal_filter, NORMAL_FILTERS)
        if self.grid is not None:
            object.__setattr__(self, "grid", check_range("grid", self.grid))
        object.__setattr__(self, "mesh", mesh_source(self.mesh))
        if self.size is not None:
            object.__setattr__(self, "size", parse_size("size", self.size))
        samples = check_range("samples", self.samples)
        object.__setattr__(self, "samples", samples)
        check_choice("wireframe", self.wireframe, WIREFRAME)
        bg = check_vector("background", self.background, 3, minimum=0)
        if max(bg) > 1:
            raise InputError(f"background must be sRGB in [0, 1] here; got {self.background!r}")
        object.__setattr__(self, "background", bg)
        check_choice("shading", self.shading, SHADING)
        for name in ("shadows", "occlusion"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise InputError(f"{name} must be True or False; got {getattr(self, name)!r}")
            object.__setattr__(self, name, bool(getattr(self, name)))
        object.__setattr__(self, "light_size", check_range("light_size", self.light_size))
        for name, kinds in (("material", (Material,)), ("light", tuple(LIGHTS.values())), ("camera", (Camera,))):
            if not isinstance(getattr(self, name), kinds):
                expected = " or ".join(f"impasto.{k.__name__}" for k in kinds)
                raise InputError(f"{name} must be an {expected}; got {type(getattr(self, name)).__name__}")

    def replace(self, **changes) -> "RenderSettings":
        """A copy with some fields changed (``material``/``light``/``camera`` replaced whole)."""
        return replace(self, **changes)

    @property
    def displaced(self) -> bool:
        return self.mode in ("displacement", "both")

    @property
    def pixel_normals(self) -> bool:
        return self.mode in ("normal", "both")


def default_grid(height_rows: int) -> int:
    """Default segments along the painting's height: one per heightfield row, at most 256."""
    return int(max(1, min(int(height_rows), 256)))

