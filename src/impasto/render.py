"""The public render call: paths or arrays in, an sRGB image array out (what ``impasto render`` does)."""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .folder import choose_height_scale, resolve_inputs
from .io import scaled_down
from .scene import DEFAULT_LIGHT_AZIMUTH, DEFAULT_LIGHT_ELEVATION, Camera, Light, Material, RenderSettings

__all__ = ["build_settings", "view_settings", "render", "preview_image", "RENDER_OPTIONS", "PREVIEW_LIGHT", "PREVIEW_MAX_SIDE"]

_CAMERA = ("azimuth", "elevation", "distance", "fov", "zoom")
_MATERIAL = ("ambient", "diffuse", "specular", "shininess", "blend", "unpainted")
_LIGHT = ("light_dir", "light_pos", "light_azimuth", "light_elevation")
_DIRECT = ("mode", "height_scale", "midlevel", "normal_filter", "grid", "mesh", "size", "samples", "wireframe", "background", "shading",
           "shadows", "occlusion", "light_size")

#: Raking light of a painting folder's ``preview.png``: azimuth and elevation in degrees.
PREVIEW_LIGHT = (135.0, 25.0)
#: The longest side of ``preview.png``, pixels: larger paintings are previewed scaled down.
PREVIEW_MAX_SIDE = 2048

#: Every keyword :func:`render` takes besides the inputs and ``settings``.
RENDER_OPTIONS = _DIRECT + ("camera",) + _CAMERA + _LIGHT + _MATERIAL


def build_settings(settings: RenderSettings | None = None, **options) -> RenderSettings:
    """Settings from keyword options, over ``settings`` (or the defaults). Options left None are ignored.

    ``camera`` is a preset name (``top``, ``oblique``, ``grazing``) or a :class:`Camera`; ``azimuth``,
    ``elevation``, ``distance``, ``fov``, ``zoom`` override it. The light is one of ``light_dir`` (towards the
    light), ``light_pos`` (a point light) or ``light_azimuth``/``light_elevation`` (raking light).
    """
    unknown = sorted(set(options) - set(RENDER_OPTIONS))
    if unknown:
        raise InputError(f"unknown render option(s) {', '.join(unknown)}; known: {', '.join(RENDER_OPTIONS)}")
    base = settings if settings is not None else RenderSettings()
    opts = {k: v for k, v in options.items() if v is not None}
    changes = {k: opts[k] for k in _DIRECT if k in opts}

    camera = opts.get("camera")
    if isinstance(camera, Camera):
        cam = camera
    else:
        cam = base.camera if camera is None else Camera(str(camera))
    cam_changes = {k: opts[k] for k in _CAMERA if k in opts}
    if cam_changes or camera is not None:
        changes["camera"] = Camera(cam.preset, **{k: cam_changes.get(k, getattr(cam, k)) for k in _CAMERA})

    given: list[str] = [k for k in ("light_dir", "light_pos") if k in opts]
    angles: list[str] = [k for k in ("light_azimuth", "light_elevation") if k in opts]
    if len(given) + (1 if angles else 0) > 1:
        raise InputError("give one light: light_dir, light_pos, or light_azimuth/light_elevation; got " + ", ".join(given + angles))
    if "light_dir" in opts:
        changes["light"] = Light.directional(opts["light_dir"])
    elif "light_pos" in opts:
        changes["light"] = Light.point(opts["light_pos"])
    elif angles:
        changes["light"] = Light.raking(opts.get("light_azimuth", DEFAULT_LIGHT_AZIMUTH),
                                        opts.get("light_elevation", DEFAULT_LIGHT_ELEVATION))

    mat = {k: opts[k] for k in _MATERIAL if k in opts}
    if mat:
        m = base.material
        changes["material"] = Material(**{k: mat.get(k, getattr(m, k)) for k in _MATERIAL})
    return base.replace(**changes) if changes else base


def view_settings(inputs, settings: RenderSettings | None = None, **options) -> RenderSettings:
    """The settings a view of ``inputs`` (:func:`impasto.folder.resolve_inputs`) asks for: ``options`` over
    ``settings``, where settings given bring their own height scale; without them the height scale is
    the one given, else the one the painting folder records (its ``params.json``), else the default.
    Every caller that renders a painting it was handed (render, animate, figures, the command line)
    takes its settings from here."""
    if settings is None:
        options["height_scale"] = choose_height_scale(options.get("height_scale"), inputs.height_scale)
    return build_settings(settings, **options)


def render(painting, height=None, settings: RenderSettings | None = None, **options) -> np.ndarray:
    """Render a painting and its heightfield as a lit 3D surface.

    Parameters
    ----------
    painting : path or array_like
        The decal (sRGB), or a folder written by ``impasto paint`` (then ``height`` is None, and the
        folder's ``params.json`` gives the default ``height_scale``: the relief it was painted with).
    height : path or array_like of shape (H, W), optional
        The heightfield (8/16-bit PNG, TIFF, float TIFF, .npy, or an array).
    settings : RenderSettings, optional
    **options
        Any of :data:`RENDER_OPTIONS`, e.g. ``mode="both"``, ``height_scale=0.05``, ``camera="grazing"``.

    Returns
    -------
    ndarray of shape (H, W, 3), uint8
        The image, sRGB, row 0 at the top.

    Examples
    --------
    >>> import numpy as np, impasto
    >>> img = impasto.render(np.full((8, 8, 3), 200, np.uint8), np.zeros((8, 8)), mode="normal", samples=1)
    >>> img.shape, img.dtype
    ((8, 8, 3), dtype('uint8'))
    """
    from .gl import Renderer

    inputs = resolve_inputs(painting, height)
    s = view_settings(inputs, settings, **options)
    renderer = Renderer(inputs.painting, inputs.height)
    try:
        return renderer.render(s)
    finally:
        renderer.release()


def preview_image(painting: np.ndarray, height: np.ndarray, height_scale: float) -> np.ndarray:
    """``preview.png``'s picture: ``painting`` (H, W, 3) with ``height`` at ``height_scale`` rendered by
    impasto's renderer from the top, ``both`` mode, under the raking light :data:`PREVIEW_LIGHT`; (H, W, 3)
    uint8 sRGB, or at most :data:`PREVIEW_MAX_SIDE` on the longer side for larger paintings (both maps
    scaled down first: a preview is for a screen, and its shadows at 12 MP cost seconds). A painted or a
    captured painting: whatever a folder holds."""
    painting, height = scaled_down(painting, PREVIEW_MAX_SIDE), scaled_down(height, PREVIEW_MAX_SIDE)
    az, el = PREVIEW_LIGHT
    return render(painting, height, height_scale=height_scale, camera="top", mode="both",
                  light_azimuth=az, light_elevation=el)
