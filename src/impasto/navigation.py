"""Camera and light under the user's hands, without a window: what a viewer's mouse and keys do to the
:class:`~impasto.scene.RenderSettings` (issue 4's input handling, unit-tested on its own).

Conventions: ``dx`` to the right and ``dy`` down, in screen pixels (as windows report them). Dragging
right turns the painting to the right (the camera's azimuth decreases), dragging down tilts the camera
down towards the painting's plane; scrolling up zooms in; panning moves the painting with the mouse. With the light modifier the same drags move
the light: right turns its azimuth clockwise as seen from the front, down lowers it (a more raking light).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .scene import MODES, SHADING, WIREFRAME, Camera, Light, RenderSettings

__all__ = ["Navigator", "KEY_BINDINGS", "help_text", "ORBIT_DEG_PER_PX", "ZOOM_STEP"]

#: Degrees of orbit per pixel of drag.
ORBIT_DEG_PER_PX = 0.4
#: Distance factor per scroll step (up = in).
ZOOM_STEP = 0.9
#: The elevation range of the orbiting camera: never under the painting, never exactly overhead.
ELEVATION_RANGE = (2.0, 89.5)
#: The elevation range of a dragged light (degrees above the painting).
LIGHT_ELEVATION_RANGE = (1.0, 90.0)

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


def _angles(direction) -> tuple[float, float]:
    x, y, z = direction
    return math.degrees(math.atan2(y, x)), math.degrees(math.asin(max(-1.0, min(1.0, z))))


@dataclass
class Navigator:
    """Turns input events into new settings; ``settings`` is always the current view.

    ``default_distance`` is the camera distance the presets frame the painting at (the viewer reads it
    from :func:`impasto.camera.frame_camera`); zoom works relative to it, from 1/5 to 10 times.
    """

    settings: RenderSettings
    default_distance: float = 2.5

    def __post_init__(self):
        self.initial = self.settings

    # ------------------------------------------------------------------ camera
    def _camera_angles(self) -> tuple[float, float, float]:
        r = self.settings.camera.resolved()
        distance = r["distance"] if r["distance"] is not None else self.default_distance
        return r["azimuth"], r["elevation"], distance

    def _set_camera(self, azimuth: float, elevation: float, distance: float | None) -> None:
        cam = self.settings.camera
        preset = "oblique" if cam.preset == "top" else cam.preset  # orbiting leaves the orthographic top view
        lo, hi = ELEVATION_RANGE
        self.settings = self.settings.replace(camera=Camera(
            preset, azimuth=(azimuth + 180.0) % 360.0 - 180.0, elevation=min(hi, max(lo, elevation)),
            distance=distance, fov=cam.fov, pan=cam.pan))

    def orbit(self, dx: float, dy: float) -> None:
        az, el, _ = self._camera_angles()
        self._set_camera(az - ORBIT_DEG_PER_PX * dx, el - ORBIT_DEG_PER_PX * dy, self.settings.camera.distance)

    def zoom(self, steps: float) -> None:
        """``steps`` > 0 zooms in (the wheel turned up)."""
        az, el, distance = self._camera_angles()
        d = distance * ZOOM_STEP ** steps
        d = min(10.0 * self.default_distance, max(0.2 * self.default_distance, d))
        cam = self.settings.camera
        self.settings = self.settings.replace(camera=Camera(cam.preset, azimuth=cam.azimuth, elevation=cam.elevation,
                                                            distance=d, fov=cam.fov, pan=cam.pan))

    def pan(self, dx: float, dy: float, view_height_px: float) -> None:
        """Move the view with the drag: the painting follows the mouse (``view_height_px``: the window's height)."""
        cam = self.settings.camera
        r = cam.resolved()
        if r["orthographic"]:
            visible = r["distance"] if r["distance"] is not None else 1.0  # the top view frames the 1-unit painting
        else:
            distance = r["distance"] if r["distance"] is not None else self.default_distance
            visible = 2.0 * distance * math.tan(math.radians(r["fov"]) / 2.0)
        k = visible / max(1.0, float(view_height_px))
        px, py = r["pan"]
        self.settings = self.settings.replace(camera=Camera(cam.preset, azimuth=cam.azimuth, elevation=cam.elevation,
                                                            distance=cam.distance, fov=cam.fov,
                                                            pan=(px - k * dx, py + k * dy)))

    def camera_preset(self, preset: str) -> None:
        self.settings = self.settings.replace(camera=Camera(preset))

    # ------------------------------------------------------------------ light
    def light_angles(self) -> tuple[float, float]:
        """The light's azimuth and elevation in degrees (a point light: seen from the painting's centre)."""
        light = self.settings.light
        if light.kind == "point":
            px, py, pz = light.position
            n = math.sqrt(px * px + py * py + pz * pz) or 1.0
            return _angles((px / n, py / n, pz / n))
        return _angles(light.direction)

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
