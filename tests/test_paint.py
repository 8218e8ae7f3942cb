"""The painter against known answers: synthetic photos, hand-made strokes, and the paper's styles."""

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from helpers.references import shapes
from PIL import Image, ImageFilter

from impasto.cli import main
from impasto.errors import InputError
from impasto.folder import FOLDER_FILES
from impasto.io import read_height
from impasto.painter import STYLES, PaintParams, paint, style_params
from impasto.painter.brush import brush_textures
from impasto.painter.layers import CANVAS_COLOR
from impasto.painter.params import REFERENCE_SIDE
from impasto.painter.ribbons import ribbon_chunks
from impasto.painter.strokes import StrokeLayer, bspline_beziers, bspline_samples, jitter_colors, place_strokes, trace_strokes


def strokes_of(p):
    """The strokes of each batch of painting ``p``, in paint order."""
    return [b.strokes for b in p.batches]


def ramp(w=96, h=64, axis=1):
    """A grey ramp 20..230 along ``axis`` (1: x, left to right), uint8 (h, w, 3)."""
    t = np.linspace(20, 230, w if axis == 1 else h)
    g = np.broadcast_to(t[None, :] if axis == 1 else t[:, None], (h, w))
    return np.repeat(np.rint(g)[..., None], 3, axis=2).astype(np.uint8)


def paper_px(style):
    """The style's radii in pixels as the paper gives them (its relative radii on a 400-pixel side)."""
    return tuple(r * REFERENCE_SIDE / 100 for r in STYLES[style]["radii"])


def directions(result):
    """Unit chord directions of every stroke segment, (N, 2)."""
    out = []
    for b in strokes_of(result):
        for k in range(len(b)):
            p = b.points[k, : b.count[k]]
            if len(p) > 1:
                d = np.diff(p, axis=0)
                out.append(d / np.linalg.norm(d, axis=1, keepdims=True))
    return np.concatenate(out)


# ---------------------------------------------------------------- strokes in NumPy
def test_strokes_run_perpendicular_to_a_linear_gradient(gl):
    for axis, expect in ((1, (0.0, 1.0)), (0, (1.0, 0.0))):
        r = paint(ramp(axis=axis), radii=(6, 3), threshold=5)
        d = directions(r)
        assert len(d) > 50
        angle = np.degrees(np.arccos(np.clip(np.abs(d @ np.array(expect)), 0, 1)))
        assert angle.max() < 3.0, (axis, angle.max())


def test_curvature_zero_keeps_the_first_direction():
    # circles of luminance: the normal of the gradient goes round; f_c = 0 goes straight, f_c = 1 turns
    h = w = 64
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    lum = np.hypot(xx - 32, yy - 32)
    ref = np.repeat(lum[..., None], 3, axis=2)
    gx, gy = np.gradient(lum, axis=1), np.gradient(lum, axis=0)
    tangent = np.stack([-gy, gx], axis=2) / np.maximum(np.hypot(gx, gy), 1e-6)[..., None]
    starts = np.array([[48.5, 32.5]], np.float32)
    col = np.zeros((1, 3), np.float32)
    turn = {}
    for fc in (0.0, 1.0):
        s = trace_strokes(starts, col, 4.0, ref, None, tangent, curvature=fc, min_length=6, max_length=6)
        assert s.count[0] == 7
        d = np.diff(s.points[0], axis=0)
        a = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        turn[fc] = abs(np.degrees(a[-1] - a[0]))
        assert np.allclose(np.linalg.norm(d, axis=1), 4.0, atol=1e-4)  # one radius per step
    assert turn[0.0] < 1e-3 and turn[1.0] > 60


def test_stroke_stops_where_the_canvas_already_matches():
    ref = np.full((40, 40, 3), 100, np.float32)
    down = np.zeros((40, 40, 2), np.float32)
    down[..., 1] = 1.0  # strokes run along y
    canvas = ref.copy()
    canvas[:20] = 0  # the top half is wrong on the canvas, the bottom half already right
    starts = np.array([[10.5, 2.5]], np.float32)
    color = np.array([[130, 100, 100]], np.float32)  # 30 away from the reference
    s = trace_strokes(starts, color, 4.0, ref, canvas, down, curvature=1, min_length=1, max_length=20)
    ys = s.points[0, : s.count[0], 1]
    assert np.allclose(np.diff(ys), 4.0)  # straight down, one radius a step
    assert ys[-1] == 22.5  # the first point in the right half is the last (the test runs before each step)
    # before min_length the canvas test does not stop a stroke
    s = trace_strokes(starts, color, 4.0, ref, canvas, down, curvature=1, min_length=8, max_length=20)
    assert s.count[0] == 9


def test_stroke_stops_before_the_colour_departs_even_on_the_bare_canvas():
    # a red field above a grey one: a stroke started in the red runs down and stops before the grey,
    # although the bare canvas never matches (the first layer's overshoot)
    ref = np.full((60, 20, 3), 128, np.float32)
    ref[:30] = (220, 30, 30)
    down = np.zeros((60, 20, 2), np.float32)
    down[..., 1] = 1.0
    starts = np.array([[10.5, 2.5]], np.float32)
    color = ref[2:3, 10]
    free = trace_strokes(starts, color, 4.0, ref, None, down, curvature=1, min_length=4, max_length=12)
    assert free.points[0, free.count[0] - 1, 1] > 50  # without the test it runs to the bottom
    s = trace_strokes(starts, color, 4.0, ref, None, down, curvature=1, min_length=4, max_length=12,
                      departure=79.0)
    ys = s.points[0, : s.count[0], 1]
    assert ys[-1] == 26.5 and s.count[0] == 7  # the last point in the red; the next (30.5) would be grey


