"""The command line's parser: every command and its options, and the rewriting of argv and of library
errors between the user's words (options) and the library's (parameters)."""

from __future__ import annotations

import argparse
import functools
import re

from ..animate import DEFAULT_FPS, DEFAULT_SECONDS, FILM_RANGES, MOTIONS, PAINT_HOLD, PAINT_SECONDS
from ..folder import FOLDER_FILES
from ..heightfield import DEFAULT_NORMAL_FILTER, NORMAL_FILTERS, SLOPE_FILTERS
from ..mesh import BUILTIN_MESHES
from ..navigation import KEY_BINDINGS
from ..painter.params import BRUSHES, DEFAULT_STYLE, STYLES, PaintParams
from ..scene import DEFAULT_HEIGHT_SCALE, Material
from ..validate import parse_size, parse_vector
from .options import _add_painting, _arg, _int, _num, _on_off, _param, _radii, _ranged, add_render_options


def build_parser() -> argparse.ArgumentParser:
    from .._version import __version__

    parser = argparse.ArgumentParser(
        prog="impasto", allow_abbrev=False,
        description="Paintings that stand out of the screen: a painting and its paint relief rendered as a lit 3D surface.",
    )
    parser.add_argument("--version", action="version", version=f"impasto {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    # options are taken only as written: --radi is no --radii (argparse's prefix matching is off)
    command = functools.partial(sub.add_parser, allow_abbrev=False)
    for add in (_paint_command, _repaint_command, _render_command, _view_command, _animate_command, _capture_command, _batch_command,
                _figures_command, _normals_command, _export_command, _maps_command, _web_command, _glsl_command, _demo_command):
        add(command)  # in the order --help lists them
    return parser


def _paint_command(command) -> None:
    """``impasto paint``'s options."""
    p = command("paint", help="paint a photo with brush strokes and record their relief",
                       description="Paint PHOTO with curved brush strokes (Hertzmann 1998) and record the height each stroke "
                                   "leaves (Hertzmann 2002). Writes " + ", ".join(FOLDER_FILES) + " to DIR.")
    p.add_argument("photo", metavar="PHOTO", help="any image Pillow reads (grey and RGBA are fine)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write (created if missing; its other files are kept)")
    p.add_argument("--style", choices=tuple(STYLES), default=DEFAULT_STYLE, help=f"Hertzmann's style presets (default {DEFAULT_STYLE})")
    p.add_argument("--seed", type=_param("--seed"), metavar="N", help="random seed; the same seed gives the same painting (default 0)")
    p.add_argument("--params", metavar="FILE", help="params.json of an earlier painting: repaint with exactly its parameters")
    p.add_argument("--no-preview", action="store_true", help="skip preview.png (the rendered painting under a raking light)")
    p.add_argument("--max-side", type=_param("--max-side"), metavar="PX",
                   help="scale larger photos down to this longest side first (memory grows ~0.3 GB per megapixel)")
    g = p.add_argument_group("strokes (default: the style's)")
    g.add_argument("--threshold", type=_param("--threshold"), metavar="T", help="area error that starts a stroke (RGB distance 0..441)")
    g.add_argument("--radii", type=_arg(_radii), metavar="R1,R2,...",
                   help="brush radii, painted largest first: percent of the photo's shorter side (2%%,1%%,0.5%%: the same "
                        "painting at any resolution; the default) or pixels (8,4,2)")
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
    g.add_argument("--relief", type=_param("--relief"), metavar="K",
                   help=f"paint thickness, in brush radii (default {PaintParams().relief:g})")
    g.add_argument("--buildup", type=_param("--buildup"), metavar="B",
                   help=f"how far a layer's later strokes rise above its earlier ones (each layer lies on the one below), in units of "
                        f"their relief (default {PaintParams().buildup:g})")


def _render_command(command) -> None:
    """``impasto render``'s options."""
    p = command("render", help="render a painting and its heightfield to an image",
                       description="Render PAINTING with the relief HEIGHT (or an 'impasto paint' folder) to OUT.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output image (.png, .jpg, .tif)")
    p.add_argument("--settings", metavar="FILE",
                   help="render settings (.json or .toml, e.g. saved by the viewer); options given here override them")
    p.add_argument("--save-settings", metavar="FILE", help="also write the settings this render used (.json or .toml)")
    add_render_options(p)


def _view_command(command) -> None:
    """``impasto view``'s options."""
    p = command("view", help="open the painting in a window: orbit, zoom, move the light, change every setting",
                       description="The painting in real time, through the same renderer as 'impasto render'. "
                                   "Keys: " + ", ".join(f"{k} {t.split(':')[0]}" for k, (_, t) in KEY_BINDINGS.items()) + ".")
    _add_painting(p)
    p.add_argument("--settings", metavar="FILE", help="start from these render settings (.json or .toml); options given here override them")
    p.add_argument("--save-settings", metavar="FILE",
                   help="on closing, write the settings of the last view (.json or .toml) for 'impasto render --settings'")
    p.add_argument("--window", type=_arg(lambda t: parse_size("--window", t)), default=(1280, 720), metavar="WxH",
                   help="window size (default 1280x720)")
    p.add_argument("--frames", type=_int("--frames", minimum=1), metavar="N", help="close after N frames (scripted runs)")
    p.add_argument("--screenshot", metavar="FILE", help="on closing, write the last view to FILE (.png), at the window's resolution")
    p.add_argument("--no-panel", action="store_true", help="start with the settings panel hidden")
    p.add_argument("--drag-grid", type=_int("--drag-grid", minimum=0, maximum=4096), default=64, metavar="N",
                   help="grid drawn, at half resolution, while a mouse button is held, so dragging keeps up; "
                        "0: always the full view (default 64)")
    add_render_options(p, view=True)


def _animate_command(command) -> None:
    """``impasto animate``'s options."""
    p = command("animate", help="a film of the painting: a light sweep, a turntable, growing relief, or its painting",
                       description="Render a film of PAINTING with HEIGHT (or an 'impasto paint' folder): the light's azimuth "
                                   "turning a full circle (light), the camera turning round the painting (orbit), the "
                                   "height scale growing from 0 and back (height), or, from a folder 'impasto paint' wrote, "
                                   "its strokes laid down again in their order as lit paint, the same painted area a frame, "
                                   "resting a moment at each layer's end, then the finished painting held (paint). The "
                                   "render options set the view. OUT: .mp4 (H.264) or .webm (VP9, both need pip install "
                                   "'impasto[video]'), .gif, or a folder of numbered PNGs.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="film.mp4, film.webm, film.gif, or a folder for PNG frames")
    p.add_argument("--motion", choices=MOTIONS, default="light",
                   help="light (a raking-light sweep) | orbit (a turntable; camera oblique unless given) | height | "
                        "paint (the strokes of an 'impasto paint' folder laid down again) (default light)")
    p.add_argument("--frames", type=_num("--frames", **FILM_RANGES["frames"]), metavar="N",
                   help="frames in the film (paint: of the painting, before --hold) (default: --seconds x --fps)")
    p.add_argument("--seconds", type=_num("--seconds", **FILM_RANGES["seconds"]), metavar="S",
                   help=f"length (paint: of the painting, before --hold) (default {DEFAULT_SECONDS:g}; paint {PAINT_SECONDS:g})")
    p.add_argument("--hold", type=_num("--hold", minimum=0, maximum=FILM_RANGES["seconds"]["maximum"]), metavar="S",
                   help=f"paint: seconds the finished painting is held at the end (default {PAINT_HOLD:g})")
    p.add_argument("--fps", type=_num("--fps", **FILM_RANGES["fps"]), default=DEFAULT_FPS, metavar="F",
                   help=f"frames per second (default {DEFAULT_FPS:g})")
    p.add_argument("--settings", metavar="FILE",
                   help="render settings (.json or .toml, e.g. saved by the viewer); options given here override them")
    add_render_options(p)


def _capture_command(command) -> None:
    """``impasto capture``'s options."""
    p = command("capture", help="a real painting's relief and colour from photos under moving light (photometric stereo)",
                       description="Photos of one painting from one fixed camera, each under a light from another direction "
                                   "(an RTI capture), become a painting folder: the albedo as painting.png, the relief as "
                                   "height.png, normal.png, params.json, capture.json (lights; per photo its residual, gain, "
                                   "shadow and highlight shares), confidence.png and preview.png, which "
                                   "'impasto render/view/animate/export DIR' take. Camera JPEGs work as they are.")
    p.add_argument("photos", metavar="PHOTOS", nargs="*", help="the photos (8-bit JPEG/PNG, 16-bit PNG/TIFF), or a folder of them; "
                   "default: the files the --lights file names")
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="the painting folder to write (created if missing; its other files are kept)")
    p.add_argument("--lights", metavar="FILE.lp", help="light directions, an .lp file: the count, then 'name x y z' per photo "
                   "(towards the light, y up); default: the one .lp file beside the photos, else a shiny sphere found in them")
    p.add_argument("--sphere", type=_arg(lambda t: parse_vector("--sphere", t, 3)), metavar="X,Y,R",
                   help="a shiny sphere in the photos, its circle in pixels (x right, y down): the lights from its highlights "
                        "(without --lights or --sphere, impasto looks for the sphere itself)")
    p.add_argument("--lights-out", metavar="FILE.lp", help="also write the light directions used (positions, for near "
                   "lights), as an .lp file")
    near = p.add_mutually_exclusive_group()
    near.add_argument("--light-distance", type=_ranged("--light-distance", "light_distance"), metavar="D",
                      help="near lights (a hand-held lamp, a dome): each light is D painting heights from the painting's "
                           "centre along its direction, so its direction and brightness change across the painting, and "
                           "each pixel is fitted with its own (default: far lights, the same direction everywhere)")
    near.add_argument("--light-positions", action="store_true",
                      help="the --lights file gives the lights' positions, not directions: painting units (the painting "
                           "1 unit tall), origin at its centre, x right, y up, z towards the camera")
    p.add_argument("--dichromatic", type=_on_off("--dichromatic"), default=True, metavar="on|off",
                   help="use the colour against white highlights on paint and varnish (default on; the photos must be "
                        "white-balanced): photos with full-resolution colour (PNG, TIFF) fit coloured pixels on their "
                        "colour, which the highlights leave unchanged; JPEGs with 4:2:0 or 4:2:2 chroma, as cameras write "
                        "them, fit luminance at full resolution and the colour tells which samples carry a highlight; "
                        "off: every pixel on luminance alone")
    p.add_argument("--keep-low-frequencies", action="store_true",
                   help="keep relief wider than the painting's shorter side: for a curved object, not a painting "
                        "(default: a flat canvas, so that small errors of the fit come back neither as a tilt nor as a bowl)")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S",
                   help="the relief's height scale, object units (default: the one recovered, the painting 1 unit tall)")


