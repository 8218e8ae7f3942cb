"""The interactive window: the painting in real time, through the same renderer as ``impasto render``.

Each frame the :class:`~impasto.gl.Renderer` draws the current :class:`~impasto.scene.RenderSettings`
into its own sRGB target (exactly what ``impasto render`` reads back) and that image is copied to the
window unchanged; a Dear ImGui panel (imgui-bundle) floats over it. Mouse and keys go through
:class:`~impasto.navigation.Navigator`, which is tested without a window. A new grid or mesh is built
on a worker thread while the old one keeps drawing, so the window stays responsive.

Optional dependencies (``pip install 'impasto[viewer]'``): moderngl-window, glfw and imgui-bundle; they
are imported only here.
"""

from __future__ import annotations

import concurrent.futures
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .animate import DEFAULT_FPS, DEFAULT_SECONDS, VIEW_MOTIONS
from .errors import ImpastoError, InputError
from .gl.screen import Presenter, raw_bytes, read_rgb
from .heightfield import NORMAL_FILTERS
from .mesh import BUILTIN_MESHES
from .navigation import DRAG_DOWNSCALE, DRAG_GRID, KEY_BINDINGS, Navigator, help_text
from .scene import CAMERA_PRESETS, MODES, SHADING, WIREFRAME, Material, RenderSettings

if TYPE_CHECKING:
    from .painter.replay import Record, Replay

__all__ = ["Viewer", "ViewerUnavailableError"]

_INSTALL = "the viewer needs its optional dependencies: pip install 'impasto[viewer]' (moderngl-window, glfw, imgui-bundle)"
_DOUBLE_CLICK_S = 0.35
_PANEL_WIDTH = 330
_LABEL_WIDTH = 118  # pixels kept right of each widget for its label: "light elevation" fits

#: How the record button's menu names each of the films :func:`impasto.animate.animate` makes.
_MOTION_LABELS = {"light": "light sweep", "orbit": "turntable", "height": "height", "paint": "painting it"}


class ViewerUnavailableError(ImpastoError):
    """The window cannot be opened: missing dependencies or no display."""


@dataclass
class FrameClock:
    """Frame times over the last ``window`` frames (seconds)."""

    window: int = 30
    times: list = field(default_factory=list)

    def tick(self, seconds: float) -> None:
        self.times.append(seconds)
        del self.times[: -self.window]

    @property
    def frame_ms(self) -> float:
        return 1000.0 * float(np.mean(self.times)) if self.times else 0.0

    @property
    def fps(self) -> float:
        return 1000.0 / self.frame_ms if self.times and self.frame_ms > 0 else 0.0


def _import_window():
    try:
        import moderngl_window  # noqa: F401
        from imgui_bundle import imgui
        from moderngl_window.context.glfw import Window
        from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer
    except ImportError as exc:
        raise ViewerUnavailableError(f"{_INSTALL} ({exc})") from None
    return Window, imgui, ModernglWindowRenderer