def test_stroke_stops_before_turning_past_max_turn():
    # a field that turns a quarter circle: a stroke follows it up to the allowed turn and no further
    h = w = 80
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    ang = np.arctan2(yy + 0.5 - 0, xx + 0.5 - 0)  # circles round the top-left corner
    tangent = np.stack([-np.sin(ang), np.cos(ang)], axis=2).astype(np.float32)
    ref = np.zeros((h, w, 3), np.float32)
    starts = np.array([[60.5, 4.5]], np.float32)
    col = np.zeros((1, 3), np.float32)
    s = trace_strokes(starts, col, 3.0, ref, None, tangent, curvature=1, min_length=0, max_length=40, max_turn=45.0)
    d = np.diff(s.points[0, : s.count[0]], axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    turned = np.degrees(np.arccos(np.clip(d @ d[0], -1, 1)))
    assert 35 < turned.max() <= 45.0 + 1e-3 and s.count[0] < 41


def test_directions_are_calm_in_flat_areas_and_follow_forms():
    from impasto.painter.strokes import blurred, luminance_gradient, stroke_directions

    # a smooth ramp (gradient along x) with noise: the paper's gradient normal turns at random in the noise,
    # the smoothed field runs along y everywhere
    rng = np.random.default_rng(0)
    photo = np.clip(ramp(160, 120) + rng.normal(0, 6, (120, 160, 3)), 0, 255).astype(np.uint8)
    ref = blurred(photo, 4.0)
    gx, gy = luminance_gradient(ref)
    d = stroke_directions((gx, gy), 8.0)
    off = np.degrees(np.arccos(np.clip(np.abs(d[..., 1]), 0, 1)))
    assert np.median(off) < 2.0 and np.quantile(off, 0.95) < 8.0
    # no gradient at all: horizontal, everywhere
    flat = stroke_directions(luminance_gradient(np.full((30, 40, 3), 90, np.float32)), 4.0)
    assert np.allclose(flat, [1.0, 0.0])
    # a flat square inside a vertical stripe pattern takes the stripes' direction (along y)
    img = np.full((120, 120, 3), 100.0, np.float32)
    img[:, (np.arange(120) // 6) % 2 == 0] = 160.0
    img[40:80, 40:80] = 130.0
    d = stroke_directions(luminance_gradient(blurred(img, 2.0)), 4.0)
    assert np.median(np.abs(d[50:70, 50:70, 1])) > 0.95


def test_strokes_on_a_noisy_ramp_stay_straight(gl):
    rng = np.random.default_rng(1)
    photo = np.clip(ramp(160, 120) + rng.normal(0, 6, (120, 160, 3)), 0, 255).astype(np.uint8)
    r = paint(photo, radii=(6,), threshold=5)
    turns = []
    for b in strokes_of(r):
        for k in range(len(b)):
            p = b.points[k, : b.count[k]]
            if len(p) > 2:
                a = np.arctan2(*np.diff(p, axis=0).T[::-1])
                turns.append(np.degrees(np.abs((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)))
    turns = np.concatenate(turns)
    assert turns.size > 100 and np.median(turns) < 3.0 and np.quantile(turns, 0.9) < 10.0


def test_placement_picks_the_worst_pixel_of_cells_over_threshold():
    err = np.zeros((8, 12), np.float32)
    err[1, 2] = 400  # cell (0, 0) of 4 px: mean 25
    err[5, 9] = 2000  # cell (1, 2): mean 125
    rng = np.random.default_rng(0)
    starts = place_strokes(err, 4, 100.0, rng)
    assert starts.tolist() == [[9.5, 5.5]]
    assert place_strokes(err, 4, 10.0, rng).tolist() == [[2.5, 1.5], [9.5, 5.5]]


def test_bezier_form_is_the_same_curve_as_the_bspline():
    pts = np.array([[0, 0], [10, 0], [15, 8], [12, 20], [2, 25]], np.float32)
    layer = StrokeLayer(pts[None], np.array([5], np.int32), np.zeros((1, 3), np.float32), 2.0)
    samples, n = bspline_samples(layer, 4)
    bez = bspline_beziers(pts.astype(np.float64))
    t = np.array([0, 0.25, 0.5, 0.75])[:, None]
    curve = []
    for b0, b1, b2, b3 in bez:
        curve.append((1 - t) ** 3 * b0 + 3 * (1 - t) ** 2 * t * b1 + 3 * (1 - t) * t**2 * b2 + t**3 * b3)
    curve = np.concatenate(curve + [bez[-1, 3][None]])
    assert n[0] == len(curve)
    assert np.allclose(samples[0, : n[0]], curve, atol=1e-4)
    assert np.allclose(curve[0], pts[0]) and np.allclose(curve[-1], pts[-1])  # clamped ends


def test_jitter_is_additive_and_reaches_dark_colours():
    rng = np.random.default_rng(1)
    c = np.tile(np.array([[200.0, 100.0, 50.0]], np.float32), (2000, 1))
    assert jitter_colors(c, rng) is c
    v = jitter_colors(c, rng, value=0.5)
    delta = v.max(axis=1) - 200.0
    assert -64 < delta.min() < -60 and 53 <= delta.max() <= 55  # value +- 0.25 of full scale, clipped at 255
    # value jitter keeps hue and saturation where it does not clip
    hsv = lambda a: (a.max(1) - a.min(1)) / a.max(1)
    unclipped = v.max(axis=1) < 254
    assert np.allclose(hsv(v)[unclipped], hsv(c)[unclipped], atol=0.02)
    g = jitter_colors(c, rng, red=0.3)
    assert np.allclose(g[:, 1:], c[:, 1:], atol=0.5) and 161 < g[:, 0].min() < 163  # 200 - 0.15 x 255
    # a night sky: additive jitter moves a dark colour as far as a light one (multiplying would not)
    dark = np.tile(np.array([[10.0, 14.0, 40.0]], np.float32), (2000, 1))
    dv = jitter_colors(dark, np.random.default_rng(2), value=0.3)
    assert dv.max(axis=1).max() - 40 > 35
    dr = jitter_colors(dark, np.random.default_rng(3), red=0.3, green=0.3, blue=0.3)
    assert np.ptp(dr[:, 2]) > 60


# ---------------------------------------------------------------- the GPU canvas
def _canvas(gl, size=(64, 48), brush="round"):
    from impasto.gl.canvas import StrokeCanvas

    return StrokeCanvas(size, brush_textures(brush), background=(0, 0, 0), ctx=gl)


def _layer(points, radius, color=(255, 128, 0)):
    pts = np.asarray(points, np.float32)
    return StrokeLayer(pts[None], np.array([len(pts)], np.int32), np.asarray([color], np.float32), float(radius))


def test_straight_stroke_covers_a_capsule(gl):
    c = _canvas(gl)
    try:
        c.draw(_layer([[12, 24], [22, 24], [32, 24], [42, 24]], 6.0), ribbon_chunks, alpha=1.0, depth=np.array([0.5]), base=np.zeros(1),
               thickness=1.0, variant=np.zeros(1))
        rgba = c.read_color()
    finally:
        c.release()
    area = rgba[..., 3].sum()
    expect = 30 * 12 + np.pi * 36  # capsule: 30 px long, radius 6
    assert abs(area - expect) / expect < 0.02
    assert np.allclose(rgba[24, 14:40, :3], (1.0, 128 / 255, 0.0), atol=1e-6)
    assert rgba[24, 45, 3] > 0.99 and rgba[24, 49, 3] == 0.0  # round cap ends one radius past the end
    assert rgba[17, 27, 3] == 0.0 and rgba[19, 27, 3] > 0.99  # half-width 6 either side of y = 24


def test_hidden_stroke_leaves_no_relief_and_heights_do_not_add(gl):
    under = _layer([[20, 24], [30, 24], [40, 24]], 5.0)
    over = _layer([[14, 24], [30, 24], [48, 24]], 10.0, color=(0, 0, 255))
    results = []
    for layers in ((under, over), (over,)):
        c = _canvas(gl)
        try:
            for k, layer in enumerate(layers):
                c.draw(layer, ribbon_chunks, alpha=1.0, depth=np.array([1 - (k + 0.5) / 4]),
                       base=np.array([2.0 * k]), thickness=3.0 if layer is under else 1.0, variant=np.zeros(1))
            results.append((c.read_color(), c.read_height()))
        finally:
            c.release()
    (rgba_a, h_a), (rgba_b, _) = results
    inside = rgba_b[..., 3] > 0.999
    assert inside.sum() > 500
    # where the big stroke covers fully, the heights are its own: the hidden thick stroke left nothing
    h_over_alone = results[1][1]
    base_shift = 2.0  # the big stroke lay at base 2 when it came second
    assert np.allclose(h_a[inside], h_over_alone[inside] + base_shift, atol=1e-5)
    assert np.allclose(rgba_a[inside], rgba_b[inside], atol=1e-6)


def test_a_translucent_stroke_never_blends_over_itself(gl):
    # a stroke that doubles back over itself: with alpha 0.5 the overlap must stay at 0.5 coverage
    loop = [[10, 24], [30, 24], [50, 24], [30, 25], [10, 26]]
    c = _canvas(gl)
    try:
        c.draw(_layer(loop, 6.0), ribbon_chunks, alpha=0.5, depth=np.array([0.5]), base=np.zeros(1), thickness=1.0, variant=np.zeros(1))
        a = c.read_color()[..., 3]
    finally:
        c.release()
    assert a.max() <= 0.5 + 1e-6
    assert (a > 0.499).sum() > 400


def test_brush_textures_are_in_range_and_differ():
    for name in ("bristle", "round", "knife"):
        t = brush_textures(name)
        assert t.shape == (8, 256, 64, 2) and t.dtype == np.float32
        assert t.min() >= 0 and t.max() <= 1 and t[..., 1].max() == 1
        assert np.all(np.mean(t[..., 0], axis=(1, 2)) > 0.8)  # mostly opaque
    b = brush_textures("bristle")
    assert all(not np.allclose(b[i], b[j]) for i in range(8) for j in range(i))  # variants differ
    bristles = [np.sum(np.diff(np.sign(np.diff(b[k, 64, :, 1]))) < 0) for k in range(8)]
    assert len(set(bristles)) >= 3  # and not only by noise: each has its own bristle count
    across = b[0, 64, :, 1]
    assert np.sum(np.diff(np.sign(np.diff(across))) != 0) > 12  # bristle ridges across the stroke
    along = b[0, 40:200, 32, 1]
    assert along[0] > along[-1]  # thinning as the paint runs out
    # made, not downloaded: made again from scratch (not the cached copy) it is the same, bit for bit
    from impasto.painter import brush as brush_module

    brush_module._brush_textures.cache_clear()
    assert np.array_equal(brush_textures("bristle"), b)


# ---------------------------------------------------------------- the painter
@pytest.mark.parametrize("style", sorted(STYLES))
def test_first_layer_leaves_no_pixel_unpainted(gl, style):
    params = style_params(style)
    r = paint(shapes(), params=params.replace(radii=params.radii[:1]))
    assert r.coverage.min() >= 0.5 * params.alpha - 1e-6
    if params.alpha == 1:
        canvas = np.all(r.painting == np.array(CANVAS_COLOR, np.uint8), axis=2)
        assert not canvas.any()


def test_colour_error_falls_from_layer_to_layer(gl):
    # without colour jitter (jitter trades accuracy for style on purpose)
    for style in ("impressionist", "expressionist", "pointillist"):
        r = paint(shapes(), style=style, jitter_value=0.0, jitter_hue=0.0)
        errors = [s.error for s in r.stats]
        assert all(b < a for a, b in zip(errors, errors[1:])), (style, errors)


def test_styles_differ_as_the_paper_says(gl):
    photo = shapes(160, 100)
    # at the paper's radii in pixels (the presets' relative radii on a 400-pixel side): this photo is small
    imp = paint(photo, style="impressionist", radii=paper_px("impressionist"))
    exp = paint(photo, style="expressionist", radii=paper_px("expressionist"))
    poi = paint(photo, style="pointillist", radii=paper_px("pointillist"))
    mean_len = lambda r: np.mean(np.concatenate([b.count for b in strokes_of(r)]))
    assert mean_len(exp) > mean_len(imp) + 2
    assert all(np.all(b.count == 1) for b in strokes_of(poi))  # dots
    assert {b.radius for b in strokes_of(poi)} == {4.0, 2.0}
    wash = paint(photo, style="colorist-wash", radii=paper_px("colorist-wash"))
    assert wash.stats[-1].strokes < imp.stats[-1].strokes  # T 200 vs 100: fewer cells repainted in the last layer
    # a wash is translucent (alpha 0.5): the canvas shows through where an opaque style covers
    assert np.quantile(wash.coverage, 0.05) < 0.95 and imp.coverage.min() > 0.999


def test_heights_range_16_bit_and_relief_strength(gl, tmp_path, monkeypatch):
    r = paint(shapes(), seed=2)
    assert r.height.dtype == np.float32 and r.height.min() >= 0 and r.height.max() == 1.0
    assert 0 < r.height_scale < 0.2
    import impasto.gl
    import impasto.gl.context
    from impasto.folder import write_painting_folder

    def no_gl(*a, **k):
        raise AssertionError("the folder writer asked for an OpenGL context")

    monkeypatch.setattr(impasto.gl.context, "get_context", no_gl)
    monkeypatch.setattr(impasto.gl, "get_context", no_gl)
    written = write_painting_folder(r, tmp_path / "out", preview=None)  # no GL: the preview is the caller's
    monkeypatch.undo()
    assert [p.name for p in written] == [f for f in FOLDER_FILES if f != "preview.png"]
    with Image.open(tmp_path / "out" / "height.png") as img:
        assert img.mode.startswith("I;16") or img.mode == "I"
    h = read_height(tmp_path / "out" / "height.png")
    assert np.abs(h - r.height).max() <= 0.5 / 65535 + 1e-7
    assert len(np.unique(h)) > 1000
    flat = paint(shapes(), seed=2, relief=0.0, buildup=0.0)
    assert flat.height_scale == 0.0 and np.all(flat.height == 0)
    strong = paint(shapes(), seed=2, relief=1.0)
    assert np.isclose(strong.height_scale / r.height_scale, 2.0, rtol=0.02)  # relief scales thickness
    assert np.array_equal(strong.painting, r.painting)  # and leaves the colours alone


def test_same_seed_same_bits_other_seed_other_painting(gl):
    photo = shapes()
    a = paint(photo, style="expressionist", seed=5)
    b = paint(photo, style="expressionist", seed=5)
    c = paint(photo, style="expressionist", seed=6)
    assert np.array_equal(a.painting, b.painting) and np.array_equal(a.height, b.height)
    assert all(np.array_equal(x.points, y.points) for x, y in zip(strokes_of(a), strokes_of(b)))
    assert not np.array_equal(a.painting, c.painting)


def test_grey_and_rgba_photos_are_fine(gl):
    grey = shapes()[..., 0]
    assert paint(grey, radii=(4,)).painting.shape == grey.shape + (3,)
    rgba = np.dstack([shapes(), np.full(shapes().shape[:2], 128, np.uint8)])
    assert paint(rgba, radii=(4,)).painting.shape == rgba.shape[:2] + (3,)


def test_max_side_scales_big_photos_down_first(gl, tmp_path, capsys):
    photo = shapes(240, 160)
    r = paint(photo, radii=(4,), max_side=60)
    assert r.painting.shape == (40, 60, 3) and r.params.max_side == 60
    assert paint(photo, radii=(4,), max_side=1000).painting.shape == photo.shape  # smaller photos stay as they are
    Image.fromarray(photo).save(tmp_path / "big.png")
    assert main(["paint", str(tmp_path / "big.png"), "-o", str(tmp_path / "out"), "--max-side", "90", "--no-preview"]) == 0
    assert np.asarray(Image.open(tmp_path / "out" / "painting.png")).shape == (60, 90, 3)
    assert json.loads((tmp_path / "out" / "params.json").read_text())["params"]["max_side"] == 90


def test_bad_parameters_are_refused_by_name():
    with pytest.raises(InputError, match="min_length must not exceed max_length"):
        PaintParams(min_length=10, max_length=4)
    with pytest.raises(InputError, match="radius"):
        PaintParams(radii=(8, -2))
    with pytest.raises(InputError, match="alpha"):
        style_params("impressionist", alpha=0)
    with pytest.raises(InputError, match="style must be one of"):
        style_params("cubist")
    with pytest.raises(InputError, match="unknown paint parameter"):
        style_params("impressionist", radius=3)
    assert PaintParams(radii=(2, 8, 4, 8)).radii == (8.0, 4.0, 2.0)  # largest first, once each


# ---------------------------------------------------------------- the command line
def test_paint_command_writes_the_folder_and_reproduces(gl, tmp_path, capsys):
    photo = tmp_path / "photo.png"
    Image.fromarray(shapes()).save(photo)
    out = tmp_path / "painted"
    assert main(["paint", str(photo), "-o", str(out), "--style", "expressionist", "--seed", "4", "--relief", "0.8"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(FOLDER_FILES)
    params = json.loads((out / "params.json").read_text())
    assert params["params"]["style"] == "expressionist" and params["params"]["relief"] == 0.8 and params["params"]["seed"] == 4
    strokes = json.loads((out / "strokes.json").read_text())
    assert len(strokes["strokes"]) == params["strokes"] > 100
    assert [s["order"] for s in strokes["strokes"]] == list(range(params["strokes"]))
    first = strokes["strokes"][0]
    assert set(first) >= {"layer", "radius", "color", "opacity", "points", "order"} and first["opacity"] == 0.7
    svg = ET.parse(out / "strokes.svg").getroot()
    drawn = [e for e in svg.iter() if e.tag.endswith(("path", "circle"))]
    assert len(drawn) == params["strokes"]
    # repaint from params.json: the same bits
    again = tmp_path / "again"
    assert main(["paint", str(photo), "-o", str(again), "--params", str(out / "params.json")]) == 0
    for name in ("painting.png", "height.png", "strokes.json"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    # the renderer takes the folder, with the relief it was painted with
    assert main(["render", str(out), "-o", str(tmp_path / "r.png"), "--camera", "top", "--samples", "1"]) == 0
    preview = np.asarray(Image.open(out / "preview.png"))
    painting = np.asarray(Image.open(out / "painting.png"))
    assert preview.shape == painting.shape and 3 < np.abs(preview.astype(int) - painting).mean() < 80


@pytest.mark.parametrize(
    "args, message",
    [
        (["--min-length", "12", "--max-length", "4"], "--min-length must not exceed --max-length"),
        (["--radii", "8,-4"], "--radii must be at least 0.5"),
        (["--radii", "8,2%"], "--radii must be all pixels or all percent"),
        (["--radii", "0.001%"], "--radii must be at least 0.01"),
        (["--radii", "60%"], "--radii must be at most 50"),
        (["--alpha", "1.5"], "--alpha must be at most 1"),
        (["--style", "cubist"], "invalid choice"),
    ],
)
def test_paint_command_refuses_bad_parameters(tmp_path, capsys, args, message):
    photo = tmp_path / "photo.png"
    Image.fromarray(shapes()).save(photo)
    out = tmp_path / "out"
    try:
        code = main(["paint", str(photo), "-o", str(out), *args])
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    assert code in (1, 2)
    assert message in capsys.readouterr().err
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["photo.png"]


def test_paint_command_refuses_bad_photos(gl, tmp_path, capsys, monkeypatch):
    cases = {}
    (tmp_path / "notes.png").write_text("not an image")
    cases["notes.png"] = "notes.png"
    (tmp_path / "empty.png").write_bytes(b"")
    cases["empty.png"] = "empty.png"
    Image.fromarray(np.zeros((1, 1, 3), np.uint8)).save(tmp_path / "dot.png")
    cases["dot.png"] = "is 1x1 pixels; painting needs at least 4x4"
    Image.fromarray(shapes(100, 90)).save(tmp_path / "big.png")
    cases["big.png"] = "over the painter's limit of 8,000 pixels"
    cases["missing.png"] = "does not exist"
    monkeypatch.setattr("impasto.painter.layers.MAX_PAINT_PIXELS", 8000)
    for name, message in cases.items():
        out = tmp_path / f"out-{Path(name).stem}"  # a folder, not named like a file
        assert main(["paint", str(tmp_path / name), "-o", str(out)]) == 1, name
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (name, err)
        assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folders left


# ---------------------------------------------------------------- paint that builds up (issue 9)
def test_a_small_stroke_on_a_thick_one_sits_on_top(gl):
    thick = _layer([[10, 24], [30, 24], [54, 24]], 10.0)
    small = _layer([[20, 24], [32, 24], [44, 24]], 3.0, color=(0, 0, 255))
    c = _canvas(gl)
    try:
        c.draw(thick, ribbon_chunks, alpha=1.0, depth=np.array([0.75]), base=np.zeros(1), thickness=4.0, variant=np.zeros(1))
        below = c.read_height()
        c.set_below(below)  # the first layer has dried
        c.draw(small, ribbon_chunks, alpha=1.0, depth=np.array([0.25]), base=np.zeros(1), thickness=1.0, variant=np.zeros(1))
        after = c.read_height()
        alone = _canvas(gl)
        try:
            alone.draw(small, ribbon_chunks, alpha=1.0, depth=np.array([0.5]), base=np.zeros(1), thickness=1.0, variant=np.zeros(1))
            small_alone = alone.read_height()
            cover = alone.read_color()[..., 3]
        finally:
            alone.release()
    finally:
        c.release()
    inside = cover > 0.999
    assert inside.sum() > 100
    # on top: the thick stroke's height plus the small stroke's own relief, exactly
    assert np.allclose(after[inside], below[inside] + small_alone[inside], atol=1e-4)
    assert np.all(after >= below - 1e-5)  # nowhere lower than before
    assert (after[inside] - below[inside]).min() > 0.05


def test_paint_never_engraves_and_hidden_paint_does_not_pile_up(gl):
    from impasto.painter import layers, record

    r = paint(shapes(), seed=1, radii=paper_px("impressionist"))
    assert all(s.lowered <= 0.05 for s in r.stats[1:]), [s.lowered for s in r.stats]
    # the same, measured outside the painter: a painting of the first two layers only paints the same
    # strokes (the stream of random numbers is the same), so the third layer's effect is the difference
    two = paint(shapes(), seed=1, radii=r.params.radii[:2])
    assert all(np.array_equal(a.points, b.points) for a, b in zip(strokes_of(two), strokes_of(r)))
    px = lambda p: p.height * p.height_scale * p.painting.shape[0]
    before, after = px(two), px(r)
    covered = (np.abs(after - before) > 1e-4) | np.any(two.painting != r.painting, axis=2)
    assert covered.sum() > 500
    lower = np.count_nonzero(covered & (after < before - 1e-3)) / covered.sum()
    assert lower <= 0.05 and abs(lower - r.stats[2].lowered) < 0.01, (lower, r.stats[2].lowered)
    # the height is bounded by the layers (each at most its thickest stroke), not by how many strokes
    # were painted over one another
    p = r.params
    per_layer = [p.relief * R * (1 + layers._LOAD_SPREAD) * (1 + record.PRESSURE) + p.buildup * p.relief * R
                 for R in p.radii]
    height_px = r.height * r.height_scale * r.painting.shape[0]
    assert height_px.max() <= sum(per_layer) + 1e-3
    # painting the same photo again with four times the strokes per layer (a finer grid) does not raise it
    dense = paint(shapes(), seed=1, grid=0.5, radii=r.params.radii)
    assert dense.stroke_count > 1.5 * r.stroke_count
    dense_px = dense.height * dense.height_scale * dense.painting.shape[0]
    assert dense_px.max() <= sum(per_layer) + 1e-3


def test_a_dot_is_round(gl):
    dot = StrokeLayer(np.array([[[32.0, 24.0]]], np.float32), np.array([1], np.int32), np.zeros((1, 3), np.float32), 6.0)
    c = _canvas(gl)
    try:
        c.draw(dot, ribbon_chunks, alpha=1.0, depth=np.array([0.5]), base=np.zeros(1), thickness=2.0, variant=np.zeros(1))
        h = c.read_height()
    finally:
        c.release()
    patch = h[24 - 8:24 + 8, 32 - 8:32 + 8]  # centred on the dot (pixel centres at +-0.5)
    assert patch.max() > 1.0
    assert np.allclose(patch, patch[:, ::-1], atol=0.02) and np.allclose(patch, patch.T, atol=0.02)


def _lines_and_text(w=240, h=160):
    """Dark lines 2 px wide (horizontal, vertical, diagonal) and small text on a light ground."""
    from PIL import ImageDraw

    img = Image.new("RGB", (w, h), (232, 228, 220))
    d = ImageDraw.Draw(img)
    d.line([(10, 20), (w - 10, 20)], fill=(30, 30, 40), width=2)
    d.line([(30, 30), (30, h - 10)], fill=(30, 30, 40), width=2)
    d.line([(50, h - 20), (w - 20, 40)], fill=(30, 30, 40), width=2)
    d.text((60, 110), "impasto 1998", fill=(20, 20, 30))
    mask = Image.new("L", (w, h), 0)
    m = ImageDraw.Draw(mask)
    m.line([(10, 20), (w - 10, 20)], fill=255, width=2)
    m.line([(30, 30), (30, h - 10)], fill=255, width=2)
    m.line([(50, h - 20), (w - 20, 40)], fill=255, width=2)
    m.text((60, 110), "impasto 1998", fill=255)
    return np.asarray(img), np.asarray(mask) > 128


def test_thin_dark_lines_and_small_text_survive(gl):
    photo, ink = _lines_and_text()
    r = paint(photo, style="impressionist")
    lum = r.painting.astype(np.float32) @ np.array([0.30, 0.59, 0.11], np.float32)
    ground_mask = ~np.asarray(Image.fromarray(ink).filter(ImageFilter.MaxFilter(9)))
    ground = lum[ground_mask].mean()
    assert ground > 200
    # each line and the text stay darker than the ground by at least 60 levels (of 210 in the photo)
    text = ink.copy()
    text[:100] = False
    assert ground - lum[ink].mean() > 60
    assert ground - lum[text].mean() > 40
    for rows, cols in ((slice(19, 21), slice(20, 220)), (slice(40, 140), slice(29, 31))):
        assert ground - lum[rows, cols].mean() > 60, (rows, cols)


@pytest.mark.parametrize("shape, sigma", [((40, 60, 3), (4.0, 4.0, 0)), ((40, 60), (0.5, 0.5)), ((37, 23, 3), (16.0, 16.0, 0)),
                                          ((5, 7, 3), (6.0, 2.5, 0)), ((40, 60, 3), (1.0, 0, 0))])
def test_the_painters_blur_is_scipys_bit_for_bit(shape, sigma):
    """The painter's own Gaussian (no scipy import at paint time) against scipy.ndimage, the reference:
    the same float32 numbers, including kernels longer than the image (mirrored again and again)."""
    ndimage = pytest.importorskip("scipy.ndimage")
    from impasto.painter.strokes import gaussian_blur

    a = (np.random.default_rng(3).random(shape) * 255).astype(np.float32)
    ref = ndimage.gaussian_filter(a, sigma=sigma, mode="reflect", truncate=3.0)
    assert np.array_equal(gaussian_blur(a, sigma), ref)


def test_every_folder_file_reads_back_to_what_it_was_given(gl, tmp_path):
    """What the folder's encoders write (on worker threads) decodes to exactly the painting's arrays and
    values: the sRGB painting, 16-bit heights, the normal map, every stroke's points and colour."""
    from impasto.folder import write_painting_folder
    from impasto.render import preview_image

    p = paint(shapes(), style="impressionist", seed=2)
    write_painting_folder(p, tmp_path / "f", preview=lambda: preview_image(p.painting, p.height, p.height_scale))
    assert np.array_equal(np.asarray(Image.open(tmp_path / "f" / "painting.png")), p.painting)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "f" / "height.png")).astype(np.uint16),
                          np.rint(p.height.astype(np.float64) * 65535).astype(np.uint16))
    # the normal map against NumPy's own central differences of the file's heights (the painting 1 unit tall:
    # a texel is 1/H), which know nothing of impasto's stencils
    from impasto.heightfield import decode_normal_map

    hf = read_height(tmp_path / "f" / "height.png").astype(np.float64)
    rows = hf.shape[0]
    dy, dx = np.gradient(hf * p.height_scale * rows)  # object units per texel of 1/H
    n = np.stack([-dx, dy, np.ones_like(dx)], axis=-1)  # image rows run down, +y runs up
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    got = decode_normal_map(np.asarray(Image.open(tmp_path / "f" / "normal.png")))
    angle = np.degrees(np.arccos(np.clip((got * n).sum(-1), -1, 1)))[1:-1, 1:-1]
    assert angle.max() < 1.0, angle.max()  # 8-bit quantisation
    # the preview is the folder rendered as impasto render would: from the top, under the raking light
    import impasto
    from impasto.render import PREVIEW_LIGHT

    shown = impasto.render(tmp_path / "f", camera="top", mode="both", light_azimuth=PREVIEW_LIGHT[0], light_elevation=PREVIEW_LIGHT[1])
    assert np.array_equal(np.asarray(Image.open(tmp_path / "f" / "preview.png")), shown)
    strokes = json.loads((tmp_path / "f" / "strokes.json").read_text())["strokes"]
    k = 0
    for batch in strokes_of(p):
        for i in range(len(batch)):
            s = strokes[k]
            assert s["points"] == np.round(batch.points[i, : batch.count[i]].astype(np.float64), 2).tolist()
            assert s["color"] == np.round(batch.color[i].astype(np.float64), 1).tolist() and s["radius"] == batch.radius
            k += 1
    assert k == len(strokes) == p.stroke_count
    assert json.loads((tmp_path / "f" / "params.json").read_text())["height_scale"] == p.height_scale


def test_strokes_json_is_written_as_json_dumps_writes_it(gl):
    """The fast writer of strokes.json gives json.dumps's text character for character (same numbers,
    shortest form), for long strokes and for dots, and its number formatting is repr's on hard cases."""
    from impasto.io import decimal_strings
    from impasto.painter.record import strokes_json_text

    def reference(p):  # the straightforward way: a dict of lists of rounded floats, through json.dumps
        strokes, order = [], 0
        for index, b in enumerate(p.batches):
            pts = np.round(b.strokes.points.astype(np.float64), 2)
            cols = np.round(b.strokes.color.astype(np.float64), 1)
            for k in range(len(b)):
                strokes.append({"order": order, "layer": b.layer, "batch": index, "radius": b.strokes.radius,
                                "color": cols[k].tolist(), "opacity": float(b.opacity[k]), "brush_variant": int(b.variant[k]),
                                "mirror": int(b.mirror[k]), "load": round(float(b.load[k]), 4),
                                "pressure_phase": round(float(b.phase[k]), 4), "pressure_period": round(float(b.period[k]), 2),
                                "points": pts[k, : b.strokes.count[k]].tolist()})
                order += 1
        header = {k: v for k, v in json.loads(text(p)).items() if k != "strokes"}
        return json.dumps({**header, "strokes": strokes}, separators=(",", ":"))

    def text(p):
        return strokes_json_text(p.batches, (p.painting.shape[1], p.painting.shape[0]), p.params.brush)

    for style in ("impressionist", "pointillist"):
        p = paint(shapes(), style=style, seed=1)
        assert text(p) == reference(p), style
    hard = np.array([-0.0, 0.0, 0.005, 0.015, 2.675, -1.005, 0.1, 123456.785, 99.995, -0.004, 1e-9, 640.0, 7.1])
    for decimals in (1, 2):
        expected = [repr(float(v)) for v in np.round(hard, decimals)]
        assert decimal_strings(hard, decimals).tolist() == expected, decimals


# ---------------------------------------------------------------- brush sizes relative to the picture
def test_radii_are_relative_to_the_shorter_side_by_default():
    p = style_params("impressionist")
    assert p.radii_unit == "%" and p.pixel_radii((400, 600)) == (8.0, 4.0, 2.0)  # the paper's on a 400-pixel side
    assert p.pixel_radii((3000, 4000)) == (60.0, 30.0, 15.0) and p.pixel_radii((4000, 3000)) == (60.0, 30.0, 15.0)
    assert p.pixel_radii((48, 64)) == (1.0,)  # raised to a pixel, once each
    assert style_params("pointillist").pixel_radii((800, 1200)) == (8.0, 4.0)
    given = style_params("impressionist", radii=(16, 8))  # radii given in Python are pixels
    assert given.radii_unit == "px" and given.pixel_radii((3000, 4000)) == (16.0, 8.0)
    # a params.json written before radii could be relative held pixels
    old = PaintParams().to_dict()
    old.pop("radii_unit")
    old["radii"] = [8, 4, 2]
    assert PaintParams.from_dict(old).pixel_radii((3000, 4000)) == (8.0, 4.0, 2.0)
    with pytest.raises(InputError, match="radii_unit must be one of"):
        PaintParams(radii_unit="cm")


def test_radii_on_the_command_line_take_pixels_or_percent(gl, tmp_path):
    photo = tmp_path / "p.png"
    Image.fromarray(shapes(120, 80)).save(photo)
    assert main(["paint", str(photo), "-o", str(tmp_path / "pc"), "--radii", "10%,5%", "--no-preview"]) == 0
    params = json.loads((tmp_path / "pc" / "params.json").read_text())
    assert params["params"]["radii"] == [10.0, 5.0] and params["params"]["radii_unit"] == "%"
    assert params["jitter"].startswith("added:")  # as jitter_colors does it (a dark colour moves as much as a light one)
    assert [layer["radius"] for layer in params["layers"]] == [8.0, 4.0]
    assert main(["paint", str(photo), "-o", str(tmp_path / "px"), "--radii", "6,3", "--no-preview"]) == 0
    params = json.loads((tmp_path / "px" / "params.json").read_text())
    assert params["params"]["radii_unit"] == "px" and [layer["radius"] for layer in params["layers"]] == [6.0, 3.0]
    # repainting from a params.json keeps its unit: the relative painting of a larger photo has larger brushes
    big = tmp_path / "big.png"
    Image.fromarray(np.asarray(Image.fromarray(shapes(120, 80)).resize((240, 160)))).save(big)
    assert main(["paint", str(big), "-o", str(tmp_path / "again"), "--params", str(tmp_path / "pc" / "params.json"),
                 "--no-preview"]) == 0
    assert [layer["radius"] for layer in json.loads((tmp_path / "again" / "params.json").read_text())["layers"]] == [16.0, 8.0]


def test_a_photo_four_times_larger_gives_the_same_painting(gl):
    # the bundled photo at 600x400 and at 2400x1600 (Lanczos), the defaults: the large painting scaled
    # back down is nearer the small one than two seeds of the small one are to each other
    from impasto.samples import demo_photo

    small = demo_photo()
    big = np.asarray(Image.fromarray(small).resize((2400, 1600), Image.LANCZOS))
    a, b = paint(small), paint(big)
    again = paint(small, seed=1)
    down = np.asarray(Image.fromarray(b.painting).resize((600, 400), Image.LANCZOS)).astype(float)
    dist = lambda x, y: float(np.linalg.norm(np.asarray(x, float) - np.asarray(y, float), axis=2).mean())
    assert dist(down, a.painting) < 0.9 * dist(again.painting, a.painting), (dist(down, a.painting), dist(again.painting, a.painting))
    assert abs(dist(down, small) - dist(a.painting, small)) < 0.1 * dist(a.painting, small)  # as close to the photo
    assert 1 / 1.5 < b.stroke_count / a.stroke_count < 1.5, (a.stroke_count, b.stroke_count)
    assert [s.radius for s in b.stats] == [4 * s.radius for s in a.stats]


def test_the_direction_field_looked_up_equals_the_whole_field():
    from impasto.painter.strokes import DirectionField, blurred, luminance_gradient

    rng = np.random.default_rng(4)
    photo = np.asarray(Image.fromarray(shapes(150, 110)).resize((600, 440), Image.BICUBIC)).astype(np.float32)
    photo += rng.normal(0, 2, photo.shape).astype(np.float32)
    pts = rng.uniform((-3, -3), (603, 443), (5000, 2)).astype(np.float32)
    for radius in (5.0, 12.0, 20.0):  # a full-size field, and two kept on coarse grids
        field = DirectionField(luminance_gradient(blurred(photo, 0.5 * radius)), radius)
        assert (field.field is not None) == (radius < 12)  # made whole, or kept on coarse grids
        whole = field.array()
        c = np.clip(pts[:, 0].astype(int), 0, 599)
        r = np.clip(pts[:, 1].astype(int), 0, 439)
        assert np.array_equal(field.at(pts), whole[r, c])
        assert np.allclose(np.linalg.norm(whole, axis=2), 1.0, atol=1e-5)


def test_progress_reaches_a_log_every_few_seconds(gl, monkeypatch):
    import io
    import time as time_module

    from impasto.cli.commands import PaintProgress
    from impasto.painter.strokes import DirectionField

    slow = DirectionField.__init__

    def slower(self, *a):  # a layer whose preparation takes 1.5 s, as a phone photo's does
        time_module.sleep(1.5)
        slow(self, *a)

    monkeypatch.setattr(DirectionField, "__init__", slower)
    log = io.StringIO()
    with PaintProgress(every=0.4, stream=log) as bar:
        paint(shapes(), radii=(8,), progress=bar)
    lines = log.getvalue().splitlines()
    assert any("layer 1/1" in line and "blurring and finding directions" in line for line in lines), lines
    assert len([line for line in lines if "blurring" in line]) >= 2, lines  # again while it lasts
    assert "layer 1/1" in lines[-1] and "strokes" in lines[-1] and lines[-1].count(" s") >= 2
