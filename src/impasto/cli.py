"""The ``impasto`` command line: parses, calls the Python API, reports. ``main(argv)`` is testable in-process."""

from __future__ import annotations

import argparse
import contextlib
import re
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

from .errors import ImpastoError, InputError
from .heightfield import NORMAL_FILTERS
from .mesh import BUILTIN_MESHES
from .navigation import KEY_BINDINGS
from .render import RENDER_OPTIONS
from .scene import (
    CAMERA_PRESETS,
    DEFAULT_HEIGHT_SCALE,
    DEFAULT_LIGHT_AZIMUTH,
    DEFAULT_LIGHT_ELEVATION,
    MODES,
    SHADING,
    WIREFRAME,
    Camera,
    Material,
    RenderSettings,
)
from .folder import FOLDER_FILES
from .painter.params import BRUSHES, PARAM_NAMES, PARAM_RANGES, STYLES, PaintParams
from .validate import RANGES, check_number, check_range, parse_color255, parse_size, parse_vector

__all__ = ["main", "build_parser"]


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


def _radii(text: str) -> tuple[float, ...]:
    parts = [t for t in str(text).replace(" ", "").split(",") if t]
    if not parts:
        raise InputError(f"--radii must be brush radii in pixels, e.g. 8,4,2; got {text!r}")
    return tuple(check_number("--radii", t, text=True, **PARAM_RANGES["radius"]) for t in parts)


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
    g.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S", help=f"object units per unit of height; the painting is 1 unit tall (default {s.height_scale:g})")
    g.add_argument("--midlevel", type=_ranged("--midlevel"), metavar="M", help=f"height that stays on the surface (default {s.midlevel:g})")
    g.add_argument("--normal-filter", choices=NORMAL_FILTERS, help=f"{' | '.join(NORMAL_FILTERS)} (default {s.normal_filter})")
    if not figures:
        g.add_argument("--grid", type=_ranged("--grid"), metavar="N", help="mesh segments along the painting's height (default: heightfield rows, at most 256)")
        g.add_argument("--mesh", metavar="|".join(BUILTIN_MESHES) + "|FILE", help=f"surface to paint on (default {s.mesh}); FILE: OBJ/PLY/glTF with UVs")
        g = p.add_argument_group("camera")
        g.add_argument("--camera", choices=CAMERA_PRESETS, help=f"top (orthographic, pixel-exact) | oblique | grazing (default {camera_default})")
        g.add_argument("--azimuth", type=_ranged("--azimuth"), metavar="DEG", help="camera azimuth, counter-clockwise from +x (presets: -90, in front of the bottom edge)")
        g.add_argument("--elevation", type=_ranged("--elevation"), metavar="DEG", help="camera elevation above the painting's plane")
        g.add_argument("--distance", type=_ranged("--distance"), metavar="D", help="perspective views: the eye's distance from the centre, object units (default: framed; nearer is larger)")
        g.add_argument("--zoom", type=_ranged("--zoom"), metavar="Z", help="magnify the framed view Z times (default 1; the top view's zoom)")
        g.add_argument("--fov", type=_ranged("--fov"), metavar="DEG", help=f"vertical field of view of the perspective views (default {Camera('oblique').resolved().fov:g})")
    g = p.add_argument_group("light and material")
    shadow_default = "off" if figures else "on"
    g.add_argument("--shadows", type=_on_off("--shadows"), metavar="on|off",
                   help=f"the relief casts shadows on itself from the light (default {shadow_default})")
    g.add_argument("--light-size", type=_ranged("--light-size"), metavar="DEG",
                   help=f"the light's angular diameter, for soft shadows; 0: hard (default {s.light_size:g})")
    g.add_argument("--occlusion", type=_on_off("--occlusion"), metavar="on|off",
                   help=f"ambient light reaches crevices less than ridges (default {shadow_default})")
    g.add_argument("--light-dir", type=_vec3("--light-dir"), metavar="X,Y,Z", help="directional light, towards the light, object space")
    g.add_argument("--light-pos", type=_ranged_vector("--light-pos", "position"), metavar="X,Y,Z", help="point light position, object space (as the paper)")
    g.add_argument("--light-azimuth", type=_ranged("--light-azimuth", "azimuth"), metavar="DEG", help=f"raking light azimuth (default {DEFAULT_LIGHT_AZIMUTH:g}: upper left)")
    g.add_argument("--light-elevation", type=_ranged("--light-elevation", "elevation"), metavar="DEG", help=f"raking light elevation (default {DEFAULT_LIGHT_ELEVATION:g})")
    g.add_argument("--ambient", type=_ranged("--ambient", "light"), metavar="A", help=f"ambient term (default {m.ambient:g})")
    g.add_argument("--diffuse", type=_ranged_vector("--diffuse", "light"), metavar="R,G,B", help=f"light x material diffuse, linear (default {_csv(m.diffuse)})")
    g.add_argument("--specular", type=_ranged_vector("--specular", "light"), metavar="R,G,B", help=f"light x material specular, linear (default {_csv(m.specular)})")
    g.add_argument("--shininess", type=_ranged("--shininess"), metavar="N", help=f"Blinn-Phong exponent (default {m.shininess:g})")
    g.add_argument("--blend", type=_ranged("--blend"), metavar="B", help=f"decal blend: 1 = painting, 0 = lighting only (default {m.blend:g})")
    g.add_argument("--unpainted", type=_ranged("--unpainted", "blend"), metavar="G",
                   help=f"albedo of the paint without its colour (--blend 0): grey G; the paper's is 1 (default {m.unpainted:g})")
    g = p.add_argument_group("output")
    if not figures:
        g.add_argument("--wireframe", choices=WIREFRAME, help=f"{' | '.join(WIREFRAME)} (default {s.wireframe})")
        g.add_argument("--shading", choices=SHADING, help=f"lit | normals (the shading normal as a colour; default {s.shading})")
        if not view:  # the viewer draws at its window's size (--window)
            g.add_argument("--size", type=_arg(lambda t: parse_size("--size", t)), metavar="WxH", help="output size in pixels (default: the painting's)")
        g.add_argument("--background", type=_arg(lambda t: parse_color255("--background", t)), metavar="R,G,B", help="background, sRGB 0..255 (e.g. 255,255,255 for white) or #rrggbb")
    g.add_argument("--samples", type=_ranged("--samples"), metavar="N", help=f"multisampling samples per pixel (default {samples_default})")


