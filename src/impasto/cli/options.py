"""The command line's argument types and the option groups several commands share (their defaults,
ranges and help read from the settings classes)."""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..heightfield import NORMAL_FILTERS
from ..mesh import BUILTIN_MESHES
from ..painter.params import PARAM_RANGES
from ..render import RENDER_OPTIONS
from ..scene import (
    CAMERA_PRESETS,
    DEFAULT_LIGHT_AZIMUTH,
    DEFAULT_LIGHT_ELEVATION,
    MODES,
    SHADING,
    WIREFRAME,
    Camera,
    Material,
    RenderSettings,
)
from ..validate import RANGES, check_number, check_range, parse_color255, parse_size, parse_vector


def _arg(fn):
    """Wrap a validator so argparse reports its message as a usage error (exit code 2)."""

    def convert(text):
        try:
            return fn(text)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    convert.__name__ = fn.__name__
    return convert


def _vec3(name, minimum=None, maximum=None):
    return _arg(lambda t: parse_vector(name, t, 3, minimum=minimum, maximum=maximum))


def _num(name, **kw):
    return _arg(lambda t: check_number(name, t, text=True, **kw))


def _int(name, **kw):
    return _arg(lambda t: int(check_number(name, t, integer=True, text=True, **kw)))


def _on_off(option: str):
    def convert(text: str) -> bool:
        value = str(text).lower()
        if value not in ("on", "off"):
            raise argparse.ArgumentTypeError(f"{option} must be on or off; got {text!r}")
        return value == "on"

    convert.__name__ = option.lstrip("-")
    return convert


def _ranged(option: str, key: str | None = None):
    """The converter of ``option``, within the setting's range (:data:`impasto.validate.RANGES`, under
    ``key``, by default the option's name): the command line accepts exactly what the settings do."""
    key = key or option.lstrip("-").replace("-", "_")
    return _arg(lambda t: check_range(option, t, key, text=True))


def _ranged_vector(option: str, key: str, length: int = 3):
    return _arg(lambda t: parse_vector(option, t, length, **{k: v for k, v in RANGES[key].items() if k in ("minimum", "maximum")}))


def _radii(text: str) -> dict:
    """``--radii``: pixels (``8,4,2``) or percent of the photo's shorter side (``2%,1%,0.5%``), as the
    parameters ``radii`` and ``radii_unit``."""
    parts = [t for t in str(text).replace(" ", "").split(",") if t]
    example = "8,4,2 (pixels) or 2%,1%,0.5% (of the photo's shorter side)"
    if not parts:
        raise InputError(f"--radii must be brush radii, e.g. {example}; got {text!r}")
    percent = [t.endswith("%") for t in parts]
    if any(percent) and not all(percent):
        raise InputError(f"--radii must be all pixels or all percent, e.g. {example}; got {text!r}")
    if all(percent):
        return {"radii": tuple(check_number("--radii", t[:-1], text=True, **PARAM_RANGES["radius_percent"]) for t in parts),
                "radii_unit": "%"}
    return {"radii": tuple(check_number("--radii", t, text=True, **PARAM_RANGES["radius"]) for t in parts), "radii_unit": "px"}


def _param(option: str, key: str | None = None):
    """The converter of a paint option, within the parameter's range (:data:`PARAM_RANGES`)."""
    key = key or option.lstrip("-").replace("-", "_")
    return _arg(lambda t: check_number(option, t, text=True, **PARAM_RANGES[key]))


def _csv(values) -> str:
    return ",".join(f"{v:g}" for v in values)


#: What ``impasto view`` starts with where ``impasto render`` has the settings classes' defaults.
VIEW_DEFAULTS = {"camera": "oblique", "samples": 1}


