"""impasto: paintings that stand out of the screen.

A painting (the decal) and the relief of its paint (a heightfield) drawn as a lit 3D surface with
OpenGL shaders: normal mapping, displacement mapping in the vertex shader, and both (Ryoo,
"Surface Detailed Painterly Rendering Using Heightfield Map"), and a painter that makes both from any
photo (Hertzmann 1998 strokes with Hertzmann 2002 paint texture). ``import impasto`` needs no OpenGL;
the renderer and the painter create their context when first used.
"""

from ._version import __version__
from .animate import animate
from .capture import capture
from .errors import GLUnavailableError, ImpastoError, InputError, ShaderError
from .heightfield import NORMAL_FILTERS, decode_normal_map, encode_normal_map, gradient_uv, normals
from .io import read_height, read_painting, write_png
from .painter import STYLES, Painting, PaintParams, paint
from .painter.replay import repaint
from .render import build_settings, render
from .scene import CAMERA_PRESETS, MODES, Camera, DirectionalLight, Light, Material, PointLight, RenderSettings

__all__ = [
    "__version__",
    "render",
    "animate",
    "capture",
    "build_settings",
    "paint",
    "repaint",
    "Painting",
    "PaintParams",
    "STYLES",
    "RenderSettings",
    "Material",
    "Light",
    "DirectionalLight",
    "PointLight",
    "Camera",
    "MODES",
    "CAMERA_PRESETS",
    "NORMAL_FILTERS",
    "normals",
    "gradient_uv",
    "encode_normal_map",
    "decode_normal_map",
    "read_painting",
    "read_height",
    "write_png",
    "ImpastoError",
    "InputError",
    "GLUnavailableError",
    "ShaderError",
]
