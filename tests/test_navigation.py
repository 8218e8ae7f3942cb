"""Viewer input without a window: orbit, zoom, light drag, reset and key bindings change the settings
as documented, and every change is a valid RenderSettings the renderer can draw."""

import math

import pytest

from impasto.navigation import (
    ELEVATION_RANGE,
    KEY_BINDINGS,
    LIGHT_ELEVATION_RANGE,
    ORBIT_DEG_PER_PX,
    ZOOM_RANGE,
    ZOOM_STEP,
    Navigator,
    help_text,
    plane_frame,
)
from impasto.scene import MODES, WIREFRAME, Camera, Light, RenderSettings


def test_orbit_turns_by_the_drag_and_clamps():
    nav = Navigator(RenderSettings(camera=Camera("oblique")))
    nav.orbit(50, 0)  # drag right: the painting turns right, the camera's azimuth decreases
    cam = nav.settings.camera
    assert cam.preset == "oblique" and cam.azimuth == pytest.approx(-90 - 50 * ORBIT_DEG_PER_PX)
    assert cam.elevation == pytest.approx(45)
    nav.orbit(0, 25)  # drag down: lower
    assert nav.settings.camera.elevation == pytest.approx(45 - 25 * ORBIT_DEG_PER_PX)
    nav.orbit(0, 10_000)
    assert nav.settings.camera.elevation == ELEVATION_RANGE[0]
    nav.orbit(0, -10_000)
    assert nav.settings.camera.elevation == ELEVATION_RANGE[1]
    before = nav.settings.camera.azimuth
    nav.orbit(-360 / ORBIT_DEG_PER_PX, 0)  # a full turn: the same azimuth, kept in [-180, 180)
    assert nav.settings.camera.azimuth == pytest.approx(before)
    assert before == pytest.approx(-110)
    nav.orbit(-300 / ORBIT_DEG_PER_PX, 0)  # -110 + 300 = 190 wraps to -170
    assert nav.settings.camera.azimuth == pytest.approx(-170)


def test_orbit_from_top_leaves_the_orthographic_view_where_it_was():
    nav = Navigator(RenderSettings())  # top
    nav.orbit(0, 10)
    cam = nav.settings.camera
    assert cam.preset == "oblique" and cam.resolved().orthographic is False
    assert cam.azimuth == pytest.approx(-90) and cam.elevation == pytest.approx(90 - 10 * ORBIT_DEG_PER_PX)


def test_zoom_is_relative_and_bounded():
    nav = Navigator(RenderSettings(camera=Camera("oblique")))
    framed = nav.frame(nav.settings).framed_distance
    assert framed > 1  # the oblique preset frames the square plane from a few units away
    nav.zoom(1)
    assert nav.settings.camera.distance == pytest.approx(framed * ZOOM_STEP)
    nav.zoom(-2)
    assert nav.settings.camera.distance == pytest.approx(framed * ZOOM_STEP ** -1)
    nav.zoom(1000)
    assert nav.settings.camera.distance == pytest.approx(framed / ZOOM_RANGE[1])
    nav.zoom(-1000)
    assert nav.settings.camera.distance == pytest.approx(framed / ZOOM_RANGE[0])
    assert nav.settings.camera.preset == "oblique" and nav.settings.camera.elevation is None  # the angles untouched
    top = Navigator(RenderSettings())
    top.zoom(1)
    assert top.settings.camera.zoom == pytest.approx(1 / ZOOM_STEP) and top.settings.camera.distance is None
    top.zoom(1000)
    assert top.settings.camera.zoom == pytest.approx(ZOOM_RANGE[1])
    top.zoom(-1000)
    assert top.settings.camera.zoom == pytest.approx(ZOOM_RANGE[0])


def _pixels(view, size, points):
    """Output pixel (x right, y down) of object-space ``points`` (N, 3) under ``view`` at ``size``."""
    import numpy as np

    clip = (view.view_proj @ np.c_[points, np.ones(len(points))].T).T
    ndc = clip[:, :2] / clip[:, 3:4]
    return np.c_[(ndc[:, 0] + 1) / 2 * size[0], (1 - ndc[:, 1]) / 2 * size[1]]