def _batch_command(command) -> None:
    """``impasto batch``'s options."""
    p = command("batch", help="run a command over many inputs on Dask workers (this machine or a cluster)",
                       description="Run 'impasto JOB' for every input on Dask workers, each into OUT/<name>/ (the folder appears "
                                   "whole), then the --then steps on it; OUT/manifest.jsonl lists every item. A rerun skips "
                                   "finished items. Options not listed here go to each item's command (e.g. --style "
                                   "pointillist). Needs pip install 'impasto[batch]'.")
    p.add_argument("inputs", metavar="INPUTS", nargs="+", help="photos, folders, globs ('photos/*.jpg'), or .csv/.jsonl manifests "
                   "(a path column, and per-item options)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the batch's folder")
    p.add_argument("--job", choices=("paint", "render", "export", "animate"), default="paint",
                   help="the command run per input (default paint)")
    p.add_argument("--then", action="append", default=[], metavar="STEP",
                   help="after the job, on its folder: render:CAMERA (render_CAMERA.png), export:glb|gltf, animate:" + "|".join(MOTIONS) +
                        " (a 2 s GIF; paint: the strokes laid down again), web[:CAMERA] (page.html); repeat for more")
    p.add_argument("--workers", type=_int("--workers", minimum=1, maximum=1024), metavar="N",
                   help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (tcp://host:8786) instead of local workers; "
                   "its workers need impasto installed")
    p.add_argument("--retries", type=_int("--retries", minimum=0, maximum=100), default=0, metavar="K",
                   help="tries again for failed items (default 0)")


def _figures_command(command) -> None:
    """``impasto figures``'s options."""
    p = command("figures", help="remake the paper's figures on a painting",
                       description="Figures 2, 3, 4, 5, 8 and 9 of the paper, and a contact sheet, on your painting.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="folder for the figures (created if missing; its other files are kept)")
    p.add_argument("--panel-width", type=_int("--panel-width", minimum=16, maximum=4096), default=480, metavar="PX",
                   help="width of each panel in pixels (default 480)")
    add_render_options(p, figures=True)


def _normals_command(command) -> None:
    """``impasto normals``'s options."""
    p = command("normals", help="write the normal map of a heightfield",
                       description="The normal map the renderer shades with, as an RGB PNG.")
    p.add_argument("height", metavar="HEIGHT",
                   help="the heightfield, or a folder written by 'impasto paint' (then its height scale is the default)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output .png")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S",
                   help=f"relief in object units, the painting 1 unit tall (default {DEFAULT_HEIGHT_SCALE:g}, or the folder's)")
    p.add_argument("--normal-filter", choices=NORMAL_FILTERS, default=DEFAULT_NORMAL_FILTER,
                   help=f"{' | '.join(NORMAL_FILTERS)} (default {DEFAULT_NORMAL_FILTER})")
    p.add_argument("--convention", choices=("opengl", "directx"), default="opengl", help="green = +v (opengl, glTF) or flipped (directx)")
    p.add_argument("--bits", type=int, choices=(8, 16), default=8, help="bits per channel, 8 or 16 (default 8)")
    p.add_argument("--aspect", type=_num("--aspect", minimum=0, exclusive_minimum=True), metavar="A",
                   help="width/height of the surface in object units (default: the heightfield's)")


def _export_command(command) -> None:
    """``impasto export``'s options."""
    p = command("export", help="write the painting as a glTF 2.0 asset (.glb or .gltf) for engines and 3D tools",
                       description="The displaced mesh (positions, normals, tangents, UVs), the painting as baseColorTexture and "
                                   "the heightfield's normal map as normalTexture, lit the way impasto's 'both' mode lights it.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="painting.glb (one file) or painting.gltf (+ .bin and PNGs beside it)")
    p.add_argument("--grid", type=_ranged("--grid", "export_grid"), metavar="N",
                   help="mesh segments along the painting's height (default: heightfield rows, at most 256; --flat: 1)")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S",
                   help=f"relief in object units, the painting 1 unit tall (default {DEFAULT_HEIGHT_SCALE:g}, or the folder's)")
    p.add_argument("--midlevel", type=_ranged("--midlevel"), default=0.0, metavar="M", help="height that stays on the surface (default 0)")
    p.add_argument("--size-cm", type=_arg(lambda t: parse_vector("--size-cm", t, 2 if "," in t else 1, minimum=0)), metavar="W[,H]",
                   help="real size of the painting in centimetres: its width (the height follows its shape) or width,height "
                        "of its shape (glTF is in metres; default: 1 unit = 1 m)")
    p.add_argument("--flat", action="store_true", help="an undisplaced surface that the normal map alone lights (a plane: 4 vertices)")
    p.add_argument("--mesh", default="plane", metavar="|".join(BUILTIN_MESHES) + "|FILE", help="surface to paint on (default plane)")
    p.add_argument("--normal-filter", choices=SLOPE_FILTERS, default=DEFAULT_NORMAL_FILTER,
                   help="central | sobel | scharr (default central)")
    p.add_argument("--shininess", type=_ranged("--shininess"), default=Material().shininess, metavar="N",
                   help="Blinn-Phong exponent; written as roughness (2/(N+2))^0.25")


def _maps_command(command) -> None:
    """``impasto maps``'s options."""
    p = command("maps", help="write the texture set engines expect: base colour, normal (OpenGL, DirectX), height, AO",
                       description="basecolor.png, normal_opengl.png, normal_directx.png, 16-bit height.png, ao.png, maps.json "
                                   "(scale, midlevel) and README.txt (Blender, three.js, Unity, Unreal).")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write (created if missing; its other files are kept)")
    p.add_argument("--height-scale", type=_ranged("--height-scale"), metavar="S",
                   help=f"relief in object units (default {DEFAULT_HEIGHT_SCALE:g}, or the folder's)")
    p.add_argument("--midlevel", type=_ranged("--midlevel"), default=0.0, metavar="M", help="height that stays on the surface (default 0)")
    p.add_argument("--normal-filter", choices=SLOPE_FILTERS, default=DEFAULT_NORMAL_FILTER,
                   help="central | sobel | scharr (default central)")


def _repaint_command(command) -> None:
    """``impasto repaint``'s options."""
    from ..painter.replay import MAX_SCALE

    p = command("repaint", help="paint a painting again at any size from its recorded strokes (for print and close-ups)",
                       description="Lay the strokes of a folder 'impasto paint' wrote down again, SCALE times larger: the same "
                                   "strokes in the same order, their points, radii and pressure waves scaled, onto a canvas "
                                   "SCALE times larger, with its relief; no photo and no layer search. At scale 1 it gives "
                                   "the folder's painting.png and height.png bit for bit. What does not scale: each brush "
                                   "texture is 256x64 texels whatever the stroke's size, so large scales magnify its "
                                   "bristle ridges. Writes a painting folder as 'impasto paint' does.")
    p.add_argument("folder", metavar="DIR", help="a folder written by 'impasto paint' (its strokes.json and params.json)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the folder to write the larger painting to")
    p.add_argument("--scale", type=_num("--scale", minimum=1, maximum=MAX_SCALE), default=2.0, metavar="K",
                   help=f"how many times larger, 1 to {MAX_SCALE:g}, making whole pixels (default 2)")
    p.add_argument("--no-preview", action="store_true", help="do not render preview.png")


def _web_command(command) -> None:
    """``impasto web``'s options."""
    from ..web import DEFAULT_QUALITY, IMAGE_FORMATS

    p = command("web", help="write a web page of the painting's relief that anyone can open (WebGL2, no network)",
                       description="One self-contained HTML file: the painting as lit 3D paint, drawn in the browser by "
                                   "impasto's own shaders; drag moves the light, shift-drag orbits, the wheel zooms. The "
                                   "render options set the view it opens on; window.impasto scripts it.")
    _add_painting(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="page.html (one file, images inlined: opens from file:// or any static host) or a folder "
                        "(index.html, the painting and height.webp beside it, for paintings too large to inline; "
                        "served over HTTP, as browsers refuse file:// images to WebGL)")
    p.add_argument("--quality", type=_ranged("--quality"), default=DEFAULT_QUALITY, metavar="Q",
                   help=f"JPEG or WebP quality of the painting, 1-100 (default {DEFAULT_QUALITY})")
    p.add_argument("--image-format", choices=IMAGE_FORMATS, default="jpeg",
                   help="the painting as jpeg | webp | png (lossless) (default jpeg)")
    p.add_argument("--settings", metavar="FILE",
                   help="render settings (.json or .toml, e.g. saved by the viewer); options given here override them")
    add_render_options(p)


def _glsl_command(command) -> None:
    """``impasto glsl``'s options."""
    p = command("glsl", help="write impasto.glsl: the paper's displacement, normal-from-height and Blinn-Phong for your own shaders",
                       description="The standalone GLSL library impasto's renderer is built from (functions only, GLSL 3.30+).")
    p.add_argument("-o", "--output", metavar="FILE", help="where to write it (default: print it)")


def _demo_command(command) -> None:
    """``impasto demo``'s options."""
    p = command("demo", help="paint the bundled photo and write a gallery of the paper's figures",
                       description="Paints the photo that ships with impasto (as 'impasto paint' does), then renders it "
                                   "and remakes the paper's figures on it.")
    p.add_argument("-o", "--output", default="impasto-demo", metavar="DIR", help="folder to write (default ./impasto-demo)")


def command_parser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    """The parser of the subcommand ``command`` of impasto's ``parser`` (:func:`build_parser`)."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


#: How the errors about a file's contents begin: their keys keep the file's names (``height_scale``).
_FILE_SOURCES = ("settings file ", "--params file ", "painting folder file ", "strokes file ", "manifest ", "lights file ")


def _as_options(message: str, parser: argparse.ArgumentParser, command: str, argv: list[str]) -> str:
    """A library error as the command line says it: the parameters it names become the options that set
    them (``distance`` -> ``--distance``, ``light_dir`` -> ``--light-dir``) when it names an option the
    user typed (a value from a settings or params file keeps its name there)."""
    if command is None:
        return message
    sub = command_parser(parser, command)
    typed = {t.split("=", 1)[0][2:].replace("-", "_") for t in argv if t.startswith("--")}
    options = {o[2:].replace("-", "_"): o for a in sub._actions for o in a.option_strings if o.startswith("--")}
    if message.startswith(_FILE_SOURCES) or not typed & set(re.findall(r"[a-z][a-z0-9_]*", message)):
        return message  # a file's value (named as the file names it), or about no option the user typed

    def swap(m: re.Match) -> str:
        word = m.group(0)
        # a name with an underscore is a parameter wherever it stands; a plain word only heading the message
        return options[word] if word in options and ("_" in word or m.start() == 0) else word

    return re.sub(r"(?<![\w'\".-])[a-z][a-z0-9_]*(?![\w'\".-])", swap, message)


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string, of the parser and its subcommands, that takes a value."""
    names: set[str] = set()
    stack = [parser]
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