class Viewer:
    """A window showing ``painting`` with ``height`` under ``settings``.

    ``frames``: close after that many frames (scripted runs, tests, benchmarks); ``screenshot``: write
    the last frame there as PNG when closing; ``save_settings``: write the settings seen last there;
    ``drag_grid``: the grid drawn (at half resolution) while a mouse button is held (None: always the full
    settings); ``strokes``: the ``impasto paint`` folder of the painting, for a slider that shows it after
    any number of its strokes (:meth:`show_strokes`; its strokes.json is read when the slider first moves).
    """

    def __init__(self, painting, height, settings: RenderSettings, *, size=(1280, 720), title="impasto",
                 frames: int | None = None, screenshot=None, save_settings=None, outputs=None, panel: bool = True,
                 drag_grid: int | None = DRAG_GRID, strokes=None):
        Window, imgui, ImguiRenderer = _import_window()
        self.imgui = imgui
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # glfw warns, then raises: the error below says it once
                self.wnd = Window(title=title, size=tuple(size), gl_version=(3, 3), vsync=False, resizable=True)
        except Exception as exc:  # glfw raises its own errors when there is no display
            raise ViewerUnavailableError(f"no window could be opened ({exc}); on a machine without a screen run "
                                         "it under Xvfb (xvfb-run impasto view ...)") from None
        from .gl import Renderer

        self.ctx = self.wnd.ctx
        self.renderer = Renderer(painting, height, ctx=self.ctx, horizons="auto")  # the light is dragged
        self.frames, self.screenshot_path, self.save_settings_path = frames, screenshot, save_settings
        self.outputs = outputs  # an impasto.outputs.Outputs the closing files are written into (registered there)
        self.drag_grid = drag_grid
        self.presenter = Presenter(self.ctx)
        self.show_panel, self.show_help = panel, False
        self._pixel_ratio = max(1.0, self.wnd.buffer_size[0] / max(1, self.wnd.size[0]))
        self._panel_px = int(round((_PANEL_WIDTH + 16) * self._pixel_ratio))  # updated from the panel as drawn
        start = settings.replace(size=None)
        self.renderer.mesh(start)  # the first frame's mesh, built here rather than on the worker thread
        # zoom and pan take their scale from what the renderer's view shows in the window as it is now
        # (on the mesh on screen: one being built on the worker thread is not waited for)
        self.nav = Navigator(start, frame=lambda s: self.renderer.view(
            s.replace(mesh=self.drawn.mesh, grid=self.drawn.grid), self._render_size()))
        self.drawn = self.shown = start  # the settings of the frame on screen (its mesh is ready)
        self.pending: concurrent.futures.Future | None = None
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)
        self.clock = FrameClock()
        self.message = ""
        self.mesh_file = ""
        self.record_motion = 0  # the film the record button writes, of film_motions()
        from .painter.replay import stroke_count

        self.strokes_folder = strokes
        self.stroke_total = stroke_count(strokes) if strokes is not None else None  # None: no slider
        self.strokes = self.stroke_total or 0  # strokes shown (the slider)
        self._record: Record | None = None  # read when first needed (stroke_record)
        self._replay: Replay | None = None  # the strokes laid down again
        self._last_click = (0.0, 0, 0, None)
        self._drag_button = None
        imgui.create_context()
        imgui.get_io().set_ini_filename("")  # no imgui.ini written into the user's folder
        self.gui = ImguiRenderer(self.wnd)
        self._bind_events()

    # ------------------------------------------------------------------ events
    def _bind_events(self):
        w = self.wnd
        w.key_event_func = self._key
        w.mouse_position_event_func = self.gui.mouse_position_event
        w.mouse_press_event_func = self._press
        w.mouse_release_event_func = self._release
        w.mouse_drag_event_func = self._drag
        w.mouse_scroll_event_func = self._scroll
        w.unicode_char_entered_func = self.gui.unicode_char_entered
        w.resize_func = self.gui.resize
        self._keys = {}
        for name in KEY_BINDINGS:
            code = getattr(w.keys, "NUMBER_" + name if name.isdigit() else name.upper(), None)
            if code is not None:
                self._keys[code] = name

    def _gui_wants_mouse(self) -> bool:
        return self.show_panel and self.imgui.get_io().want_capture_mouse

    def _key(self, key, action, modifiers):
        self.gui.key_event(key, action, modifiers)
        if action != self.wnd.keys.ACTION_PRESS or (self.show_panel and self.imgui.get_io().want_capture_keyboard):
            return
        name = self._keys.get(key)
        if name is None:
            return
        action_name = self.nav.key(name)
        if action_name == "screenshot":
            self.message = self._screenshot_message()
        elif action_name == "help":
            self.show_help = not self.show_help
        elif action_name == "quit":
            self.wnd.close()

    def _press(self, x, y, button):
        self.gui.mouse_press_event(x, y, button)
        if self._gui_wants_mouse():
            return
        now = time.perf_counter()
        t, px, py, pb = self._last_click
        if now - t < _DOUBLE_CLICK_S and button == pb and abs(x - px) < 4 and abs(y - py) < 4:
            self.nav.double_click()
            now = 0.0  # a third click starts a new pair
        self._last_click = (now, x, y, button)
        self._drag_button = button

    def _release(self, x, y, button):
        self.gui.mouse_release_event(x, y, button)
        self._drag_button = None

    def _drag(self, x, y, dx, dy):
        self.gui.mouse_drag_event(x, y, dx, dy)
        if self._drag_button is None:
            return
        mods = self.wnd.modifiers
        if self._drag_button == self.wnd.mouse.middle or mods.ctrl:
            self.nav.pan(dx, dy)
        elif self._drag_button == self.wnd.mouse.right or mods.shift:
            self.nav.move_light(dx, dy)
        else:
            self.nav.orbit(dx, dy)

    def _scroll(self, x_offset, y_offset):
        self.gui.mouse_scroll_event(x_offset, y_offset)
        if not self._gui_wants_mouse():
            self.nav.zoom(y_offset)

    # ------------------------------------------------------------------ frames
    def _scene_x(self) -> int:
        """Left edge of the scene in the window's pixels: right of the settings panel while it is shown
        (and the window is at least twice as wide as the panel), so the panel covers none of the painting."""
        w = int(self.wnd.buffer_size[0])
        if not self.show_panel or w - self._panel_px < w / 2:
            return 0
        return self._panel_px

    def _render_size(self) -> tuple[int, int]:
        """The scene's size in pixels: the window's, less the panel's column while it is shown."""
        w, h = self.wnd.buffer_size
        return max(1, int(w) - self._scene_x()), max(1, int(h))

    def _settings_to_draw(self) -> RenderSettings:
        """The wanted settings if their mesh is ready; otherwise start building it and keep the last mesh."""
        want = self.nav.settings
        if self.renderer.has_mesh(want):
            return want
        if self.pending is None:
            self.pending_settings = want
            self.pending = self.pool.submit(self.renderer.build_mesh, want)
        if self.pending.done():
            try:
                self.renderer.add_mesh(self.pending_settings, self.pending.result())
                self.message = ""
            except Exception as exc:  # a bad mesh file must not close the window: say why, keep the old mesh
                self.message = str(exc) if isinstance(exc, ImpastoError) else f"mesh {self.pending_settings.mesh!r}: {exc}"
                self.nav.settings = self.nav.settings.replace(mesh=self.drawn.mesh, grid=self.drawn.grid)
            self.pending = None
            return self._settings_to_draw()
        self.message = "building the mesh ..."
        return self.nav.settings.replace(mesh=self.drawn.mesh, grid=self.drawn.grid)

    def frame(self) -> None:
        t0 = time.perf_counter()
        size = self._render_size()
        settings = self._settings_to_draw().replace(size=size)
        self.drawn = settings  # the view at full quality: what a screenshot and --save-settings record
        self.shown = self._while_dragging(settings)  # what this frame draws
        target = self.renderer.render_target(self.shown)
        screen = self.wnd.fbo
        self.presenter.show(target, screen, self._scene_x(), size, settings.background)
        screen.use()
        if self.show_panel or self.show_help:
            self._gui()
        self.clock.tick(time.perf_counter() - t0)

    def _while_dragging(self, settings: RenderSettings) -> RenderSettings:
        """The settings drawn while a mouse button is held: half the resolution and a coarser grid
        (``drag_grid``), so orbiting and moving the light keep up on a CPU renderer; released, the full
        settings come back."""
        if self._drag_button is None or not self.drag_grid:
            return settings
        w, h = settings.size
        quick = settings.replace(size=(max(1, w // DRAG_DOWNSCALE), max(1, h // DRAG_DOWNSCALE)), samples=1)
        if settings.mesh in BUILTIN_MESHES and self.renderer.grid_for(settings) > self.drag_grid:
            quick = quick.replace(grid=self.drag_grid)
        return quick

    def read_screen(self) -> np.ndarray:
        """The window's back buffer as drawn by the last :meth:`frame` (before the swap): uint8 (H, W, 3), top row first."""
        return read_rgb(self.ctx, self.wnd.fbo)

    def _gui(self):
        with raw_bytes(self.ctx):  # imgui's colours are bytes as they are
            self._draw_gui()

    def _draw_gui(self):
        imgui = self.imgui
        imgui.new_frame()
        if self.show_panel:
            imgui.set_next_window_pos((8, 8), imgui.Cond_.first_use_ever)
            imgui.set_next_window_size((_PANEL_WIDTH, 0), imgui.Cond_.first_use_ever)
            imgui.begin("impasto")
            imgui.push_item_width(-_LABEL_WIDTH)  # widgets leave room for their labels
            self._panel()
            imgui.pop_item_width()
            right = imgui.get_window_pos().x + imgui.get_window_size().x
            imgui.end()
            self._panel_px = int(round((right + 8) * self._pixel_ratio))
        if self.show_help:
            imgui.set_next_window_pos((_PANEL_WIDTH + 24, 8), imgui.Cond_.always)
            imgui.set_next_window_bg_alpha(0.9)
            imgui.begin("help", flags=imgui.WindowFlags_.always_auto_resize)
            imgui.text(help_text())
            imgui.end()
        imgui.render()
        self.gui.render(imgui.get_draw_data())

    def _panel(self):
        """The settings panel, a section at a time: each returns the settings it changed."""
        imgui, nav = self.imgui, self.nav
        s = nav.settings
        imgui.text(f"{self.clock.frame_ms:6.1f} ms  {self.clock.fps:5.1f} fps  {self._render_size()[0]}x{self._render_size()[1]}")
        if self.message:
            imgui.text_wrapped(self.message)
        changes = self._surface_section(s)
        imgui.separator()
        if self.stroke_total is not None:
            changed, n = imgui.slider_int("strokes", self.strokes, 0, self.stroke_total)
            if changed:
                self.message = self._strokes_message(n)
            imgui.separator()
        changes["material"] = self._material_section(s.material)
        imgui.separator()
        light = self._light_section(s, changes)
        imgui.separator()
        self._view_section()
        s2 = nav.settings  # (a camera preset or reset may have changed the view meanwhile)
        nav.settings = s2.replace(**{k: v for k, v in changes.items() if getattr(s2, k) != v})
        if light is not None:
            nav.set_light(*light)

    def show_strokes(self, count: int) -> None:
        """Show the painting as its first ``count`` strokes leave it: laid down onward from those shown, or
        again from the first when going back (onto one canvas, kept while the viewer is open)."""
        from .painter.replay import Replay

        record = self.stroke_record()
        count = max(0, min(int(count), record.stroke_count))
        if self._replay is None or count < self._replay.done:
            if self._replay is not None:
                self._replay.release()
            self._replay = Replay(record, ctx=self.ctx)
        self._replay.advance(count)
        self.renderer.set_surface(*self._replay.surface())
        self.strokes = count

    def stroke_record(self) -> Record:
        """The painting folder's record of its strokes, read (and every stroke checked) once, when first
        needed: by the slider or the record button's paint film."""
        from .painter.replay import read_record

        if self._record is None:
            self._record = read_record(self.strokes_folder)
            self.stroke_total = self._record.stroke_count  # (what strokes.json holds)
        return self._record

    def _strokes_message(self, count: int) -> str:
        try:
            self.show_strokes(count)
            return ""
        except ImpastoError as exc:
            self.stroke_total = None  # a record that cannot be laid down again: no slider
            return str(exc)

    def _combo(self, label, value, options):
        changed, index = self.imgui.combo(label, options.index(value), list(options))
        return options[index] if changed else value

    def _surface_section(self, s: RenderSettings) -> dict:
        """Mode, relief, normals, wireframe, shading, grid and mesh."""
        imgui, combo = self.imgui, self._combo
        changes = {"mode": combo("mode", s.mode, MODES)}
        vertex = imgui.checkbox("vertex normals (displacement)", s.mode == "displacement")
        if vertex[0]:
            changes["mode"] = "displacement" if vertex[1] else "both"
        changes["height_scale"] = imgui.slider_float("height scale", s.height_scale, 0.0, 0.3, "%.4f")[1]
        changes["midlevel"] = imgui.slider_float("midlevel", s.midlevel, 0.0, 1.0)[1]
        changes["normal_filter"] = combo("normal filter", s.normal_filter, NORMAL_FILTERS)
        changes["wireframe"] = combo("wireframe", s.wireframe, WIREFRAME)
        changes["shading"] = combo("shading", s.shading, SHADING)
        grid = s.grid if s.grid is not None else self.renderer.grid_for(s)
        changed, grid = imgui.slider_int("grid", grid, 1, 1024)
        if changed:
            changes["grid"] = grid
        meshes = list(BUILTIN_MESHES) + ["file"]
        current = s.mesh if s.mesh in BUILTIN_MESHES else "file"
        picked = combo("mesh", current, tuple(meshes))
        if picked != current and picked != "file":
            changes["mesh"] = picked
        _, self.mesh_file = imgui.input_text("mesh file", self.mesh_file)
        if imgui.button("load mesh file") and self.mesh_file:
            if Path(self.mesh_file).is_file():
                changes["mesh"] = Path(self.mesh_file)
            else:
                self.message = f"mesh file {self.mesh_file!r} does not exist"
        return changes

    def _material_section(self, m: Material) -> Material:
        """The paper's Blinn-Phong terms, and two looks at once: specular enhancement and the painting."""
        imgui = self.imgui
        mat = dict(
            ambient=imgui.slider_float("ambient", m.ambient, 0.0, 1.0)[1],
            diffuse=tuple(imgui.color_edit3("diffuse", list(m.diffuse))[1]),
            specular=tuple(imgui.color_edit3("specular", list(m.specular))[1]),
            shininess=imgui.slider_float("shininess", m.shininess, 1.0, 256.0, "%.0f", imgui.SliderFlags_.logarithmic)[1],
            blend=imgui.slider_float("decal blend", m.blend, 0.0, 1.0)[1],
            unpainted=m.unpainted,
        )
        if imgui.button("specular enhancement"):
            mat.update(specular=(1.0, 1.0, 1.0), shininess=64.0, blend=0.0)
        imgui.same_line()
        if imgui.button("painting"):
            mat = dict(vars(Material()))
        return Material(**mat)

    def _light_section(self, s: RenderSettings, changes: dict):
        """The light's angles and raking presets (returned as the new (azimuth, elevation), or None),
        shadows, occlusion and the light's size (into ``changes``)."""
        imgui = self.imgui
        az, el = self.nav.light_angles()
        ch_az, az2 = imgui.slider_float("light azimuth", az % 360.0, 0.0, 360.0, "%.0f")
        ch_el, el2 = imgui.slider_float("light elevation", el, 1.0, 90.0, "%.0f")
        for label, elev in (("raking 10", 10.0), ("raking 25", 25.0), ("overhead", 90.0)):
            if imgui.button(label):
                ch_el, el2 = True, elev
            imgui.same_line()
        imgui.new_line()
        # (the shadow and occlusion passes are redone only when the light, the relief or these change)
        changes["shadows"] = imgui.checkbox("shadows", s.shadows)[1]
        imgui.same_line()
        changes["occlusion"] = imgui.checkbox("occlusion", s.occlusion)[1]
        changes["light_size"] = imgui.slider_float("light size", s.light_size, 0.0, 20.0, "%.1f deg")[1]
        return (az2, el2) if ch_az or ch_el else None

    def _view_section(self) -> None:
        """Camera presets, reset, help, and what the view writes: a screenshot, a film, a web page."""
        imgui, nav = self.imgui, self.nav
        for preset in CAMERA_PRESETS:
            if imgui.button(preset):
                nav.camera_preset(preset)
            imgui.same_line()
        if imgui.button("reset"):
            nav.reset()
        imgui.same_line()
        if imgui.button("help"):
            self.show_help = not self.show_help
        if imgui.button("screenshot"):
            self.message = self._screenshot_message()
        imgui.same_line()
        motions = self.film_motions()
        _, self.record_motion = imgui.combo("##motion", min(self.record_motion, len(motions) - 1), [_MOTION_LABELS[m] for m in motions])
        imgui.same_line()
        if imgui.button("record 4 s"):  # the same film impasto animate writes, from this view
            self.message = self._record_message(motions[self.record_motion])
        if imgui.button("web page"):  # impasto web of this view (on its own line: the row above fills the panel)
            self.message = self._web_message()

    # ------------------------------------------------------------------ outputs
    def _screenshot_message(self) -> str:
        """A screenshot from the key or the button: what was written, or why not (the window stays open)."""
        try:
            return f"wrote {self.screenshot()}"
        except ImpastoError as exc:
            return str(exc)

    def screenshot(self, path=None) -> Path:
        """Write what is on screen, at full resolution, through ``Renderer.render`` (``impasto render``'s pixels)."""
        from .io import write_png

        path = Path(path or self.screenshot_path or f"impasto-{time.strftime('%Y%m%d-%H%M%S')}.png")
        img = self.renderer.render(self.drawn)
        self.wnd.fbo.use()
        return write_png(path, img)

    def film_motions(self) -> tuple[str, ...]:
        """The films the record button can write: the view's motions, and ``paint`` where the painting's
        folder records its strokes (the stroke slider is there)."""
        return VIEW_MOTIONS + (("paint",) if self.stroke_total is not None else ())

    def record(self, motion: str = "light", path=None, seconds: float = DEFAULT_SECONDS, fps: float = DEFAULT_FPS) -> Path:
        """Write a film of ``motion`` from the view on screen (``impasto animate``'s frames, through this
        window's renderer): .mp4 when imageio-ffmpeg is installed, else .gif; returns the file. ``paint``:
        ``seconds`` of the painting laid down again from its strokes, then the finished painting held
        (``impasto animate --motion paint``); the view shows what it showed before once it is written."""
        from .animate import film_plan, write_film

        if path is None:
            try:
                import imageio_ffmpeg  # noqa: F401

                suffix = ".mp4"
            except ImportError:
                suffix = ".gif"
            path = Path(f"impasto-{motion}-{time.strftime('%Y%m%d-%H%M%S')}{suffix}")
        if motion == "paint" and self.stroke_total is None:
            raise InputError("a paint film needs the painting's folder with its strokes: impasto view FOLDER")
        record = self.stroke_record() if motion == "paint" else None
        frames, fps, record, hold = film_plan(motion, self.strokes_folder, None, None, fps, seconds, None, record=record)
        shown = self.renderer.painting, self.renderer.height  # (a paint film lays the strokes down in the renderer)
        try:
            return write_film(None, self.drawn, motion, frames, fps, path, renderer=self.renderer, record=record, hold=hold)[0]
        finally:
            if motion == "paint":
                self.renderer.set_surface(*shown)
            self.wnd.fbo.use()

    def web_page(self, path=None) -> Path:
        """Write the web page of the view on screen (:func:`impasto.web.write_page`: it opens on these
        settings, drawn at the size of the browser's window); returns the file."""
        from .web import write_page

        path = Path(path or f"impasto-{time.strftime('%Y%m%d-%H%M%S')}.html")
        s = self.view_settings()
        return write_page(self.renderer.painting, self.renderer.height, path, settings=s.replace(size=None)).files[0]

    def _web_message(self) -> str:
        try:
            return f"wrote {self.web_page()}"
        except ImpastoError as exc:
            return str(exc)

    def _record_message(self, motion: str) -> str:
        try:
            return f"wrote {self.record(motion)}"
        except ImpastoError as exc:
            return str(exc)

    def view_settings(self) -> RenderSettings:
        """The settings of the view on screen, with its size and grid: ``impasto render --settings`` of
        them draws the same picture."""
        return self.renderer.resolved(self.drawn)  # drawn: the settings at the scene's size

    def _write_closing_files(self) -> None:
        from .io import png_bytes
        from .outputs import Outputs
        from .settings_file import settings_text

        out = self.outputs if self.outputs is not None else Outputs()
        paths = [p for p in (self.screenshot_path, self.save_settings_path) if p]
        if self.outputs is None:
            for p in paths:
                out.file(p)
        if self.screenshot_path:
            img = self.renderer.render(self.drawn)
            self.wnd.fbo.use()
            out.write(self.screenshot_path, png_bytes(img))
        if self.save_settings_path:
            out.write(self.save_settings_path, settings_text(self.save_settings_path, self.view_settings()))
        if self.outputs is None:
            out.commit()

    def run(self) -> int:
        count = 0
        try:
            while not self.wnd.is_closing:
                self.frame()
                count += 1
                if self.frames is not None and count >= self.frames:
                    self.last_screen = self.read_screen()
                    self.wnd.swap_buffers()
                    break
                self.wnd.swap_buffers()
            self._write_closing_files()
        finally:
            self.pool.shutdown(wait=False, cancel_futures=True)
            if self._replay is not None:
                self._replay.release()
            self.renderer.release()
            self.wnd.destroy()
        return count