@pytest.mark.parametrize("aspect", [3.0, 1 / 3, 1.0])
@pytest.mark.parametrize("preset", ["top", "oblique"])
def test_a_wheel_step_enlarges_by_the_step_and_a_drag_moves_by_the_drag(preset, aspect):
    import numpy as np

    size = (300, 300)
    nav = Navigator(RenderSettings(camera=Camera(preset)), frame=plane_frame(aspect, size))
    centre = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])  # the centre and two points by it

    def seen():
        return _pixels(nav.frame(nav.settings), size, centre)

    before = seen()
    nav.zoom(1)
    after = seen()
    # no jump: the centre stays where framing put it (the perspective view's moved about 40 px in a
    # 720 px window on the first step)
    assert np.abs(after[0] - before[0]).max() < 1e-6
    grow = np.linalg.norm(after[1:] - after[0], axis=1) / np.linalg.norm(before[1:] - before[0], axis=1)
    assert grow == pytest.approx(1 / ZOOM_STEP, rel=1e-3 if preset == "top" else 2e-2)
    nav.pan(12, -7)  # 12 px right, 7 px up: what lies at the centre follows the mouse
    moved = seen()
    assert moved[0] - after[0] == pytest.approx([12.0, -7.0], abs=1e-6 if preset == "top" else 0.05)


def test_top_view_zoom_and_pan_in_pixels(gl):
    """A wide painting in a square view: one wheel step up enlarges it by the step, and a drag of 12 px
    moves it 12 px (both were wrong: the zoom shrank it to a fifth, the pan moved it 4 px)."""
    import numpy as np
    from helpers.references import srgb_decode

    from impasto import render

    painting = np.zeros((20, 60, 3), np.uint8)
    painting[:, 28:32] = 255  # a white stripe 4 px wide
    height = np.zeros((20, 60))
    size = (120, 120)
    from impasto.scene import Material

    lit = dict(material=Material(ambient=0, specular=(0, 0, 0)), light=Light.directional((0, 0, 1)))  # the decal as it is
    nav = Navigator(RenderSettings(samples=1, mode="texture", size=size, background=(0.0, 0.0, 0.0), **lit),
                    frame=plane_frame(3.0, size))

    def stripe():
        """The stripe's centre and width (its linear light summed along the middle row, in pixels) and the
        painting's height in rows (down the stripe's centre)."""
        img = render(painting, height, settings=nav.settings).astype(float)
        row = srgb_decode(img[60, :, 0] / 255.0)  # linear light: filtering sums in it
        centre = (row * np.arange(120)).sum() / row.sum() + 0.5
        rows = np.nonzero(img[:, int(centre), 0] > 0)[0]
        return centre, row.sum(), rows.max() + 1 - rows.min()

    centre, width, tall = stripe()
    assert (centre, width, tall) == (pytest.approx(60, abs=0.01), pytest.approx(8, abs=0.01), 40)  # at 2x
    nav.zoom(1)
    centre2, width2, tall2 = stripe()
    assert width2 == pytest.approx(8 / ZOOM_STEP, abs=0.05) and tall2 == pytest.approx(40 / ZOOM_STEP, abs=1)
    assert centre2 == pytest.approx(60, abs=0.01)
    nav.pan(12, 0)
    centre3, width3, _ = stripe()
    assert centre3 - centre2 == pytest.approx(12, abs=0.01) and width3 == pytest.approx(width2, abs=0.01)


