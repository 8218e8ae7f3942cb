"""Drives the viewer through its window events in a process of its own (a glfw window's GL context
must not share a process with the tests' EGL context). Prints one JSON object of what it saw.

    python viewer_script.py PAINTING_DIR [panel]
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image

from impasto.folder import resolve_inputs
from impasto.render import render
from impasto.scene import Camera, RenderSettings
from impasto.viewer import Viewer

inputs = resolve_inputs(sys.argv[1])
start = RenderSettings(camera=Camera("oblique"), height_scale=0.02, samples=1, grid=32)
out = {}
if sys.argv[2:] == ["strokes"]:
    # the stroke slider: the painting after its first n strokes, forward and back, is the replay's
    import impasto.painter.replay as replay_module
    from impasto.painter.replay import Replay, read_record

    record = read_record(sys.argv[1])
    reads = []  # the viewer's reads of strokes.json: one, shared by the slider and the record button
    replay_module.read_record = lambda folder: reads.append(folder) or read_record(folder)
    v = Viewer(inputs.painting, inputs.height, start, size=(320, 200), panel=False, strokes=sys.argv[1])
    out["slider_before_reading"] = v.stroke_total == record.stroke_count and v._record is None
    for n in (record.stroke_count // 3, record.stroke_count // 2, 10):
        v.show_strokes(n)
        v.frame()
        with Replay(record) as r:
            r.advance(n)
            painting, height = r.surface()
        ref = render(painting, height, settings=v.drawn)
        out[f"strokes_{n}"] = bool(np.array_equal(v.read_screen(), ref))
    # the record button's paint film: the strokes laid down again (0.5 s at 8 fps, the finished painting
    # held 2 s), and the view as it was once it is written (the slider's 10 strokes)
    shown = v.read_screen()
    out["paint_motion_offered"] = v.film_motions()[-1] == "paint"
    film = v.record("paint", path=Path(sys.argv[1]) / "paint.gif", seconds=0.5, fps=8)
    with Image.open(film) as im:
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
    out["paint_film"] = len(durations) == 4 and sum(durations) == 2500
    out["strokes_read_once"] = len(reads) == 1
    v.frame()
    out["view_restored"] = bool(np.array_equal(v.read_screen(), shown))
    out["count"] = record.stroke_count
    v.pool.shutdown()
    v._replay.release()
    v.renderer.release()
    v.wnd.destroy()
    print(json.dumps(out))
    sys.exit(0)
if sys.argv[2:] == ["panel"]:
    # with the settings panel shown, the scene is drawn beside it, none of it under the panel
    v = Viewer(inputs.painting, inputs.height, start, size=(900, 300), panel=True)
    for _ in range(3):
        v.frame()
    screen = v.read_screen()
    x0 = v._scene_x()
    ref = v.renderer.render(v.drawn)  # what a screenshot writes (test_viewer checks that against impasto render)
    out["panel_scene_x"] = x0
    out["panel_scene_size"] = list(v._render_size())
    out["panel_scene_vs_render"] = int(np.abs(screen[:, x0:].astype(int) - ref).max())
    v.pool.shutdown()
    v.renderer.release()
    v.wnd.destroy()
    print(json.dumps(out))
    sys.exit(0)
v = Viewer(inputs.painting, inputs.height, start, size=(320, 200), panel=False)
out = {}
keys, mouse = v.wnd.keys, v.wnd.mouse

v.frame()
screen = v.read_screen()
ref = render(inputs.painting, inputs.height, settings=v.drawn)
out["screen_equals_render"] = bool(np.array_equal(screen, ref))
out["screen_size"] = list(screen.shape)

# left drag orbits, right drag moves the light, the wheel zooms, through the window's own callbacks
v.wnd.mouse_press_event_func(160, 100, mouse.left)
v.wnd.mouse_drag_event_func(185, 100, 25, 0)
v.wnd.mouse_release_event_func(185, 100, mouse.left)
out["azimuth_after_drag"] = v.nav.settings.camera.azimuth
v.wnd.mouse_press_event_func(160, 100, mouse.right)
v.wnd.mouse_drag_event_func(160, 130, 0, 30)
v.wnd.mouse_release_event_func(160, 130, mouse.right)
out["light_after_drag"] = list(v.nav.light_angles())
out["azimuth_kept_after_right_click"] = v.nav.settings.camera.azimuth  # a left then a right click is no double click
v.wnd.mouse_press_event_func(160, 100, mouse.middle)
v.wnd.mouse_drag_event_func(170, 100, 10, 0)
v.wnd.mouse_release_event_func(170, 100, mouse.middle)
out["pan_after_middle_drag"] = list(v.nav.settings.camera.pan)
out["distance_before_scroll"] = v.nav.settings.camera.distance or v.nav.frame(v.nav.settings).framed_distance
v.wnd.mouse_scroll_event_func(0, 2)
out["distance_after_scroll"] = v.nav.settings.camera.distance
v.wnd.key_event_func(keys.M, keys.ACTION_PRESS, v.wnd.modifiers)
out["mode_after_m"] = v.nav.settings.mode
v.wnd.key_event_func(keys.W, keys.ACTION_PRESS, v.wnd.modifiers)
out["wireframe_after_w"] = v.nav.settings.wireframe
v.frame()
out["drawn_after_input"] = v.drawn.mode
# while a button is held the view is drawn at the drag grid; released, at the full one (start has grid 32: use 200)
v.nav.reset()  # no wireframe, the first view
v.nav.settings = v.nav.settings.replace(grid=200)
t0 = time.perf_counter()
while v.drawn.grid != 200 and time.perf_counter() - t0 < 60:
    v.frame()
v.wnd.mouse_press_event_func(10, 10, mouse.left)
v.frame()
out["grid_on_screen_while_dragging"] = v.shown.grid
out["size_on_screen_while_dragging"] = list(v.shown.size)
out["drawn_grid_while_dragging"] = v.drawn.grid
drag_screen = v.read_screen()
out["drag_frame_fills_window"] = bool((drag_screen.max(axis=2) > 40).mean() > 0.2 and drag_screen.shape == screen.shape)
full = render(inputs.painting, inputs.height, settings=v.drawn)
out["drag_frame_close_to_full"] = float(np.abs(drag_screen.astype(int) - full.astype(int)).mean())
v.wnd.mouse_release_event_func(10, 10, mouse.left)
v.frame()
out["grid_on_screen_after_release"] = v.shown.grid
out["size_on_screen_after_release"] = list(v.shown.size)
v.nav.reset()
v.frame()
time.sleep(0.5)  # the next two presses must not make a double click with this one
# double click resets
v.wnd.mouse_press_event_func(100, 50, mouse.left)
v.wnd.mouse_release_event_func(100, 50, mouse.left)
v.wnd.mouse_press_event_func(100, 50, mouse.left)
v.wnd.mouse_release_event_func(100, 50, mouse.left)
out["reset_by_double_click"] = v.nav.settings == start

# a new grid is built off the GUI thread: frames go on with the old mesh until it is ready
v.nav.settings = v.nav.settings.replace(grid=700)
v.frame()
out["first_frame_grid"] = v.drawn.grid
t0 = time.perf_counter()
while v.drawn.grid != 700 and time.perf_counter() - t0 < 60:
    v.frame()
out["grid_eventually"] = v.drawn.grid

# the record button's film: the frames of impasto animate from the view on screen
import pathlib  # noqa: E402
import tempfile  # noqa: E402

from PIL import Image  # noqa: E402

rec = pathlib.Path(tempfile.mkdtemp()) / "rec.gif"
v.record("light", path=rec, seconds=0.5, fps=8)
with Image.open(rec) as im:
    out["record_frames"], out["record_size"] = im.n_frames, list(im.size)
out["record_drawn_size"] = list(v.drawn.size)
v.frame()

# the web page button's page: it opens on the view on screen
page = v.web_page(pathlib.Path(tempfile.mkdtemp()) / "view.html")
html = page.read_text()
data = json.loads(html.split('id="impasto-data">', 1)[1].split("</script>", 1)[0].replace("<\\/", "</"))
seen = v.view_settings()
out["web_page_view"] = [data["settings"]["mode"], data["settings"]["camera"], data["settings"]["height_scale"]]
out["viewer_view"] = [seen.mode, {k: v for k, v in vars(seen.camera).items() if v is not None}, seen.height_scale]

# a bad mesh file: the message is shown, the old mesh stays
v.nav.settings = v.nav.settings.replace(mesh="/no/such/mesh.obj")
for _ in range(50):
    v.frame()
    if v.pending is None and v.message and "building" not in v.message:
        break
out["bad_mesh_message"] = v.message
out["mesh_after_bad_file"] = v.drawn.mesh
out["gl_error"] = v.ctx.error
v.pool.shutdown()
v.renderer.release()
v.wnd.destroy()

print(json.dumps(out))
