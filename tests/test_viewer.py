"""The viewer in a real window under Xvfb (installed by .ci/run): its pixels are impasto render's, its
events reach the navigation, grids are rebuilt off the GUI thread, bad files never crash it.

Each window runs in its own process: a glfw window's GL context must not share a process with the
EGL context the other tests use."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HELPER = Path(__file__).parent / "helpers" / "viewer_script.py"


@pytest.fixture(scope="module")
def display():
    """A DISPLAY for the windows: the one given, or an Xvfb started here (failing in CI if there is none)."""
    if not os.environ.get("CI"):
        pytest.importorskip("moderngl_window", reason="the viewer's optional dependencies are not installed")
    from helpers.virtual_display import NoDisplayError, virtual_display

    try:
        with virtual_display("1280x1024x24") as number:
            yield number
    except NoDisplayError as exc:
        if os.environ.get("CI"):
            pytest.fail(f"{exc} (.ci/run installs xvfb)")
        pytest.skip(str(exc))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    rng = np.random.default_rng(1)
    d = tmp_path_factory.mktemp("painted")
    Image.fromarray(rng.integers(0, 255, (40, 60, 3), dtype=np.uint8)).save(d / "painting.png")
    yy, xx = np.mgrid[0:40, 0:60]
    h = (0.5 + 0.5 * np.sin(xx / 4.0) * np.cos(yy / 5.0)) * 65535
    Image.fromarray(h.astype(np.uint16)).save(d / "height.png")
    return d


def run(args, display, **kw):
    env = dict(os.environ, DISPLAY=display)
    return subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True, timeout=300, **kw)


def test_screenshot_and_saved_settings_reproduce_with_impasto_render(display, folder, tmp_path):
    shot, saved = tmp_path / "shot.png", tmp_path / "seen.toml"
    p = run(["-m", "impasto.cli", "view", str(folder), "--frames", "3", "--window", "900x300", "--screenshot", str(shot),
             "--save-settings", str(saved), "--light-elevation", "20", "--mode", "both", "--samples", "1"], display)
    assert p.returncode == 0, p.stderr
    assert "frames" in p.stderr and str(shot) in p.stdout
    out = tmp_path / "render.png"
    # the saved view holds its size and grid: render --settings alone draws the same picture
    import tomllib

    seen = tomllib.loads(saved.read_text())
    assert seen["size"][1] == 300 and 900 - 400 < seen["size"][0] < 900 - 330 and seen["grid"] >= 1  # beside the panel
    p = run(["-m", "impasto.cli", "render", str(folder), "--settings", str(saved), "-o", str(out)], display)
    assert p.returncode == 0, p.stderr
    a, b = np.asarray(Image.open(shot)), np.asarray(Image.open(out))
    assert a.shape == (300, seen["size"][0], 3) and np.array_equal(a, b)
    assert a.std() > 5  # a painting, not an empty frame


def test_window_events_grid_rebuild_and_bad_mesh(display, folder):
    p = run([str(HELPER), str(folder)], display)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["screen_equals_render"] and out["screen_size"] == [200, 320, 3]
    assert out["azimuth_after_drag"] == pytest.approx(-90 - 25 * 0.4)
    assert out["light_after_drag"][1] == pytest.approx(50 - 30 * 0.4)
    assert out["azimuth_kept_after_right_click"] == pytest.approx(-90 - 25 * 0.4)
    assert out["pan_after_middle_drag"][0] < 0 and out["pan_after_middle_drag"][1] == 0  # the view follows the mouse
    assert out["distance_after_scroll"] == pytest.approx(out["distance_before_scroll"] * 0.9 ** 2)  # two wheel steps in
    assert out["mode_after_m"] == "texture" and out["wireframe_after_w"] == "overlay" and out["drawn_after_input"] == "texture"
    assert out["grid_on_screen_while_dragging"] == 64 and out["drawn_grid_while_dragging"] == 200
    assert out["grid_on_screen_after_release"] == 200 and out["size_on_screen_after_release"] == [320, 200]
    assert out["size_on_screen_while_dragging"] == [160, 100] and out["drag_frame_fills_window"]
    assert out["drag_frame_close_to_full"] < 25  # the half-resolution preview, scaled up, shows the same view
    assert out["reset_by_double_click"]
    assert out["first_frame_grid"] == 32 and out["grid_eventually"] == 700  # the old mesh kept drawing meanwhile
    assert "nor an existing file" in out["bad_mesh_message"] and out["mesh_after_bad_file"] == "plane"
    assert out["gl_error"] == "GL_NO_ERROR"
    assert out["record_frames"] == 4 and out["record_size"] == out["record_drawn_size"]  # 0.5 s at 8 fps
    assert out["web_page_view"] == out["viewer_view"]  # the page opens on the view on screen


def test_the_scene_is_drawn_beside_the_settings_panel(display, folder):
    p = run([str(HELPER), str(folder), "panel"], display)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert 330 < out["panel_scene_x"] < 400 and out["panel_scene_size"] == [900 - out["panel_scene_x"], 300]
    assert out["panel_scene_vs_render"] <= 1  # beside the panel: the same pixels as the screenshot of that view


def test_bad_files_exit_with_a_message_and_no_window(display, tmp_path):
    (tmp_path / "p.png").write_text("not a picture")
    for args, message in (([str(tmp_path / "missing")], "does not exist"),
                          ([str(tmp_path / "p.png"), str(tmp_path / "p.png")], "is not an image"),
                          ([str(tmp_path)], "is not an impasto painting folder")):
        p = run(["-m", "impasto.cli", "view", *args, "--frames", "1"], display)
        assert p.returncode == 1 and message in p.stderr and "Traceback" not in p.stderr, p.stderr


def test_the_stroke_slider_shows_the_painting_after_its_first_strokes(display, tmp_path):
    from helpers.references import shapes

    import impasto
    from impasto.folder import write_painting_folder

    write_painting_folder(impasto.paint(shapes(60, 40), seed=1), tmp_path)
    p = run([str(HELPER), str(tmp_path), "strokes"], display)
    assert p.returncode == 0, p.stderr
    seen = json.loads(p.stdout.strip().splitlines()[-1])
    n = seen.pop("count")
    # the slider before strokes.json is read, three counts, the record button's paint film (strokes.json
    # read once for both)
    assert len(seen) == 8 and all(seen.values()), seen
    assert n > 30
