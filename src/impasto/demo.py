"""What ``impasto demo`` makes: the bundled photo painted, as a painting folder, with the paper's figures,
an oblique render, a light sweep and a web page beside it (:data:`DEMO_FILES`)."""

from __future__ import annotations

from typing import Any, Callable

from .animate import animate, gif_bytes
from .figures import FIGURE_DEFAULTS, FIGURE_FILES, figure_images
from .folder import FOLDER_FILES, HEIGHT_FILE, PAINTING_FILE, Inputs, folder_contents
from .io import png_bytes
from .painter import Painting, paint
from .render import build_settings, preview_image, render
from .samples import demo_photo_path
from .web import page_files

__all__ = ["DEMO_FILES", "DEMO_RENDER", "DEMO_SWEEP", "DEMO_PAGE", "demo_contents"]

#: The demo's render of its painting, and the file it goes to.
DEMO_RENDER: tuple[str, dict[str, Any]] = ("render_oblique.png", dict(camera="oblique", size=(960, 640)))
#: The demo's film: a light sweeping round the painting 20 degrees high, and the file it goes to.
DEMO_SWEEP: tuple[str, dict[str, Any]] = ("light_sweep.gif", dict(motion="light", frames=24, fps=12, light_elevation=20.0, size=(360, 240)))
#: The demo's web page (impasto web), opening on the oblique view.
DEMO_PAGE: tuple[str, dict[str, Any]] = ("page.html", dict(camera="oblique"))
#: Every file ``impasto demo`` writes.
DEMO_FILES = FOLDER_FILES + (DEMO_RENDER[0],) + FIGURE_FILES + (DEMO_SWEEP[0], DEMO_PAGE[0])


def demo_contents(progress=None, say: Callable[[str], None] | None = None) -> tuple[Painting, dict[str, bytes | str]]:
    """The bundled photo painted (the default style, seed 0) and the demo's files by name, encoded.

    ``progress``: the painter's (:func:`impasto.paint`); ``say``: told each step as it starts. Everything
    is rendered from the arrays in memory, which hold what the folder's files hold (16-bit heights)."""
    say = say or (lambda text: None)
    photo = demo_photo_path()
    say(f"painting {photo.name} (bundled, CC0) ...")
    result = paint(photo, seed=0, progress=progress)
    contents = folder_contents(result, source=f"impasto/data/{photo.name}",
                               preview=lambda: preview_image(result.painting, result.height, result.height_scale))
    say("rendering ...")
    name, view = DEMO_RENDER
    contents[name] = png_bytes(render(result.painting, result.height, height_scale=result.height_scale, **view))
    images = figure_images(result.painting, result.height, settings=build_settings(height_scale=result.height_scale, **FIGURE_DEFAULTS),
                           progress=lambda figure: say(f"rendering {figure} ..."))
    contents.update((figure, png_bytes(img)) for figure, img in images.items())
    say("rendering the light sweep ...")
    name, film = DEMO_SWEEP
    contents[name] = gif_bytes(animate(result.painting, result.height, height_scale=result.height_scale, **film), fps=film["fps"])
    say("writing the web page ...")
    name, view = DEMO_PAGE
    inputs = Inputs(result.painting, result.height, PAINTING_FILE, HEIGHT_FILE, result.height_scale)  # (as the folder's)
    contents[name] = page_files(inputs, build_settings(height_scale=result.height_scale, **view))["page.html"]
    return result, contents
