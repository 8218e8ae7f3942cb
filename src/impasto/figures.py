"""The paper's figures remade on the user's own painting, one image each and a labelled contact sheet.

=====  ======================================================  ==========================
file   what it shows                                           paper
=====  ======================================================  ==========================
fig2   texture mapping vs normal mapping                       Fig. 2 (a, b)
fig3   normal mapping vs displacement at a grazing view        Fig. 3
fig4   displacement / both / lighting only / wireframe         Fig. 4 (a-d)
fig5   height scale 0.3 vs 0.7 (of the figures' base scale)    Fig. 5
fig8   vertex normals vs pixel normals on a coarse grid        Fig. 8
fig9   decal / heightfield / normal mapping / displacement     Fig. 9
shadow Blinn-Phong vs shadows + occlusion, raking light        (beyond the paper)
=====  ======================================================  ==========================

The paper's figures are drawn as the paper drew them, without shadows or occlusion
(:data:`FIGURE_DEFAULTS`), unless the settings given ask for them; ``shadow`` shows the difference.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .folder import input_paths, resolve_inputs
from .io import png_bytes
from .outputs import Outputs
from .scene import Camera, Light, RenderSettings

__all__ = ["FIGURES", "FIGURE_FILES", "FIGURE_DEFAULTS", "make_figures", "figure_images", "figure_panels", "contact_sheet"]

#: The height scale the paper's "0.3" and "0.7" multiply: relief as a fraction of the painting's height.
PAPER_SCALE_UNIT = 0.1
#: What the figures' settings default to where the renderer's differ: the paper's light, which casts no shadows.
FIGURE_DEFAULTS: dict[str, Any] = {"shadows": False, "occlusion": False}
#: The raking light of the ``shadow`` figure (azimuth, elevation in degrees).
SHADOW_FIGURE_LIGHT = (135.0, 15.0)


@dataclass(frozen=True)
class Panel:
    label: str
    settings: RenderSettings | None  # None: show an input (decal or heightfield) instead of a render
    source: str = ""


def figure_panels(base: RenderSettings) -> dict[str, tuple[str, list[Panel]]]:
    """Each figure's title and row of panels by figure name, every rendered panel's settings made from
    ``base`` (the panels that show the inputs themselves have none)."""
    oblique, grazing = Camera("oblique"), Camera("grazing")
    close = Camera("grazing", elevation=14.0, distance=1.15)  # near the bottom edge, where relief meets the sky
    s = base.height_scale
    lit_only = replace(base.material, blend=0.0)
    low = base.replace(mode="both", camera=Camera("top"), light=Light.raking(*SHADOW_FIGURE_LIGHT))
    return {
        "fig2": ("Fig. 2  texture mapping vs normal mapping", [
            Panel("(a) texture mapping", base.replace(mode="texture", camera=oblique)),
            Panel("(b) normal mapping", base.replace(mode="normal", camera=oblique)),
        ]),
        "fig3": ("Fig. 3  normal mapping vs displacement mapping, grazing view", [
            Panel("normal mapping", base.replace(mode="normal", camera=close, height_scale=2 * s)),
            Panel("displacement mapping", base.replace(mode="displacement", camera=close, height_scale=2 * s)),
        ]),
        "fig4": ("Fig. 4  displacement mapping", [
            Panel("(a) displacement", base.replace(mode="displacement", camera=oblique)),
            Panel("(b) displacement + normal", base.replace(mode="both", camera=oblique)),
            Panel("(c) b without the decal", base.replace(mode="both", camera=oblique, material=lit_only)),
            Panel("(d) line structure of b", base.replace(mode="both", camera=oblique, wireframe="only", grid=32,
                                                           background=(1.0, 1.0, 1.0))),
        ]),
        "fig5": ("Fig. 5  height of the displacement", [
            *(Panel(f"height {k:g} (scale {k * PAPER_SCALE_UNIT:g})", base.replace(mode="both", camera=grazing,
                                                                                 height_scale=k * PAPER_SCALE_UNIT))
              for k in (0.3, 0.7)),
        ]),
        "fig8": ("Fig. 8  vertex normals vs pixel normals (grid 48)", [
            Panel("vertex normals (displacement)", base.replace(mode="displacement", camera=oblique, grid=48)),
            Panel("pixel normals (both)", base.replace(mode="both", camera=oblique, grid=48)),
        ]),
        "shadow": ("Shadows and occlusion (beyond the paper): a raking light 15 degrees high", [
            Panel("Blinn-Phong (the paper)", low.replace(shadows=False, occlusion=False)),
            Panel("+ shadows and occlusion", low.replace(shadows=True, occlusion=True)),
            Panel("lighting only, the paper", low.replace(shadows=False, occlusion=False, material=lit_only)),
            Panel("lighting only, shadowed", low.replace(shadows=True, occlusion=True, material=lit_only)),
        ]),
        "fig9": ("Fig. 9  decal, heightfield, normal mapping, displacement", [
            Panel("decal map", None, "painting"),
            Panel("heightfield map", None, "height"),
            Panel("normal mapping (Hertzmann 2002)", base.replace(mode="normal", camera=Camera("top"))),
            Panel("displacement + normal (grazing)", base.replace(mode="both", camera=close, height_scale=2 * s)),
        ]),
    }


FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig8", "fig9", "shadow")
#: The files :func:`make_figures` writes.
FIGURE_FILES = tuple(f"{name}.png" for name in FIGURES) + ("contact_sheet.png",)


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow built without FreeType
        return ImageFont.load_default()


def _labelled_row(images: list[np.ndarray], labels: list[str], title: str | None = None) -> np.ndarray:
    """Panels side by side with a caption under each (and a title above), white margins."""
    pad, cap = 8, 24
    h = max(im.shape[0] for im in images)
    w = sum(im.shape[1] for im in images) + pad * (len(images) + 1)
    top = 28 if title else 0
    sheet = Image.new("RGB", (w, h + cap + top + pad), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    if title:
        draw.text((pad, 6), title, fill=(20, 20, 20), font=_font(16))
    x = pad
    for im, label in zip(images, labels):
        sheet.paste(Image.fromarray(im), (x, top))
        draw.text((x + 2, top + h + 4), label, fill=(40, 40, 40), font=_font(13))
        x += im.shape[1] + pad
    return np.asarray(sheet)


def _input_panel(which: str, painting: np.ndarray, height: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    if which == "painting":
        img = Image.fromarray(painting)
    else:
        lo, hi = float(height.min()), float(height.max())
        grey = (height - lo) / (hi - lo) if hi > lo else np.zeros_like(height)
        img = Image.fromarray(np.rint(grey * 255).astype(np.uint8)).convert("RGB")
    return np.asarray(img.resize(size, Image.Resampling.LANCZOS))


def contact_sheet(rows: list[np.ndarray]) -> np.ndarray:
    """Stack figure rows vertically on white, left-aligned."""
    w = max(r.shape[1] for r in rows)
    out = np.full((sum(r.shape[0] for r in rows), w, 3), 255, np.uint8)
    y = 0
    for r in rows:
        out[y : y + r.shape[0], : r.shape[1]] = r
        y += r.shape[0]
    return out


def figure_images(painting, height=None, *, settings: RenderSettings | None = None, panel_width: int = 480,
                  progress=None, warn=None, **options) -> dict[str, np.ndarray]:
    """The figures of :data:`FIGURE_FILES` as ``uint8 (H, W, 3)`` sRGB images, by file name.

    Parameters
    ----------
    painting, height : paths or arrays (or a painting folder and None), as for :func:`impasto.render`
    settings : RenderSettings, optional
        Base settings (height scale, light, material, samples) the figures vary; default: the renderer's
        with :data:`FIGURE_DEFAULTS` (no shadows or occlusion, as the paper drew them) and the height
        scale of a painting folder (:func:`impasto.render.view_settings`).
    **options
        Render options over those, as for :func:`impasto.render`.
    panel_width : int
        Width of each panel in pixels; the height follows the painting's aspect.
    progress : callable(str), optional
        Called with each figure's name as it starts.
    warn : callable(str), optional
        Called with each likely mistake in the inputs (PAINTING and HEIGHT swapped, another aspect).
    """
    from .gl import Renderer
    from .render import view_settings

    inputs = resolve_inputs(painting, height)
    for note in inputs.warnings if warn is not None else ():
        warn(note)
    given = {k: v for k, v in options.items() if v is not None}
    base = view_settings(inputs, settings, **({**FIGURE_DEFAULTS, **given} if settings is None else given))
    ph, pw = inputs.painting.shape[:2]
    size = (int(panel_width), max(2, int(round(panel_width * ph / pw))))
    base = base.replace(size=size)
    images_out: dict[str, np.ndarray] = {}
    renderer = Renderer(inputs.painting, inputs.height)
    try:
        table = figure_panels(base)
        for name in FIGURES:
            title, panels = table[name]
            if progress:
                progress(name)
            images = [
                renderer.render(p.settings) if p.settings is not None else _input_panel(p.source, inputs.painting, inputs.height, size)
                for p in panels
            ]
            images_out[f"{name}.png"] = _labelled_row(images, [p.label for p in panels], title)
    finally:
        renderer.release()
    images_out["contact_sheet.png"] = contact_sheet(list(images_out.values()))
    return images_out


def make_figures(painting, height=None, out_dir=".", *, settings: RenderSettings | None = None,
                 panel_width: int = 480, progress=None, warn=None, inputs: dict | None = None, **options) -> list[Path]:
    """Render the paper's figures for a painting into the folder ``out_dir``; returns the files written.

    ``out_dir`` is made if missing and gets :data:`FIGURE_FILES` (other files in it are kept); it is
    checked before any rendering and written as a whole or not at all, and never over ``painting``,
    ``height`` or the files of ``inputs`` (role: paths, such as a settings file read). The other
    parameters are :func:`figure_images`'s.
    """
    with Outputs(inputs={**input_paths(painting, height), **(inputs or {})}) as out:
        folder = out.folder(out_dir, owned=FIGURE_FILES)
        images = figure_images(painting, height, settings=settings, panel_width=panel_width, progress=progress, warn=warn,
                               **options)
        files = [out.write(folder / name, png_bytes(img)) for name, img in images.items()]
    return files
