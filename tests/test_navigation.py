"""Viewer input without a window: orbit, zoom, light drag, reset and key bindings change the settings
as documented, and every change is a valid RenderSettings the renderer can draw."""

import math

import pytest

from impasto.navigation import (ELEVATION_RANGE, KEY_BINDINGS, LIGHT_ELEVATION_RANGE, ORBIT_DEG_PER_PX, ZOOM_STEP,
                                Navigator, help_text)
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
    assert cam.preset == "oblique" and cam.resolved()["orthographic"] is False
    assert cam.azimuth == pytest.approx(-90) and cam.elevation == pytest.approx(90 - 10 * ORBIT_DEG_PER_PX)


def test_zoom_is_relative_and_bounded():
    nav = Navigator(RenderSettings(camera=Camera("oblique")), default_distance=3.0)
    nav.zoom(1)
    assert nav.settings.camera.distance == pytest.approx(3.0 * ZOOM_STEP)
    nav.zoom(-2)
    assert nav.settings.camera.distance == pytest.approx(3.0 * ZOOM_STEP ** -1)
    nav.zoom(1000)
    assert nav.settings.camera.distance == pytest.approx(0.6)
    nav.zoom(-1000)
    assert nav.settings.camera.distance == pytest.approx(30.0)
    assert nav.settings.camera.preset == "oblique" and nav.settings.camera.elevation is None  # the angles untouched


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
                                   background=(0.0, 0.0, 0.0)))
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
    nav = Navigator(RenderSettings(samples=1, mode="texture", background=(0.0, 0.0, 0.0)))  # top: pixel-exact
    nav.pan(12, 0, view_height_px=40)  # drag 12 px right in a 40 px tall view: the painting follows
    assert nav.settings.camera.pan == pytest.approx((-12 / 40, 0.0))
    img = render(painting, height, settings=nav.settings)
    cols = np.nonzero(img[20, :, 0] > 128)[0]
    assert cols.tolist() == [32, 33]
    nav.pan(0, 8, view_height_px=40)  # and down
    img = render(painting, height, settings=nav.settings)
    rows = np.nonzero(img[:, 33, 0] > 128)[0]
    assert rows.min() == 8 and nav.settings.camera.pan[1] == pytest.approx(8 / 40)
    nav.orbit(10, 0)
    assert nav.settings.camera.pan == pytest.approx((-12 / 40, 8 / 40))  # orbiting keeps the pan
