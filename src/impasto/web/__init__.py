"""One web page of a painting's relief: WebGL2, drawn by the package's own shaders, no network at all.

:func:`write_page` writes a self-contained HTML file (the painting, its heights, the shaders and the
page's script inlined) or, for a folder, ``index.html`` with its two images beside it. The shaders are
the ones ``impasto render`` compiles, composed here and turned into GLSL ES 3.00
(:func:`impasto.gl.programs.glsl_es`); the page's script (``page.js``) sets the same uniforms the
renderer sets, from settings with the keys of a settings file (:mod:`impasto.settings_file`).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import os
import re
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..validate import RANGES, check_range

__all__ = ["write_page", "page_files", "page_html", "folder_names", "Page", "WEB_SHADERS", "IMAGE_FORMATS", "DEFAULT_QUALITY"]

#: The package's shaders the page compiles (composed, as GLSL ES 3.00).
WEB_SHADERS = ("surface.vert", "surface.frag", "fullscreen.vert", "gradient.frag", "visibility.frag",
               "occlusion_horizons.frag", "occlusion.frag", "present.frag")
#: How the painting is stored in the page: lossy JPEG or WebP at ``quality``, or lossless PNG.
IMAGE_FORMATS = ("jpeg", "webp", "png")
DEFAULT_QUALITY = 90


@dataclasses.dataclass(frozen=True)
class Page:
    """A page written: its files, and its weight in bytes (all of them)."""

    files: tuple[Path, ...]
    weight: int


def _asset(name: str) -> str:
    return resources.files("impasto").joinpath("web", name).read_text(encoding="utf-8")


def painting_bytes(painting: np.ndarray, image_format: str = "jpeg", quality: int = DEFAULT_QUALITY) -> bytes:
    """The painting (uint8 sRGB (H, W, 3)) encoded as the page stores it: JPEG (4:2:0, as cameras save
    them) or WebP at ``quality``, or PNG."""
    from PIL import Image, JpegImagePlugin, PngImagePlugin, WebPImagePlugin  # noqa: F401  (registered: no Image.init(), 50 ms)

    image = Image.fromarray(np.ascontiguousarray(painting[..., :3]))
    buf = io.BytesIO()
    if image_format == "png":
        image.save(buf, "PNG", compress_level=6)
    elif image_format == "webp":
        image.save(buf, "WEBP", quality=int(quality), method=4)
    else:
        image.save(buf, "JPEG", quality=int(quality), subsampling="4:2:0")
    return buf.getvalue()


def height_bytes(height: np.ndarray) -> tuple[bytes, tuple[float, float]]:
    """The heightfield as a lossless WebP whose red and green hold the high and low bytes of 16 bits
    (browsers decode images to 8 bits a channel; lossless WebP is exact, and a third smaller than PNG
    on painted relief), and the range ``(lo, hi)`` the 16 bits span: ``(0, 1)`` for heights in [0, 1]
    (a 16-bit PNG's exactly), else the heights' own."""
    from PIL import Image, WebPImagePlugin  # noqa: F401  (registered: no Image.init(), 50 ms)

    h = np.asarray(height, np.float64)
    lo, hi = (0.0, 1.0) if h.min() >= 0.0 and h.max() <= 1.0 else (float(h.min()), float(h.max()))
    q = np.round((h - lo) / max(hi - lo, 1e-30) * 65535.0).clip(0, 65535).astype(np.uint16)
    rgb = np.zeros(h.shape + (3,), np.uint8)
    rgb[..., 0], rgb[..., 1] = q >> 8, q & 255
    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, "WEBP", lossless=True, method=2, quality=50)  # (more effort: 1 % smaller, 10x slower)
    return buf.getvalue(), (lo, hi)


#: The ranges the page checks a link's view against (its URL's hash), as the settings files are checked.
_LINK_RANGES = ("height_scale", "light_size", "azimuth", "elevation", "distance", "fov", "zoom", "position", "blend")


def page_data(inputs, settings, images: dict, height_range: tuple[float, float]) -> dict:
    """What the page's script reads: the settings it opens on, the facts of the renderer it needs (camera
    presets, default grid, shadow steps, the occlusion's offsets (a define), the plane's tangent gradients), the
    shaders, the images (data URLs or file names)."""
    from ..camera import PERSPECTIVE_FILL
    from ..gl.programs import glsl_es
    from ..gl.recent import KEEP_RECENT
    from ..gl.relief import occlusion_offsets_define
    from ..heightfield import SHADOW_MAX_STEPS
    from ..mesh import plane
    from ..navigation import DRAG_DOWNSCALE, DRAG_GRID
    from ..scene import CAMERA_PRESETS, MODES, Camera, RenderSettings, default_grid
    from ..settings_file import settings_to_dict

    hh, hw = inputs.height.shape
    ph, pw = inputs.painting.shape[:2]
    aspect = pw / ph
    unit = plane(aspect, 1)  # the plane's tangent gradients are the same at every vertex
    return {
        "settings": settings_to_dict(settings),
        "defaults": settings_to_dict(RenderSettings()),
        "painting": {"width": pw, "height": ph, "name": Path(inputs.painting_name).name},
        "heights": {"width": hw, "height": hh, "range": list(height_range)},
        "images": images,
        "shaders": {name: glsl_es(name) for name in WEB_SHADERS},
        "facts": {
            "camera_presets": {p: dataclasses.asdict(Camera(p).resolved()) for p in CAMERA_PRESETS},
            "perspective_fill": PERSPECTIVE_FILL,
            "default_grid": default_grid(hh),
            "shadow_max_steps": int(SHADOW_MAX_STEPS),
            "keep_recent": KEEP_RECENT,
            "drag_downscale": DRAG_DOWNSCALE,
            "drag_grid": DRAG_GRID,
            "occlusion_offsets_define": occlusion_offsets_define(hh, hw, aspect),
            "grad_u": [float(x) for x in unit.grad_u[0]],
            "grad_v": [float(x) for x in unit.grad_v[0]],
            "modes": list(MODES),
            "ranges": {k: [RANGES[k]["minimum"], RANGES[k]["maximum"]] for k in _LINK_RANGES},
        },
    }


def page_html(data: dict) -> str:
    """The page: its HTML, style and script, with ``data`` (:func:`page_data`) inlined as JSON."""
    # every "<" escaped: not only "</script>" ends the script early, "<!--" with "<script" inside script data
    # switches the HTML tokenizer to a state that swallows the rest of the page's script
    text = json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")
    parts = {"/*IMPASTO_STYLE*/": _asset("page.css"), "/*IMPASTO_SCRIPT*/": _asset("page.js"), "/*IMPASTO_DATA*/": text,
             "IMPASTO_TITLE": html.escape(data["painting"]["name"])}
    # one pass over the template: nothing put in (a painting's name) is taken for a placeholder
    return re.sub("|".join(re.escape(k) for k in parts), lambda m: parts[m.group(0)], _asset("page.html"))


def _data_url(kind: str, data: bytes) -> str:
    return f"data:{kind};base64,{base64.b64encode(data).decode('ascii')}"


def page_files(inputs, view, *, quality: int = DEFAULT_QUALITY, image_format: str = "jpeg", inline: bool = True) -> dict:
    """The page's files by name, their contents: ``{"page.html": text}`` with its images inlined, or (not
    ``inline``) ``index.html`` with ``painting.jpg|webp|png`` and ``height.webp`` beside it. ``inputs``:
    :func:`impasto.folder.resolve_inputs`'s; ``view``: the :class:`~impasto.scene.RenderSettings` the page
    opens on (the plane, no wireframe: what the page draws)."""
    from ..validate import check_choice

    check_choice("image format", image_format, IMAGE_FORMATS)
    quality = int(check_range("quality", quality))
    if view.mesh != "plane":
        raise InputError(f"a web page draws the painting's plane; got mesh {str(view.mesh)!r}")
    if view.wireframe != "off":
        raise InputError(f"a web page draws no wireframe; got wireframe {view.wireframe!r}")
    check_image_size(inputs.painting.shape[:2], inputs.height.shape, image_format)
    picture = painting_bytes(inputs.painting, image_format, quality)
    heights, height_range = height_bytes(inputs.height)
    if inline:
        images = {"painting": _data_url(f"image/{image_format}", picture), "height": _data_url("image/webp", heights)}
        return {"page.html": page_html(page_data(inputs, view, images, height_range))}
    index, painting_name, height_name = folder_names(image_format)
    html = page_html(page_data(inputs, view, {"painting": painting_name, "height": height_name}, height_range))
    return {index: html, painting_name: picture, height_name: heights}


#: The longest side each image format of the page holds, in pixels (WebP's limit: 16383).
FORMAT_MAX_SIDE = {"jpeg": 65500, "webp": 16383, "png": 2**31 - 1}


def check_image_size(painting_shape, height_shape, image_format: str) -> None:
    """Refuse, before any encoding, a painting or heightfield larger than the page's image formats hold
    (the heights are always WebP)."""
    for what, (h, w), fmt in (("painting", painting_shape, image_format), ("heightfield", height_shape, "webp")):
        most = FORMAT_MAX_SIDE[fmt]
        if max(w, h) > most:
            hint = " (--image-format jpeg or png holds it)" if what == "painting" else ""
            raise InputError(f"the {what} is {w}x{h}, but a web page stores it as {fmt.upper()}, which holds at most "
                             f"{most} pixels a side{hint}; give a smaller one")


def folder_names(image_format: str = "jpeg") -> tuple[str, str, str]:
    """The files of a folder page: ``index.html``, the painting (``painting.jpg|webp|png``), ``height.webp``."""
    return "index.html", f"painting.{ {'jpeg': 'jpg'}.get(image_format, image_format) }", "height.webp"


def page_is_file(out) -> bool:
    """Whether the page ``out`` is one ``.html`` file, else a folder (:func:`impasto.outputs.names_folder`)."""
    from ..outputs import names_folder

    if names_folder(out):
        return False
    if Path(out).suffix.lower() != ".html":
        raise InputError(f"a web page is a .html file or a folder; got {os.fspath(out)!r} (end it with '/' for a folder of that name)")
    return True


def write_page(painting, height=None, out="page.html", *, settings=None, quality: int = DEFAULT_QUALITY,
               image_format: str = "jpeg", inputs=None, **options) -> Page:
    """Write the web page of a painting's relief (:func:`page_files`).

    Parameters
    ----------
    painting, height : as for :func:`impasto.render` (a painting folder gives its height scale)
    out : a ``.html`` file (self-contained: images inlined) or a folder (``index.html`` with
        ``painting.jpg|webp|png`` and ``height.webp`` beside it, for paintings too large to inline; such
        a page must be served over HTTP: browsers refuse images from ``file://`` to WebGL)
    settings, **options : the view the page opens on, as for :func:`impasto.render`
    quality : JPEG or WebP quality of the painting, 1-100
    image_format : ``jpeg``, ``webp`` or ``png`` (lossless)
    inputs : the painting and height already read (:func:`impasto.folder.resolve_inputs` of the same
        ``painting, height``), so they are not read again

    Returns the :class:`Page` written (its files and weight in bytes).
    """
    from ..folder import input_paths, resolve_inputs
    from ..outputs import Outputs
    from ..render import view_settings
    from ..validate import check_choice

    inline = page_is_file(out)
    out = Path(out)
    check_choice("image format", image_format, IMAGE_FORMATS)
    with Outputs(inputs=input_paths(painting, height)) as outputs:
        if inline:
            files = [outputs.file(out, kinds=(".html",))]
        else:  # every format's painting is the page's: one written in another format before goes
            site = outputs.folder(out, owned={*folder_names(image_format), *(folder_names(f)[1] for f in IMAGE_FORMATS)})
            files = [site / name for name in folder_names(image_format)]
        inputs = inputs if inputs is not None else resolve_inputs(painting, height)
        view = view_settings(inputs, settings, **options)
        contents = page_files(inputs, view, quality=quality, image_format=image_format, inline=inline)
        for path, data in zip(files, contents.values()):
            outputs.write(path, data)
    return Page(tuple(files), sum(p.stat().st_size for p in files))
