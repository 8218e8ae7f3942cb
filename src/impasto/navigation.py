"""Camera and light under the user's hands, without a window: what a viewer's mouse and keys do to the
:class:`~impasto.scene.RenderSettings` (issue 4's input handling, unit-tested on its own).

Conventions: ``dx`` to the right and ``dy`` down, in screen pixels (as windows report them). Dragging
right turns the painting to the right (the camera's azimuth decreases), dragging down tilts the camera
down towards the painting's plane; scrolling up zooms in; panning moves the painting with the mouse. With the light
modifier the same drags move
the light: right turns its azimuth clockwise as seen from the front, down lowers it (a more raking light).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .camera import View, frame_camera
from .scene import MODES, SHADING, WIREFRAME, Camera, Light, RenderSettings, light_angles

__all__ = ["Navigator", "KEY_BINDINGS", "help_text", "plane_frame", "ORBIT_DEG_PER_PX", "ZOOM_STEP", "ZOOM_RANGE", "DRAG_GRID",
           "DRAG_DOWNSCALE"]

#: Degrees of orbit per pixel of drag.
ORBIT_DEG_PER_PX = 0.4
#: What one scroll step up divides the view's extent by (what it shows grows by 1 / ZOOM_STEP).
ZOOM_STEP = 0.9
#: The sizes zoom reaches, relative to the framed view.
ZOOM_RANGE = (0.1, 5.0)
#: The elevation range of the orbiting camera: never under the painting, never exactly overhead.
ELEVATION_RANGE = (2.0, 89.5)
#: The elevation range of a dragged light (degrees above the painting).
LIGHT_ELEVATION_RANGE = (1.0, 90.0)
#: While a button is held a view is drawn this many times smaller each way, without multisampling and
#: with at most DRAG_GRID segments (the viewer's and the web page's quick frames), so dragging keeps up
#: on a CPU renderer; released, the full view comes back.
DRAG_DOWNSCALE, DRAG_GRID = 2, 64

#: Key -> (action, what the help overlay says).
KEY_BINDINGS: dict[str, tuple[str, str]] = {
    "m": ("cycle_mode", "next mode: " + " > ".join(MODES)),
    "w": ("cycle_wireframe", "wireframe: " + " > ".join(WIREFRAME)),
    "n": ("toggle_normals", "show normals as colours / lit"),
    "1": ("camera_top", "camera: top (pixel-exact)"),
    "2": ("camera_oblique", "camera: oblique"),
    "3": ("camera_grazing", "camera: grazing"),
    "r": ("reset", "reset camera, light and settings"),
    "s": ("screenshot", "screenshot to PNG (full resolution)"),
    "h": ("help", "show / hide this help"),
    "escape": ("quit", "quit"),
}


def help_text() -> str:
    """The help overlay: mouse first, then every key binding."""
    lines = [
        "left drag: orbit    right drag / shift + left drag: move the light",
        "middle drag / ctrl + left drag: pan    wheel: zoom",
        "double click: reset",
    ]
    lines += [f"{key:>6}  {text}" for key, (_, text) in KEY_BINDINGS.items()]
    return "\n".join(lines)


def plane_frame(aspect: float = 1.0, size: tuple[int, int] = (1280, 720)):
    """A ``frame`` for :class:`Navigator`: the views of the flat plane ``aspect`` wide and 1 tall at
    ``size`` pixels (what the viewer's renderer gives for the plane, without one)."""
    half = (aspect / 2.0, 0.5, 0.0)
    return lambda settings: frame_camera(settings.camera, tuple(-v for v in half), half, size)


@dataclass
class Navigator:
    """Turns input events into new settings; ``settings`` is always the current view.

    ``frame(settings)`` says what a view of these settings shows (a :class:`~impasto.camera.View`: the
    viewer passes its renderer's :meth:`~impasto.gl.Renderer.view` at the window's size); zoom and pan
    read their scale from it, so a wheel step enlarges what the view shows by ``1 / ZOOM_STEP`` and a
    drag of N pixels moves the painting N pixels, in every projection and for any aspect.
    """

    settings: RenderSettings
    frame: Callable[[RenderSettings], View] = field(default_factory=plane_frame)

    def __post_init__(self):
        self.initial = self.settings

    # ------------------------------------------------------------------ camera
    def _set_camera(self, **changes) -> None:
        self.settings = self.settings.replace(camera=self.settings.camera.replace(**changes))

    def orbit(self, dx: float, dy: float) -> None:
        cam = self.settings.camera
        r = cam.resolved()
        lo, hi = ELEVATION_RANGE
        changes: dict[str, object] = dict(azimuth=(r.azimuth - ORBIT_DEG_PER_PX * dx + 180.0) % 360.0 - 180.0,
                       elevation=min(hi, max(lo, r.elevation - ORBIT_DEG_PER_PX * dy)))
        if cam.preset == "top":  # orbiting leaves the orthographic top view, at the same angles and zoom
            changes["preset"] = "oblique"
        self._set_camera(**changes)

    def zoom(self, steps: float) -> None:
        """``steps`` > 0 zooms in (the wheel turned up): what the view shows grows by ``1 / ZOOM_STEP``
        a step, from :data:`ZOOM_RANGE` [0] to [1] times the framed size. An orthographic view is
        magnified; a perspective eye moves along its line of sight (nearer is larger at the centre)."""
        r = self.settings.camera.resolved()
        lo, hi = ZOOM_RANGE
        if r.orthographic:
            self._set_camera(zoom=min(hi, max(lo, r.zoom / ZOOM_STEP ** steps)))
            return
        framed = self.frame(self.settings).framed_distance
        assert framed is not None  # a perspective view is framed at a distance
        distance = r.distance if r.distance is not None else framed
        # apparent size = zoom * framed / distance: keep the distance within the same range of sizes
        d = min(r.zoom * framed / lo, max(r.zoom * framed / hi, distance * ZOOM_STEP ** steps))
        self._set_camera(distance=d)

    def pan(self, dx: float, dy: float) -> None:
        """Move the view with the drag (``dx`` right, ``dy`` down, pixels): the painting follows the mouse."""
        k = self.frame(self.settings).units_per_px
        px, py = self.settings.camera.resolved().pan
        self._set_camera(pan=(px - k * dx, py + k * dy))

    def camera_preset(self, preset: str) -> None:
        self.settings = self.settings.replace(camera=Camera(preset))

    # ------------------------------------------------------------------ light
    def light_angles(self) -> tuple[float, float]:
        """The light's azimuth and elevation in degrees (a point light: seen from the painting's centre)."""
        return light_angles(self.settings.light)

    def move_light(self, dx: float, dy: float) -> None:
        az, el = self.light_angles()
        self.set_light(az - ORBIT_DEG_PER_PX * dx, el - ORBIT_DEG_PER_PX * dy)

    def set_light(self, azimuth: float, elevation: float) -> None:
        """A directional (raking) light at ``azimuth``, ``elevation`` degrees, clamped to the range."""
        lo, hi = LIGHT_ELEVATION_RANGE
        self.settings = self.settings.replace(light=Light.raking(azimuth % 360.0, min(hi, max(lo, elevation))))

    # ------------------------------------------------------------------ keys and clicks
    def reset(self) -> None:
        self.settings = self.initial

    def double_click(self) -> None:
        self.reset()

    def key(self, name: str) -> str | None:
        """Apply key ``name``; returns the action, or None for keys that are not bound. ``screenshot``,
        ``help`` and ``quit`` change no settings: the window carries them out."""
        binding = KEY_BINDINGS.get(name.lower())
        if binding is None:
            return None
        action = binding[0]
        s = self.settings
        if action == "cycle_mode":
            self.settings = s.replace(mode=MODES[(MODES.index(s.mode) + 1) % len(MODES)])
        elif action == "cycle_wireframe":
            self.settings = s.replace(wireframe=WIREFRAME[(WIREFRAME.index(s.wireframe) + 1) % len(WIREFRAME)])
        elif action == "toggle_normals":
            self.settings = s.replace(shading=SHADING[(SHADING.index(s.shading) + 1) % len(SHADING)])
        elif action.startswith("camera_"):
            self.camera_preset(action.split("_", 1)[1])
        elif action == "reset":
            self.reset()
        return action