def add_render_options(p: argparse.ArgumentParser, *, figures: bool = False, view: bool = False) -> None:
    """The render options, with the defaults read from the settings classes (one source of truth), or
    :data:`VIEW_DEFAULTS` for the viewer."""
    s, m = RenderSettings(), Material()
    camera_default = VIEW_DEFAULTS["camera"] if view else s.camera.preset
    samples_default = VIEW_DEFAULTS["samples"] if view else s.samples
    g = p.add_argument_group("surface")
    if not figures:
        g.add_argument("--mode", choices=MODES, help=f"{' | '.join(MODES)} (default {s.mode})")
    g.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S",
                   help=f"object units per unit of height; the painting is 1 unit tall (default {s.height_scale:g})")
    g.add_argument("--midlevel", type=_ranged("--midlevel"), metavar="M", help=f"height that stays on the surface (default {s.midlevel:g})")
    g.add_argument("--normal-filter", choices=NORMAL_FILTERS, help=f"{' | '.join(NORMAL_FILTERS)} (default {s.normal_filter})")
    if not figures:
        g.add_argument("--grid", type=_ranged("--grid"), metavar="N",
                       help="mesh segments along the painting's height (default: heightfield rows, at most 256)")
        g.add_argument("--mesh", metavar="|".join(BUILTIN_MESHES) + "|FILE",
                       help=f"surface to paint on (default {s.mesh}); FILE: OBJ/PLY/glTF with UVs")
        g = p.add_argument_group("camera")
        g.add_argument("--camera", choices=CAMERA_PRESETS,
                       help=f"top (orthographic, pixel-exact) | oblique | grazing (default {camera_default})")
        g.add_argument("--azimuth", type=_ranged("--azimuth"), metavar="DEG",
                       help="camera azimuth, counter-clockwise from +x (presets: -90, in front of the bottom edge)")
        g.add_argument("--elevation", type=_ranged("--elevation"), metavar="DEG", help="camera elevation above the painting's plane")
        g.add_argument("--distance", type=_ranged("--distance"), metavar="D",
                       help="perspective views: the eye's distance from the centre, object units (default: framed; nearer is larger)")
        g.add_argument("--zoom", type=_ranged("--zoom"), metavar="Z",
                       help="magnify the framed view Z times (default 1; the top view's zoom)")
        g.add_argument("--fov", type=_ranged("--fov"), metavar="DEG",
                       help=f"vertical field of view of the perspective views (default {Camera('oblique').resolved().fov:g})")
    g = p.add_argument_group("light and material")
    shadow_default = "off" if figures else "on"
    g.add_argument("--shadows", type=_on_off("--shadows"), metavar="on|off",
                   help=f"the relief casts shadows on itself from the light (default {shadow_default})")
    g.add_argument("--light-size", type=_ranged("--light-size"), metavar="DEG",
                   help=f"the light's angular diameter, for soft shadows; 0: hard (default {s.light_size:g})")
    g.add_argument("--occlusion", type=_on_off("--occlusion"), metavar="on|off",
                   help=f"ambient light reaches crevices less than ridges (default {shadow_default})")
    g.add_argument("--light-dir", type=_vec3("--light-dir"), metavar="X,Y,Z", help="directional light, towards the light, object space")
    g.add_argument("--light-pos", type=_ranged_vector("--light-pos", "position"), metavar="X,Y,Z",
                   help="point light position, object space (as the paper)")
    g.add_argument("--light-azimuth", type=_ranged("--light-azimuth", "azimuth"), metavar="DEG",
                   help=f"raking light azimuth (default {DEFAULT_LIGHT_AZIMUTH:g}: upper left)")
    g.add_argument("--light-elevation", type=_ranged("--light-elevation", "elevation"), metavar="DEG",
                   help=f"raking light elevation (default {DEFAULT_LIGHT_ELEVATION:g})")
    g.add_argument("--ambient", type=_ranged("--ambient", "light"), metavar="A", help=f"ambient term (default {m.ambient:g})")
    g.add_argument("--diffuse", type=_ranged_vector("--diffuse", "light"), metavar="R,G,B",
                   help=f"light x material diffuse, linear (default {_csv(m.diffuse)})")
    g.add_argument("--specular", type=_ranged_vector("--specular", "light"), metavar="R,G,B",
                   help=f"light x material specular, linear (default {_csv(m.specular)})")
    g.add_argument("--shininess", type=_ranged("--shininess"), metavar="N", help=f"Blinn-Phong exponent (default {m.shininess:g})")
    g.add_argument("--blend", type=_ranged("--blend"), metavar="B",
                   help=f"decal blend: 1 = painting, 0 = lighting only (default {m.blend:g})")
    g.add_argument("--unpainted", type=_ranged("--unpainted", "blend"), metavar="G",
                   help=f"albedo of the paint without its colour (--blend 0): grey G; the paper's is 1 (default {m.unpainted:g})")
    g = p.add_argument_group("output")
    if not figures:
        g.add_argument("--wireframe", choices=WIREFRAME, help=f"{' | '.join(WIREFRAME)} (default {s.wireframe})")
        g.add_argument("--shading", choices=SHADING, help=f"lit | normals (the shading normal as a colour; default {s.shading})")
        if not view:  # the viewer draws at its window's size (--window)
            g.add_argument("--size", type=_arg(lambda t: parse_size("--size", t)), metavar="WxH",
                           help="output size in pixels (default: the painting's)")
        g.add_argument("--background", type=_arg(lambda t: parse_color255("--background", t)), metavar="R,G,B",
                       help="background, sRGB 0..255 (e.g. 255,255,255 for white) or #rrggbb")
    g.add_argument("--samples", type=_ranged("--samples"), metavar="N",
                   help=f"multisampling samples per pixel (default {samples_default}); a straight-down view that the painting "
                        "fills has no edges to smooth and is drawn with one")


def _render_options(args) -> dict:
    """The render options the user gave (argparse leaves the others None)."""
    return {k: getattr(args, k) for k in RENDER_OPTIONS if getattr(args, k, None) is not None}


def _add_painting(p: argparse.ArgumentParser) -> None:
    """The PAINTING [HEIGHT] inputs every command on a painting takes (a painting folder alone will do)."""
    p.add_argument("painting", metavar="PAINTING",
                   help="the painting (decal) image, or a folder written by 'impasto paint' or 'impasto capture'")
    p.add_argument("height", metavar="HEIGHT", nargs="?",
                   help="the heightfield: 8/16-bit PNG, TIFF, float TIFF or .npy (not needed with a folder)")