def test_light_drag_moves_the_raking_light():
    nav = Navigator(RenderSettings(light=Light.raking(135, 50)))
    assert nav.light_angles() == pytest.approx((135, 50))
    nav.move_light(20, 30)
    az, el = nav.light_angles()
    assert az == pytest.approx(135 - 20 * ORBIT_DEG_PER_PX) and el == pytest.approx(50 - 30 * ORBIT_DEG_PER_PX)
    nav.move_light(0, 10_000)
    assert nav.light_angles()[1] == pytest.approx(LIGHT_ELEVATION_RANGE[0])
    x, y, z = nav.settings.light.direction
    assert math.isclose(x * x + y * y + z * z, 1.0) and nav.settings.light.kind == "directional"
    point = Navigator(RenderSettings(light=Light.point((0, 0, 2))))
    assert point.light_angles()[1] == pytest.approx(90)
    point.move_light(0, 100)
    assert point.settings.light.kind == "directional" and point.light_angles()[1] == pytest.approx(90 - 40)


def test_keys_cycle_and_reset_restores_everything():
    start = RenderSettings(camera=Camera("oblique"))
    nav = Navigator(start)
    seen = []
    for _ in MODES:
        assert nav.key("m") == "cycle_mode"
        seen.append(nav.settings.mode)
    k = MODES.index(start.mode)
    assert seen == [MODES[(k + i + 1) % len(MODES)] for i in range(len(MODES))]
    assert [nav.key("w") and nav.settings.wireframe for _ in WIREFRAME] == list(WIREFRAME[1:]) + [WIREFRAME[0]]
    nav.key("n")
    assert nav.settings.shading == "normals"
    nav.key("3")
    assert nav.settings.camera == Camera("grazing")
    for key in ("s", "h", "escape"):
        before = nav.settings
        assert nav.key(key) in ("screenshot", "help", "quit") and nav.settings == before
    assert nav.key("q") is None and nav.key("f13") is None
    nav.orbit(40, 40)
    nav.move_light(10, 10)
    nav.double_click()
    assert nav.settings == start
    nav.key("2")
    nav.key("r")
    assert nav.settings == start


def test_help_lists_every_binding():
    text = help_text()
    for key, (_, what) in KEY_BINDINGS.items():
        assert key in text and what in text
    assert "double click" in text and "wheel" in text


def test_navigated_views_render(gl):
    import numpy as np

    from impasto import render

    painting = np.full((32, 48, 3), 200, np.uint8)
    height = np.zeros((32, 48))
    nav = Navigator(RenderSettings(camera=Camera("oblique"), size=(96, 64), samples=1,
                                   background=(0.0, 0.0, 0.0)), frame=plane_frame(1.5, (96, 64)))
    before = render(painting, height, settings=nav.settings)
    nav.orbit(60, -20)
    nav.zoom(2)
    nav.move_light(30, 40)
    after = render(painting, height, settings=nav.settings)
    covered = lambda img: (img.max(axis=2) > 0).mean()
    assert not np.array_equal(before, after)
    assert covered(after) > covered(before)  # zoomed in and higher: the painting fills more of the frame


def test_pan_moves_the_painting_with_the_mouse(gl):
    import numpy as np

    from impasto import render

    painting = np.zeros((40, 60, 3), np.uint8)
    painting[:, 20:22] = 255  # a white stripe at columns 20-21
    height = np.zeros((40, 60))
    nav = Navigator(RenderSettings(samples=1, mode="texture", background=(0.0, 0.0, 0.0)),  # top: pixel-exact
                    frame=plane_frame(1.5, (60, 40)))
    nav.pan(12, 0)  # drag 12 px right in a 40 px tall view: the painting follows
    assert nav.settings.camera.pan == pytest.approx((-12 / 40, 0.0))
    img = render(painting, height, settings=nav.settings)
    cols = np.nonzero(img[20, :, 0] > 128)[0]
    assert cols.tolist() == [32, 33]
    nav.pan(0, 8)  # and down
    img = render(painting, height, settings=nav.settings)
    rows = np.nonzero(img[:, 33, 0] > 128)[0]
    assert rows.min() == 8 and nav.settings.camera.pan[1] == pytest.approx(8 / 40)
    nav.orbit(10, 0)
    assert nav.settings.camera.pan == pytest.approx((-12 / 40, 8 / 40))  # orbiting keeps the pan