def _render_options(args) -> dict:
    """The render options the user gave (argparse leaves the others None)."""
    return {k: getattr(args, k) for k in RENDER_OPTIONS if getattr(args, k, None) is not None}


def _add_painting(p: argparse.ArgumentParser) -> None:
    """The PAINTING [HEIGHT] inputs every command on a painting takes (a painting folder alone will do)."""
    p.add_argument("painting", metavar="PAINTING", help="the painting (decal) image, or a folder written by 'impasto paint' or 'impasto capture'")
    p.add_argument("height", metavar="HEIGHT", nargs="?",
                   help="the heightfield: 8/16-bit PNG, TIFF, float TIFF or .npy (not needed with a folder)")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="impasto",
        description="Paintings that stand out of the screen: a painting and its paint relief rendered as a lit 3D surface.",
    )
    parser.add_argument("--version", action="version", version=f"impasto {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("paint", help="paint a photo with brush strokes and record their relief",
                       description="Paint PHOTO with curved brush strokes (Hertzmann 1998) and record the height each stroke "
                                   "leaves (Hertzmann 2002). Writes " + ", ".join(FOLDER_FILES) + " to DIR.")
    p.add_argument("photo", metavar="PHOTO", help="any image Pillow reads (grey and RGBA are fine)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write (created if missing; its other files are kept)")
    p.add_argument("--style", choices=tuple(STYLES), default="impressionist", help="Hertzmann's style presets (default impressionist)")
    p.add_argument("--seed", type=_param("--seed"), metavar="N", help="random seed; the same seed gives the same painting (default 0)")
    p.add_argument("--params", metavar="FILE", help="params.json of an earlier painting: repaint with exactly its parameters")
    p.add_argument("--no-preview", action="store_true", help="skip preview.png (the rendered painting under a raking light)")
    p.add_argument("--max-side", type=_param("--max-side"), metavar="PX", help="scale larger photos down to this longest side first (memory grows ~0.3 GB per megapixel)")
    g = p.add_argument_group("strokes (default: the style's)")
    g.add_argument("--threshold", type=_param("--threshold"), metavar="T", help="area error that starts a stroke (RGB distance 0..441)")
    g.add_argument("--radii", type=_arg(_radii), metavar="R1,R2,...", help="brush radii in pixels, painted largest first")
    g.add_argument("--curvature", type=_param("--curvature"), metavar="FC", help="curvature filter f_c, 0..1")
    g.add_argument("--blur", type=_param("--blur"), metavar="FS", help="blur factor f_sigma: reference blurred by FS * R")
    g.add_argument("--alpha", type=_param("--alpha"), metavar="A", help="stroke opacity")
    g.add_argument("--grid", type=_param("--grid"), metavar="FG", help="grid step factor f_g (step FG * R)")
    g.add_argument("--min-length", type=_param("--min-length"), metavar="N", help="control points a stroke has at least (after the first)")
    g.add_argument("--max-length", type=_param("--max-length"), metavar="N", help="control points a stroke has at most (after the first)")
    for c in ("hue", "saturation", "value", "red", "green", "blue"):
        g.add_argument(f"--jitter-{c}", type=_param(f"--jitter-{c}"), metavar="J", help=f"random {c} jitter")
    g = p.add_argument_group("relief (Hertzmann 2002)")
    g.add_argument("--brush", choices=BRUSHES, help=f"brush texture: {' | '.join(BRUSHES)} (default: bristle; pointillist: round)")
    g.add_argument("--relief", type=_param("--relief"), metavar="K", help=f"paint thickness, in brush radii (default {PaintParams().relief:g})")
    g.add_argument("--buildup", type=_param("--buildup"), metavar="B",
                   help=f"how far a layer's later strokes rise above its earlier ones (each layer lies on the one below), in units of their relief (default {PaintParams().buildup:g})")

    p = sub.add_parser("render", help="render a painting and its heightfield to an image",
                       description="Render PAINTING with the relief HEIGHT (or an 'impasto paint' folder) to OUT.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output image (.png, .jpg, .tif)")
    p.add_argument("--settings", metavar="FILE", help="render settings (.json or .toml, e.g. saved by the viewer); options given here override them")
    p.add_argument("--save-settings", metavar="FILE", help="also write the settings this render used (.json or .toml)")
    add_render_options(p)

    p = sub.add_parser("view", help="open the painting in a window: orbit, zoom, move the light, change every setting",
                       description="The painting in real time, through the same renderer as 'impasto render'. "
                                   "Keys: " + ", ".join(f"{k} {t.split(':')[0]}" for k, (_, t) in KEY_BINDINGS.items()) + ".")
    _add_painting(p)
    p.add_argument("--settings", metavar="FILE", help="start from these render settings (.json or .toml); options given here override them")
    p.add_argument("--save-settings", metavar="FILE", help="on closing, write the settings of the last view (.json or .toml) for 'impasto render --settings'")
    p.add_argument("--window", type=_arg(lambda t: parse_size("--window", t)), default=(1280, 720), metavar="WxH", help="window size (default 1280x720)")
    p.add_argument("--frames", type=_int("--frames", minimum=1), metavar="N", help="close after N frames (scripted runs)")
    p.add_argument("--screenshot", metavar="FILE", help="on closing, write the last view to FILE (.png), at the window's resolution")
    p.add_argument("--no-panel", action="store_true", help="start with the settings panel hidden")
    p.add_argument("--drag-grid", type=_int("--drag-grid", minimum=0, maximum=4096), default=64, metavar="N",
                   help="grid drawn, at half resolution, while a mouse button is held, so dragging keeps up; 0: always the full view (default 64)")
    add_render_options(p, view=True)

    p = sub.add_parser("animate", help="a film of the painting: a light sweep, a turntable or growing relief",
                       description="Render a film of PAINTING with HEIGHT (or an 'impasto paint' folder): the light's azimuth "
                                   "turning a full circle (light), the camera turning round the painting (orbit), or the "
                                   "height scale growing from 0 and back (height). The render options set the view the "
                                   "motion starts from. OUT: .mp4 (H.264) or .webm (VP9, both need pip install "
                                   "'impasto[video]'), .gif, or a folder of numbered PNGs.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="film.mp4, film.webm, film.gif, or a folder for PNG frames")
    p.add_argument("--motion", choices=("light", "orbit", "height"), default="light",
                   help="light (a raking-light sweep) | orbit (a turntable; camera oblique unless given) | height (default light)")
    p.add_argument("--frames", type=_int("--frames", minimum=1, maximum=100_000), metavar="N", help="frames in the film (default: --seconds x --fps)")
    p.add_argument("--seconds", type=_num("--seconds", minimum=0, exclusive_minimum=True, maximum=3600), metavar="S", help="length (default 4)")
    p.add_argument("--fps", type=_num("--fps", minimum=1, maximum=120), default=24.0, metavar="F", help="frames per second (default 24)")
    p.add_argument("--settings", metavar="FILE", help="render settings (.json or .toml, e.g. saved by the viewer); options given here override them")
    add_render_options(p)

    p = sub.add_parser("capture", help="a real painting's relief and colour from photos under moving light (photometric stereo)",
                       description="Photos of one painting from one fixed camera, each under a light from another direction "
                                   "(an RTI capture), become a painting folder: the albedo as painting.png, the relief as "
                                   "height.png, normal.png, params.json, capture.json (lights, residuals), confidence.png and "
                                   "preview.png, which 'impasto render/view/animate/export DIR' take.")
    p.add_argument("photos", metavar="PHOTOS", nargs="*", help="the photos (8-bit JPEG/PNG, 16-bit PNG/TIFF), or a folder of them; "
                   "default: the files the --lights file names")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the painting folder to write (created if missing; its other files are kept)")
    p.add_argument("--lights", metavar="FILE.lp", help="light directions, an .lp file: the count, then 'name x y z' per photo "
                   "(towards the light, y up); default: the one .lp file beside the photos, else a shiny sphere found in them")
    p.add_argument("--sphere", type=_arg(lambda t: parse_vector("--sphere", t, 3)), metavar="X,Y,R",
                   help="a shiny sphere in the photos, its circle in pixels (x right, y down): the lights from its highlights "
                        "(without --lights or --sphere, impasto looks for the sphere itself)")
    p.add_argument("--lights-out", metavar="FILE.lp", help="also write the light directions used, as an .lp file")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S",
                   help="the relief's height scale, object units (default: the one recovered, the painting 1 unit tall)")

    p = sub.add_parser("batch", help="run a command over many inputs on Dask workers (this machine or a cluster)",
                       description="Run 'impasto JOB' for every input on Dask workers, each into OUT/<name>/ (the folder appears "
                                   "whole), then the --then steps on it; OUT/manifest.jsonl lists every item. A rerun skips "
                                   "finished items. Options not listed here go to each item's command (e.g. --style "
                                   "pointillist). Needs pip install 'impasto[batch]'.")
    p.add_argument("inputs", metavar="INPUTS", nargs="+", help="photos, folders, globs ('photos/*.jpg'), or .csv/.jsonl manifests "
                   "(a path column, and per-item options)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the batch's folder")
    p.add_argument("--job", choices=("paint", "render", "export", "animate"), default="paint", help="the command run per input (default paint)")
    p.add_argument("--then", action="append", default=[], metavar="STEP",
                   help="after the job, on its folder: render:CAMERA (render_CAMERA.png), export:glb|gltf, animate:light|orbit|height "
                        "(a 2 s GIF); repeat for more")
    p.add_argument("--workers", type=_int("--workers", minimum=1, maximum=1024), metavar="N", help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (tcp://host:8786) instead of local workers; "
                   "its workers need impasto installed")
    p.add_argument("--retries", type=_int("--retries", minimum=0, maximum=100), default=0, metavar="K", help="tries again for failed items (default 0)")

    p = sub.add_parser("figures", help="remake the paper's figures on a painting",
                       description="Figures 2, 3, 4, 5, 8 and 9 of the paper, and a contact sheet, on your painting.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for the figures (created if missing; its other files are kept)")
    p.add_argument("--panel-width", type=_int("--panel-width", minimum=16, maximum=4096), default=480, metavar="PX", help="width of each panel in pixels (default 480)")
    add_render_options(p, figures=True)

    p = sub.add_parser("normals", help="write the normal map of a heightfield",
                       description="The normal map the renderer shades with, as an RGB PNG.")
    p.add_argument("height", metavar="HEIGHT", help="the heightfield, or a folder written by 'impasto paint' (then its height scale is the default)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output .png")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S", help=f"relief in object units, the painting 1 unit tall (default {DEFAULT_HEIGHT_SCALE:g}, or the folder's)")
    p.add_argument("--normal-filter", choices=NORMAL_FILTERS, default="central", help=f"{' | '.join(NORMAL_FILTERS)} (default central)")
    p.add_argument("--convention", choices=("opengl", "directx"), default="opengl", help="green = +v (opengl, glTF) or flipped (directx)")
    p.add_argument("--bits", type=int, choices=(8, 16), default=8, help="bits per channel, 8 or 16 (default 8)")
    p.add_argument("--aspect", type=_num("--aspect", minimum=0, exclusive_minimum=True), metavar="A",
                   help="width/height of the surface in object units (default: the heightfield's)")

    p = sub.add_parser("export", help="write the painting as a glTF 2.0 asset (.glb or .gltf) for engines and 3D tools",
                       description="The displaced mesh (positions, normals, tangents, UVs), the painting as baseColorTexture and "
                                   "the heightfield's normal map as normalTexture, lit the way impasto's 'both' mode lights it.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="painting.glb (one file) or painting.gltf (+ .bin and PNGs beside it)")
    p.add_argument("--grid", type=_ranged("--grid", "export_grid"), metavar="N", help="mesh segments along the painting's height (default: heightfield rows, at most 256; --flat: 1)")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S", help=f"relief in object units, the painting 1 unit tall (default {DEFAULT_HEIGHT_SCALE:g}, or the folder's)")
    p.add_argument("--midlevel", type=_ranged("--midlevel"), default=0.0, metavar="M", help="height that stays on the surface (default 0)")
    p.add_argument("--size-cm", type=_arg(lambda t: parse_vector("--size-cm", t, 2, minimum=0)), metavar="W,H", help="real size of the painting in centimetres (glTF is in metres; default: 1 unit = 1 m)")
    p.add_argument("--flat", action="store_true", help="an undisplaced surface that the normal map alone lights (a plane: 4 vertices)")
    p.add_argument("--mesh", default="plane", metavar="|".join(BUILTIN_MESHES) + "|FILE", help="surface to paint on (default plane)")
    p.add_argument("--normal-filter", choices=("central", "sobel", "scharr"), default="central", help="central | sobel | scharr (default central)")
    p.add_argument("--shininess", type=_ranged("--shininess"), default=Material().shininess, metavar="N", help="Blinn-Phong exponent; written as roughness (2/(N+2))^0.25")

    p = sub.add_parser("maps", help="write the texture set engines expect: base colour, normal (OpenGL, DirectX), height, AO",
                       description="basecolor.png, normal_opengl.png, normal_directx.png, 16-bit height.png, ao.png, maps.json "
                                   "(scale, midlevel) and README.txt (Blender, three.js, Unity, Unreal).")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write (created if missing; its other files are kept)")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S", help=f"relief in object units (default {DEFAULT_HEIGHT_SCALE:g}, or the folder's)")
    p.add_argument("--midlevel", type=_ranged("--midlevel"), default=0.0, metavar="M", help="height that stays on the surface (default 0)")
    p.add_argument("--normal-filter", choices=("central", "sobel", "scharr"), default="central", help="central | sobel | scharr (default central)")

    p = sub.add_parser("glsl", help="write impasto.glsl: the paper's displacement, normal-from-height and Blinn-Phong for your own shaders",
                       description="The standalone GLSL library impasto's renderer is built from (functions only, GLSL 3.30+).")
    p.add_argument("-o", "--output", metavar="FILE", help="where to write it (default: print it)")

    p = sub.add_parser("demo", help="paint the bundled photo and write a gallery of the paper's figures",
                       description="Paints the photo that ships with impasto (as 'impasto paint' does), then renders it "
                                   "and remakes the paper's figures on it.")
    p.add_argument("-o", "--output", default="impasto-demo", metavar="DIR", help="folder to write (default ./impasto-demo)")
    return parser


def _as_options(message: str, parser: argparse.ArgumentParser, command: str, argv: list[str]) -> str:
    """A library error as the command line says it: the parameters it names become the options that set
    them (``distance`` -> ``--distance``, ``light_dir`` -> ``--light-dir``) when it names an option the
    user typed (a value from a settings or params file keeps its name there)."""
    sub = next((a.choices[command] for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
    if sub is None:
        return message
    typed = {t.split("=", 1)[0][2:].replace("-", "_") for t in argv if t.startswith("--")}
    options = {o[2:].replace("-", "_"): o for a in sub._actions for o in a.option_strings if o.startswith("--")}
    if not typed & set(re.findall(r"[a-z][a-z0-9_]*", message)):
        return message  # about no option the user typed: a settings or params file's value, named as there

    def swap(m: re.Match) -> str:
        word = m.group(0)
        # a name with an underscore is a parameter wherever it stands; a plain word only heading the message
        return options[word] if word in options and ("_" in word or m.start() == 0) else word

    return re.sub(r"(?<![\w'\".-])[a-z][a-z0-9_]*(?![\w'\".-])", swap, message)


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _inputs(args) -> dict:
    """The files a command reads (painting, heightfield, settings, params), by role, for the outputs'
    check that none of them is overwritten."""
    from .io import input_paths

    roles = input_paths(getattr(args, "painting", None), getattr(args, "height", None))
    for attr, role in (("settings", "settings file"), ("params", "params file"), ("photo", "photo")):
        if getattr(args, attr, None):
            roles[role] = [Path(getattr(args, attr))]
    return roles


def _warn(command: str, inputs) -> None:
    for note in inputs.warnings:
        _say(f"impasto {command}: warning: {note}")


def _scale_note(settings, inputs, given: bool) -> str:
    """``height scale S``, and where it came from when a painting folder's params.json gave it."""
    note = f"height scale {settings.height_scale:g}"
    if not given and inputs.height_scale_source and settings.height_scale == inputs.height_scale:
        note += f" from {inputs.height_scale_source}"
    return note


def _settings(args, inputs):
    """The settings a render, view or figures command asked for: a settings file (if any), then the
    height scale a painting folder records (unless given), then the options on the command line."""
    from .render import build_settings
    from .settings_file import load_settings

    from .folder import choose_height_scale

    base = load_settings(args.settings) if getattr(args, "settings", None) else None
    options = _render_options(args)
    if base is None:  # (a settings file brings its own height scale)
        options["height_scale"] = choose_height_scale(options.get("height_scale"), inputs.height_scale)
    return build_settings(base, **options)


def cmd_render(args) -> int:
    from .gl import Renderer
    from .io import IMAGE_SUFFIXES, image_bytes, resolve_inputs
    from .outputs import Outputs
    from .settings_file import SETTINGS_SUFFIXES, settings_text

    t = time.perf_counter()
    with Outputs(inputs=_inputs(args)) as out:
        target = out.file(args.output, kinds=IMAGE_SUFFIXES)
        if args.save_settings:
            saved = out.file(args.save_settings, kinds=SETTINGS_SUFFIXES, what="settings file")
        inputs = resolve_inputs(args.painting, args.height)
        _warn("render", inputs)
        settings = _settings(args, inputs)
        renderer = Renderer(inputs.painting, inputs.height)
        try:
            img = renderer.render(settings)
            drawn = renderer.resolved(settings)  # what --save-settings records: it redraws this picture
        finally:
            renderer.release()
        out.write(target, image_bytes(img, target.suffix))
        if args.save_settings:
            out.write(saved, settings_text(saved, drawn))
    note = _scale_note(settings, inputs, args.height_scale is not None or bool(args.settings))
    _say(f"wrote {target} ({img.shape[1]}x{img.shape[0]}, {note}, {time.perf_counter() - t:.2f} s)")
    if args.save_settings:
        _say(f"wrote {saved}")
    return 0


def cmd_view(args) -> int:
    from .io import resolve_inputs
    from .outputs import Outputs
    from .settings_file import SETTINGS_SUFFIXES
    from .viewer import Viewer

    with Outputs(inputs=_inputs(args)) as out:
        if args.screenshot:
            out.file(args.screenshot, kinds=(".png",), what="screenshot")
        if args.save_settings:
            out.file(args.save_settings, kinds=SETTINGS_SUFFIXES, what="settings file")
        inputs = resolve_inputs(args.painting, args.height)  # bad files end here, before any window opens
        _warn("view", inputs)
        if not args.settings:
            for name, value in VIEW_DEFAULTS.items():
                if getattr(args, name) is None:
                    setattr(args, name, value)  # a viewer starts in 3D, and without llvmpipe's costly multisampling
        settings = _settings(args, inputs)
        viewer = Viewer(inputs.painting, inputs.height, settings, size=args.window, frames=args.frames,
                        screenshot=args.screenshot, save_settings=args.save_settings, outputs=out, panel=not args.no_panel,
                        drag_grid=args.drag_grid or None,
                        title=f"impasto - {Path(args.painting).name}")
        frames = viewer.run()
    _say(f"impasto view: {frames} frames, {viewer.clock.frame_ms:.1f} ms a frame ({viewer.clock.fps:.1f} fps)")
    for path in (args.screenshot, args.save_settings):
        if path:
            print(path)
    return 0


def cmd_export(args) -> int:
    from .export import export_gltf

    t = time.perf_counter()
    files = export_gltf(args.painting, args.height, args.output, grid=args.grid, height_scale=args.height_scale,
                        midlevel=args.midlevel, size_cm=args.size_cm, flat=args.flat, mesh=args.mesh,
                        normal_filter=args.normal_filter, material=Material(shininess=args.shininess), progress=_say)
    size = sum(f.stat().st_size for f in files)
    _say(f"wrote {len(files)} file(s), {size / 1e6:.1f} MB, in {time.perf_counter() - t:.2f} s")
    for f in files:
        print(f)
    return 0


def cmd_maps(args) -> int:
    from .export import export_maps

    files = export_maps(args.painting, args.height, args.output, height_scale=args.height_scale, midlevel=args.midlevel,
                        normal_filter=args.normal_filter)
    for f in files:
        print(f)
    return 0


def cmd_glsl(args) -> int:
    from .gl.programs import glsl_library
    from .outputs import write_file

    text = glsl_library()
    if not args.output:
        print(text, end="")
        return 0
    print(write_file(args.output, text))
    return 0


def _lights_beside(given: list[str], photos: list[Path]) -> Path | None:
    """The one ``.lp`` file in the folder the photos were given as, or that holds them all; None if there
    is none (an :class:`InputError` if there are several: which one is meant is the user's to say)."""
    folders = {Path(g) for g in given if Path(g).is_dir()} or {p.parent for p in photos}
    if len(folders) != 1:
        return None
    folder = folders.pop()
    found = sorted(q for q in folder.iterdir() if q.suffix.lower() == ".lp" and q.is_file())
    if len(found) > 1:
        raise InputError(f"{len(found)} lights files beside the photos in {str(folder)!r} ({', '.join(q.name for q in found)}): "
                         "choose one with --lights")
    return found[0] if found else None


def cmd_capture(args) -> int:
    import json as _json

    from . import __version__
    from .capture import CAPTURE_FILES, capture, read_lp, write_lp
    from .folder import preview_image
    from .heightfield import encode_normal_map
    from .io import IMAGE_SUFFIXES, height_png_bytes, png_bytes
    from .outputs import Outputs

    t = time.perf_counter()
    photos = []
    for item in args.photos:
        p = Path(item)
        photos += sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES) if p.is_dir() else [p]
    lights = None
    lp_found = None
    if not args.lights and args.sphere is None and photos:
        lp_found = _lights_beside(args.photos, photos)
    lights_file = args.lights or lp_found
    if lights_file:
        named, lp_lights = read_lp(lights_file)
        if not photos:
            photos, lights = named, lp_lights
        else:
            by_name = {n.name: d for n, d in zip(named, lp_lights)}
            missing = [p.name for p in photos if p.name not in by_name]
            if missing:
                what = f"--lights {args.lights!r}" if args.lights else f"the lights file found beside the photos, {str(lp_found)!r},"
                raise InputError(f"{what} gives no direction for {missing[0]!r}")
            lights = [by_name[p.name] for p in photos]
    if not photos:
        raise InputError("no photos: give PHOTOS (files or a folder) or a --lights file that names them")
    inputs = {"photo": photos} | ({"lights file": [Path(lights_file)]} if lights_file else {})
    with Outputs(inputs=inputs) as out:
        folder = out.folder(args.output, owned=CAPTURE_FILES)
        if args.lights_out:
            lights_out = out.file(args.lights_out, kinds=(".lp",), what="lights file")
        stages = {"read": "reading", "fit": "fitting rows", "albedo": "albedo"}

        def progress(stage, done, total):
            if sys.stderr.isatty() or done == total:
                end = "\n" if done == total or not sys.stderr.isatty() else ""
                print(f"\r{stages[stage]} {done}/{total}".ljust(40), end=end, file=sys.stderr, flush=True)

        if lights_file:
            how = f"lights from {lights_file}" + (" (found beside the photos)" if lp_found else "")
        elif args.sphere is not None:
            how = f"lights from the sphere at {_csv(args.sphere)}"
        else:
            how = "lights from a shiny sphere in the photos (none given: looking for one)"
        _say(f"impasto capture: {len(photos)} photos, {how}")
        c = capture(photos, lights, sphere=args.sphere, progress=progress)
        if c.lights_from == "sphere found":
            how = "lights from the shiny sphere found at " + ",".join(f"{v:.1f}" for v in c.sphere)
            _say(f"impasto capture: {how} (x,y,r in pixels; if that is not the sphere, give --sphere X,Y,R or --lights)")
        scale = args.height_scale if args.height_scale is not None else c.height_scale
        painting = c.painting
        params = {"impasto": __version__, "source": "capture", "size": [painting.shape[1], painting.shape[0]],
                  "height_scale": scale, "midlevel": c.midlevel, "recovered_height_scale": c.height_scale,
                  "method": "robust Lambertian photometric stereo (darkest 25 % and brightest 30 % of each pixel's samples "
                            "and saturated ones left out, once reweighted), Frankot-Chellappa integration with mirrored boundaries"}
        record = {"photos": [str(p) for p in photos], "lights": c.lights.tolist(), "lights_from": how,
                  "sphere": None if c.sphere is None else [round(v, 3) for v in c.sphere],
                  "residuals": [round(float(r), 6) for r in c.residuals], "excluded": [round(float(e), 4) for e in c.excluded],
                  "low_confidence_pixels": int((c.confidence < 0.3).sum())}
        files = {"painting.png": png_bytes(painting), "height.png": height_png_bytes(c.height),
                 "normal.png": png_bytes(encode_normal_map(c.normals, "opengl", 8)),
                 "params.json": _json.dumps(params, indent=2), "capture.json": _json.dumps(record, indent=2),
                 "confidence.png": png_bytes(np.clip(np.rint(c.confidence * 255), 0, 255).astype(np.uint8))}
        files["preview.png"] = png_bytes(preview_image(painting, c.height, scale))
        written = [out.write(folder / name, data) for name, data in files.items()]
        if args.lights_out:
            written.append(out.write(lights_out, write_lp(None, photos, c.lights)))
    _say(f"captured {painting.shape[1]}x{painting.shape[0]} from {len(photos)} photos (height scale {scale:g}, "
         f"{record['low_confidence_pixels']} low-confidence pixels) in {time.perf_counter() - t:.1f} s")
    for f in written:
        print(f)
    return 0


def cmd_normals(args) -> int:
    from .heightfield import encode_normal_map, normals
    from .folder import choose_height_scale, recorded_height_scale
    from .io import png_bytes, read_height
    from .outputs import Outputs

    source = Path(args.height)
    height_file = source / "height.png" if source.is_dir() else source
    with Outputs(inputs={"heightfield": height_file}) as out:
        target = out.file(args.output, kinds=(".png",))
        if source.is_dir() and not height_file.exists():
            raise InputError(f"folder {str(source)!r} is not an impasto painting folder: it lacks height.png")
        recorded, where = recorded_height_scale(height_file)
        scale = choose_height_scale(args.height_scale, recorded)
        n = normals(read_height(height_file), scale, args.normal_filter, aspect=args.aspect)
        out.write(target, png_bytes(encode_normal_map(n, args.convention, args.bits)))
    note = f"height scale {scale:g}" + (f" from {where}" if args.height_scale is None and where else "")
    _say(f"wrote {target} ({n.shape[1]}x{n.shape[0]}, {args.bits}-bit, {args.convention}, {note})")
    return 0


def cmd_animate(args) -> int:
    from .animate import film_length, film_size, output_kind, write_film
    from .io import resolve_inputs

    t = time.perf_counter()
    kind = output_kind(args.output)
    count, fps = film_length(args.frames, args.fps, args.seconds)
    inputs = resolve_inputs(args.painting, args.height)
    _warn("animate", inputs)
    if args.motion == "orbit" and args.camera is None and not args.settings:
        args.camera = "oblique"  # a turntable of the straight-down view would only spin the picture
    settings = _settings(args, inputs)
    size = settings.size if settings.size is not None else (inputs.painting.shape[1], inputs.painting.shape[0])
    if film_size(size, kind) != size:
        _say(f"impasto animate: the size {size[0]}x{size[1]} is rounded to {film_size(size, kind)[0]}x"
             f"{film_size(size, kind)[1]} (the video codec needs even sizes)")
    bar = _FilmProgress(count)
    files = write_film(inputs, settings, args.motion, count, fps, args.output, progress=bar)
    bar.done()
    _say(f"wrote {args.output} ({count} frames at {fps:g} fps, {args.motion}, {_scale_note(settings, inputs, args.height_scale is not None or bool(args.settings))}, "
         f"{time.perf_counter() - t:.1f} s)")
    for f in files[:1] if kind != "folder" else files[:1] + files[-1:]:
        print(f)
    return 0


class _FilmProgress:
    """``[####    ] frame k/N, T s left`` on stderr (on a terminal; else a line every tenth)."""

    def __init__(self, total: int, width: int = 24):
        self.total, self.width, self.tty, self.t0, self.last = total, width, sys.stderr.isatty(), time.perf_counter(), -1

    def __call__(self, done: int, total: int) -> None:
        spent = time.perf_counter() - self.t0
        left = spent / done * (total - done) if done else 0.0
        line = f"[{'#' * round(self.width * done / total):<{self.width}}] frame {done}/{total}, {left:.0f} s left"
        if self.tty:
            print("\r" + line.ljust(60), end="", file=sys.stderr, flush=True)
        elif done * 10 // total != self.last:
            self.last = done * 10 // total
            _say(line)

    def done(self) -> None:
        if self.tty:
            print(file=sys.stderr, flush=True)


def cmd_batch(args) -> int:
    from .batch import MANIFEST, _main_progress, run

    t = time.perf_counter()
    rows = run(args.inputs, args.output, job=args.job, options=args.job_options, then=args.then, workers=args.workers,
               scheduler=args.scheduler, retries=args.retries, progress=_main_progress())
    counts = {s: sum(r["status"] == s for r in rows) for s in ("done", "failed", "skipped")}
    _say(f"impasto batch: {counts['done']} done, {counts['failed']} failed, {counts['skipped']} skipped in "
         f"{time.perf_counter() - t:.1f} s; see {Path(args.output) / MANIFEST}")
    return 1 if counts["failed"] else 0


def cmd_figures(args) -> int:
    from .figures import FIGURE_DEFAULTS, FIGURE_FILES, figure_images
    from .io import png_bytes, resolve_inputs
    from .outputs import Outputs

    with Outputs(inputs=_inputs(args)) as out:
        folder = out.folder(args.output, owned=FIGURE_FILES)
        inputs = resolve_inputs(args.painting, args.height)
        _warn("figures", inputs)
        if not getattr(args, "settings", None):
            for name, value in FIGURE_DEFAULTS.items():
                if getattr(args, name) is None:
                    setattr(args, name, value)  # the paper's figures as the paper drew them
        settings = _settings(args, inputs)
        images = figure_images(inputs.painting, inputs.height, settings=settings, panel_width=args.panel_width,
                               progress=lambda name: _say(f"rendering {name} ..."))
        files = [out.write(folder / name, png_bytes(img)) for name, img in images.items()]
    for f in files:
        print(f)
    return 0


class _Progress:
    """A one-line progress bar on stderr (a line per layer when stderr is not a terminal)."""

    def __init__(self, total: int, width: int = 24):
        self.total, self.width, self.tty = total, width, sys.stderr.isatty()

    def __call__(self, event: str, info: dict) -> None:
        layer, finished = info["layer"], event == "layer"
        if not (finished or self.tty):
            return  # a log gets one line per layer
        bar = "#" * round(self.width * (layer - (0 if finished else 0.5)) / self.total)
        line = f"[{bar:<{self.width}}] layer {layer}/{self.total}  R={info['radius']:g}px  {info['strokes']} strokes"
        if finished:
            line += f"  {info['seconds']:.2f} s"
        if self.tty:
            print("\r" + line.ljust(72), end="\n" if finished else "", file=sys.stderr, flush=True)
        else:
            _say(line)


def _paint_params(args) -> PaintParams:
    from .folder import paint_params_file
    from .painter.params import style_params

    given = {k: getattr(args, k) for k in PARAM_NAMES if k not in ("style",) and getattr(args, k, None) is not None}
    if args.params:
        return paint_params_file(args.params).replace(**given)
    return style_params(args.style, **given)


def cmd_paint(args) -> int:
    from .outputs import Outputs
    from .folder import FOLDER_FILES, folder_contents, preview_image
    from .painter import paint

    params = _paint_params(args)
    t = time.perf_counter()
    with Outputs(inputs=_inputs(args)) as out:
        folder = out.folder(args.output, owned=FOLDER_FILES)  # checked before the painting, not after
        result = paint(args.photo, params=params, progress=_Progress(len(params.radii)))
        painted = time.perf_counter() - t
        contents = folder_contents(result, source=str(args.photo),
                                   preview=None if args.no_preview else lambda: preview_image(result.painting, result.height, result.height_scale))
        files = [out.write(folder / name, data) for name, data in contents.items()]
    h, w = result.painting.shape[:2]
    _say(f"painted {w}x{h} with {result.stroke_count} strokes ({params.style}, seed {params.seed}) in {painted:.2f} s; "
         f"wrote {len(files)} files in {time.perf_counter() - t:.2f} s")
    for f in files:
        print(f)
    return 0


#: The demo's film: a light sweeping round the painting 20 degrees high.
DEMO_SWEEP = "light_sweep.gif"


def cmd_demo(args) -> int:
    from .animate import animate, gif_bytes
    from .figures import FIGURE_DEFAULTS, FIGURE_FILES, figure_images
    from .io import png_bytes
    from .outputs import Outputs
    from .folder import FOLDER_FILES, folder_contents, preview_image
    from .painter import paint
    from .render import build_settings, render
    from .samples import demo_photo_path

    photo = demo_photo_path()
    with Outputs() as out:
        folder = out.folder(args.output, owned=FOLDER_FILES + ("render_oblique.png",) + FIGURE_FILES + (DEMO_SWEEP,))
        _say(f"painting {photo.name} (bundled, CC0) ...")
        result = paint(photo, style="impressionist", seed=0, progress=_Progress(3))
        contents = folder_contents(result, source=f"impasto/data/{photo.name}", preview=lambda: preview_image(result.painting, result.height, result.height_scale))
        _say("rendering ...")
        # from the arrays in memory: the folder's files hold the same painting and heights
        contents["render_oblique.png"] = png_bytes(render(result.painting, result.height, camera="oblique", size=(960, 640),
                                                          height_scale=result.height_scale))
        images = figure_images(result.painting, result.height,
                               settings=build_settings(height_scale=result.height_scale, **FIGURE_DEFAULTS),
                               progress=lambda name: _say(f"rendering {name} ..."))
        contents.update((name, png_bytes(img)) for name, img in images.items())
        _say("rendering the light sweep ...")
        contents[DEMO_SWEEP] = gif_bytes(animate(result.painting, result.height, motion="light", frames=24, fps=12,
                                                 height_scale=result.height_scale, light_elevation=20.0, size=(360, 240)),
                                         fps=12)
        files = [out.write(folder / name, data) for name, data in contents.items()]
    print(f"impasto demo painted {photo.name} with {result.stroke_count} strokes and wrote {len(files)} files to {folder.resolve()}:")
    for f in files:
        print(f"  {f}")
    print(f"look at it in 3D: impasto view {folder}    (pip install 'impasto[viewer]')")
    return 0


class _Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the process is so that every output is cleaned up as for Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame):
    raise _Terminated(signum)


@contextlib.contextmanager
def _signals_interrupt():
    """SIGTERM and SIGHUP interrupt the command like Ctrl-C (outputs cleaned up); restored afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None:
            previous[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string, of the parser and its subcommands, that takes a value."""
    names, stack = set(), [parser]
    while stack:
        p = stack.pop()
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                stack.extend(action.choices.values())
            elif action.option_strings and isinstance(action, argparse._StoreAction):
                names.update(action.option_strings)
    return names


_NEGATIVE = re.compile(r"^-(\d|\.\d)")


def join_negative_values(argv: list[str], options: set[str]) -> list[str]:
    """``--light-dir -1,0,1`` as ``--light-dir=-1,0,1``: argparse takes a value that starts with '-' for
    an option unless it is a plain number, so negative vectors would need the '=' form."""
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok in options and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv=None) -> int:
    parser = build_parser()
    argv = join_negative_values(list(sys.argv[1:] if argv is None else argv), _value_options(parser))
    args, extra = parser.parse_known_args(argv)
    if args.command is None:
        if extra:
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        parser.print_help()
        return 2
    if args.command == "batch":
        args.job_options, extra = extra, []  # the rest goes to each item's command
    if extra:  # the subcommand's usage, not the top level's
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    handler = {"paint": cmd_paint, "render": cmd_render, "view": cmd_view, "export": cmd_export, "maps": cmd_maps, "glsl": cmd_glsl, "normals": cmd_normals, "figures": cmd_figures, "animate": cmd_animate, "capture": cmd_capture, "batch": cmd_batch, "demo": cmd_demo}[args.command]
    try:
        with _signals_interrupt():
            return handler(args)
    except ImpastoError as exc:
        print(f"impasto {args.command}: error: {_as_options(str(exc), parser, args.command, argv)}", file=sys.stderr)
        return 1
    except _Terminated as exc:
        print(f"impasto {args.command}: stopped by {signal.Signals(exc.signum).name}; nothing was written", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print(f"impasto {args.command}: interrupted; nothing was written", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"impasto {args.command}: error: out of memory; try a smaller image (paint: --max-side)", file=sys.stderr)
        return 1
    except OSError as exc:  # a read or write that no check foresaw: said in one line, not as a traceback
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"impasto {args.command}: error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
