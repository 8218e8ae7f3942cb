"""Cast shadows and ambient occlusion: the NumPy reference against geometry, the GPU passes against the
reference, and the effects in rendered pictures."""

import math

import numpy as np
import pytest
from helpers.files import square_obj

from impasto import Camera, Light, Material, RenderSettings
from impasto.gl.relief import HORIZON_COST
from impasto.heightfield import ambient_occlusion, horizon_visibility, light_visibility


def _wall(rows=64, cols=64, at=32):
    """Height 0 left of column ``at``, 1 from it on: a wall facing -x."""
    h = np.zeros((rows, cols))
    h[:, at:] = 1.0
    return h


def _raking(azimuth, elevation):
    az, el = math.radians(azimuth), math.radians(elevation)
    return (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))


@pytest.mark.parametrize("elevation", [15.0, 30.0, 45.0])
def test_a_wall_shadows_the_band_geometry_predicts(elevation):
    """Lit from the right (+x) at elevation e, a wall of height s throws a shadow s / tan(e) long on the
    low ground before it (in texels: rows * s / tan(e)), to within one texel; from the left none."""
    rows, s = 64, 0.1
    h = _wall(rows)
    vis = light_visibility(h, s, direction=_raking(0.0, elevation))
    shadowed = np.nonzero(vis[rows // 2] < 0.5)[0]
    predicted = rows * s / math.tan(math.radians(elevation))
    assert shadowed.max() == 31 and shadowed.min() == 32 - len(shadowed)  # a band ending at the wall's foot
    assert abs(len(shadowed) - predicted) <= 1.0, (len(shadowed), predicted)
    assert light_visibility(h, s, direction=_raking(180.0, elevation)).min() == 1.0  # lit from the other side


def _bump(rows=48, cols=48, radius=6.0):
    y, x = np.mgrid[0:rows, 0:cols]
    r2 = (x - cols / 2 + 0.5) ** 2 + (y - rows / 2 + 0.5) ** 2
    return np.exp(-r2 / (2 * radius ** 2))


def test_a_bump_lit_from_overhead_casts_no_shadow_and_others_fall_away_from_the_light():
    h = _bump()
    assert light_visibility(h, 0.1, direction=(0.0, 0.0, 1.0)).min() == 1.0
    assert light_visibility(h, 0.1, direction=(1e-3, 0.0, 1.0)).min() == 1.0
    rows, cols = h.shape
    for azimuth in (0.0, 90.0, 180.0, 270.0):
        vis = light_visibility(h, 0.1, direction=_raking(azimuth, 20.0))
        i, j = np.nonzero(vis < 0.5)
        assert len(i) > 20, azimuth
        # the shadow's centre lies from the bump's centre opposite the light (v is up, rows run down)
        dx, dy = j.mean() - (cols / 2 - 0.5), -(i.mean() - (rows / 2 - 0.5))
        towards = np.array(_raking(azimuth, 0.0)[:2])
        assert np.dot([dx, dy], towards) < -3.0, (azimuth, dx, dy)


def test_soft_shadows_widen_with_the_light_size():
    h = _wall()
    widths = []
    for size in (0.0, 4.0, 10.0):
        vis = light_visibility(h, 0.1, direction=_raking(0.0, 30.0), light_size=size)[32]
        widths.append(int(((vis > 0.02) & (vis < 0.98)).sum()))
        assert vis[:5].min() == 1.0 and vis[25:32].max() < 0.05  # far ground lit, the wall's foot dark
    assert widths[0] == 0 and 0 < widths[1] < widths[2], widths


def test_occlusion_is_one_on_a_flat_field_and_falls_in_a_trench():
    assert np.all(ambient_occlusion(np.full((32, 48), 0.7), 0.2) == 1.0)
    h = np.ones((32, 48))
    h[:, 22:26] = 0.0  # a trench 4 texels wide
    ao = ambient_occlusion(h, 0.2)
    assert ao[16, 23] < 0.9 and ao[16, 5] == 1.0 and ao[16, 23] < ao[16, 20]


def _read_r32f(tex):
    w, h = tex.size
    return np.frombuffer(tex.read(), np.float32).reshape(h, w)[::-1]


def test_shading_with_shadows_and_occlusion_reads_both_from_one_texture(renderer):
    """With shadows and occlusion on the plane, the surface reads one RG texture: the light's visibility
    and the occlusion side by side, the same numbers as the two passes' (marched and looked up); and the
    picture is the one of the two read apart (shadows alone times what occlusion alone adds)."""
    h = _strokes_and_bumps(48, 72)
    r = renderer(np.full(h.shape + (3,), 128, np.uint8), h, horizons=True)
    for horizons, size in ((False, 0.0), (True, 4.0)):
        s = RenderSettings(mode="both", height_scale=0.1, light=Light.raking(30.0, 15.0), light_size=size)
        tex = r.relief.visibility(s, horizons=horizons, occlusion=True)
        w, hh = tex.size
        got = np.frombuffer(tex.read(), np.float32).reshape(hh, w, 2)[::-1]
        assert np.array_equal(got[..., 0], _read_r32f(r.relief.visibility(s, horizons=horizons)))
        assert np.array_equal(got[..., 1], _read_r32f(r.relief.occlusion(s)))
        assert (got[..., 0] < 0.5).mean() > 0.02 and (got[..., 1] < 0.9).mean() > 0.02  # shadows and occlusion in it
    # the surface reads it: shadows and occlusion darken the picture as each does alone
    s = RenderSettings(mode="both", height_scale=0.1, light=Light.raking(30.0, 15.0), size=(144, 96), material=Material(ambient=0.4))
    both, shadows, occlusion, none = (r.render(s.replace(shadows=a, occlusion=b)).astype(float)
                                      for a, b in ((True, True), (True, False), (False, True), (False, False)))
    assert np.all(both <= shadows + 1) and np.all(both <= occlusion + 1)
    assert (shadows - both).mean() > 0.5 and (occlusion - both).mean() > 0.5


@pytest.mark.parametrize("light", [Light.raking(30.0, 12.0), Light.raking(200.0, 20.0), Light.point((0.3, -0.2, 0.15))],
                         ids=["raking", "other-side", "point"])
@pytest.mark.parametrize("size", [0.0, 6.0])
def test_the_gpu_visibility_is_the_numpy_reference(renderer, light, size):
    rng = np.random.default_rng(3)
    h = (0.6 * _bump(40, 56, 5.0) + 0.4 * rng.random((40, 56)) * _wall(40, 56, 20)).astype(np.float32)
    r = renderer(np.full((40, 56, 3), 128, np.uint8), h)
    settings = RenderSettings(height_scale=0.15, midlevel=0.2, light=light, light_size=size)
    gpu = _read_r32f(r.relief.visibility(settings))
    kind = {"direction": light.direction} if hasattr(light, "direction") else {"position": light.position}
    ref = light_visibility(h, 0.15, midlevel=0.2, light_size=size, **kind)
    assert 0.05 < (ref < 0.5).mean() < 0.9  # the case has light and shadow
    close = np.abs(gpu - ref) < 0.02
    assert close.mean() > 0.995, close.mean()  # float32 on the GPU, float64 here: a texel may tip over an edge


@pytest.mark.parametrize("shape, scale", [((36, 50), 0.05), ((203, 317), 0.05), ((203, 317), -0.05)])
def test_the_gpu_occlusion_is_the_numpy_reference(renderer, shape, scale):
    """Small (offsets of a texel or two) and large enough for the whole radius (offsets up to 10 texels,
    their edges clamped), and a negative height scale (the horizons of -h)."""
    rng = np.random.default_rng(5)
    h = rng.random(shape).astype(np.float32)
    r = renderer(np.full((*shape, 3), 128, np.uint8), h)
    gpu = _read_r32f(r.relief.occlusion(RenderSettings(height_scale=scale)))
    ref = ambient_occlusion(h, scale)
    assert ref.min() < 0.9 and np.abs(gpu - ref).max() < 1e-4


def test_a_low_light_darkens_the_band_before_a_wall_in_the_render(renderer):
    h = _wall(64, 96, 48).astype(np.float32)
    r = renderer(np.full((64, 96, 3), 200, np.uint8), h)
    base = RenderSettings(mode="normal", height_scale=0.1, light=Light.raking(0.0, 30.0), light_size=0.0,
                          occlusion=False, samples=1)
    lit = r.render(base.replace(shadows=False)).astype(int)
    shaded = r.render(base).astype(int)
    band = round(64 * 0.1 / math.tan(math.radians(30.0)))
    row = 32
    assert np.all(shaded[row, 48 - band + 1:47] < lit[row, 48 - band + 1:47] - 40)  # the shadow
    assert np.abs(shaded[row, :48 - band - 1] - lit[row, :48 - band - 1]).max() <= 1  # lit ground unchanged
    assert np.abs(shaded[row, 50:] - lit[row, 50:]).max() <= 1  # the plateau in light


def test_top_view_of_both_equals_normal_with_shadows(renderer):
    h = (_bump(48, 72, 6.0)).astype(np.float32)
    rng = np.random.default_rng(1)
    r = renderer(rng.integers(0, 256, (48, 72, 3)).astype(np.uint8), h)
    s = RenderSettings(height_scale=0.1, light=Light.raking(45.0, 20.0), samples=1)
    a, b = r.render(s.replace(mode="normal")), r.render(s.replace(mode="both", grid=48))
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 1
    assert np.abs(a.astype(int) - r.render(s.replace(mode="normal", shadows=False)).astype(int)).max() > 20


def test_the_lighting_only_view_is_not_blown_out(renderer):
    """At the defaults at most 1 % of the lighting-only view clips at 255 (it was 67-81 % with the
    paper's white paint), and the relief still shows as grey shading."""
    from pathlib import Path

    from impasto.io import read_height, read_painting

    ref = Path(__file__).parent / "reference"
    r = renderer(read_painting(ref / "painting.png"), read_height(ref / "height.png"))
    for camera in ("top", "oblique"):
        img = r.render(RenderSettings(height_scale=0.0228, material=Material(blend=0.0), camera=Camera(camera)))
        surface = img.max(axis=-1) > 40  # not the background
        assert (img[surface] >= 255).any(axis=-1).mean() <= 0.01, camera
        assert np.std(img[surface].astype(float)) > 5  # shading, not a flat grey
    white = r.render(RenderSettings(height_scale=0.0228, material=Material(blend=0.0, unpainted=1.0)))
    assert (white >= 255).any(axis=-1).mean() > 0.3  # the paper's white paint: clipped, as reported


def test_curved_meshes_march_in_the_tangent_frame_and_agree_with_the_plane(renderer, tmp_path):
    """The per-fragment shadow of a mesh file (here a flat square, so the tangent frame is exact) matches
    the plane's precomputed one, and a sphere's relief casts shadows too."""

    h = _wall(64, 64, 32).astype(np.float32)
    r = renderer(np.full((64, 64, 3), 200, np.uint8), h)
    base = RenderSettings(mode="normal", height_scale=0.1, light=Light.raking(0.0, 30.0), light_size=0.0,
                          occlusion=False, samples=1)
    square = square_obj(tmp_path / "square.obj", mirror=False)
    plane = r.render(base).astype(int)
    from_file = r.render(base.replace(mesh=square)).astype(int)
    assert (np.abs(plane - from_file).max(axis=-1) > 2).mean() < 0.01
    assert (plane[32, 22:30] < 120).all()  # (the shadow is there)
    sphere = base.replace(mesh="sphere", camera=Camera("oblique"), mode="both", size=(96, 96))
    assert np.abs(r.render(sphere).astype(int) - r.render(sphere.replace(shadows=False)).astype(int)).max() > 30


def _strokes_and_bumps(rows=120, cols=180, seed=2):
    """Ridges of paint at the brushes' scale plus round blobs: relief with shadows at every azimuth."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:rows, 0:cols]
    h = np.zeros((rows, cols))
    for _ in range(12):
        k, turn, phase = rng.uniform(2 * np.pi / 30, 2 * np.pi / 8), rng.uniform(0, np.pi), rng.uniform(0, 2 * np.pi)
        h += rng.uniform(0.1, 0.4) * np.maximum(np.sin(k * (np.cos(turn) * x + np.sin(turn) * y) + phase), 0.0) ** 2
    for _ in range(15):
        cx, cy, w = rng.uniform(0, cols), rng.uniform(0, rows), rng.uniform(3, 10)
        h += rng.uniform(0.3, 1.0) * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * w * w))
    return (h / h.max()).astype(np.float32)


def _iou(a, b):
    shade_a, shade_b = a < 0.5, b < 0.5
    return float((shade_a & shade_b).sum() / max((shade_a | shade_b).sum(), 1))


@pytest.mark.parametrize("method", ["sweep", "rays"])
@pytest.mark.parametrize("scale", [0.06, -0.06])
def test_hard_shadows_from_the_horizon_map_match_the_march_at_any_azimuth(renderer, scale, method):
    """Shadow masks from the horizon map (32 azimuths, made once), swept or from rays, against the exact
    NumPy march, on azimuths on and between the map's, at elevations 10-60 degrees: intersection over
    union at least 0.9."""
    h = _strokes_and_bumps()
    r = renderer(np.full(h.shape + (3,), 128, np.uint8), h)
    r.relief.horizon_method = method
    m = r.relief.read_horizons(scale)
    scores = {}
    for elevation in (10.0, 20.0, 35.0, 60.0):
        for azimuth in (0.0, 30.0, 100.0, 200.0, 317.0):
            d = _raking(azimuth, elevation)
            ref = light_visibility(h, scale, direction=d, midlevel=0.3)  # (the midlevel cancels in both)
            if (ref < 0.5).mean() > 0.002:
                scores[(elevation, azimuth)] = _iou(horizon_visibility(m, scale, d), ref)
    assert len(scores) >= 15, scores  # the case has shadows at most lights
    assert min(scores.values()) >= 0.9, scores


def _bilinear(h, col, row):
    """``h`` read bilinearly at texel coordinates ``col, row`` (texel centres at whole numbers), edges clamped."""
    rows, cols = h.shape
    c0, r0 = np.floor(col).astype(int), np.floor(row).astype(int)
    fc, fr = col - c0, row - r0
    at = lambda r, c: h[np.clip(r, 0, rows - 1), np.clip(c, 0, cols - 1)]  # noqa: E731
    return ((1 - fr) * ((1 - fc) * at(r0, c0) + fc * at(r0, c0 + 1)) + fr * ((1 - fc) * at(r0 + 1, c0) + fc * at(r0 + 1, c0 + 1)))


@pytest.mark.parametrize("shape, aspect", [((40, 56), None), ((37, 50), 2.0)], ids=["square-texels", "wide-texels"])
def test_the_horizon_map_s_near_part_reads_each_ray_bilinearly(gl, shape, aspect):
    """horizons_near.frag as compiled for the heightfield (horizon_near_define): for every texel and each
    of the 32 azimuths, the steepest rise over the first HORIZON_NEAR texels of distance along its ray,
    each position read bilinearly with the edges clamped and skipped off the heightfield, never below 0, per
    object unit; against the same in NumPy, for h and -h, square texels and texels twice as wide as tall."""
    import moderngl

    from impasto.gl.context import bind_default_framebuffer
    from impasto.gl.programs import FullscreenPass
    from impasto.gl.relief import horizon_near_define
    from impasto.heightfield import HORIZON_NEAR, HORIZON_SLICES

    rows, cols = shape
    aspect = cols / rows if aspect is None else aspect
    per_row = cols / (aspect * rows)  # columns per row of the same distance
    h = np.random.default_rng(3).random(shape).astype(np.float32)
    heights = gl.texture((cols, rows), 1, np.ascontiguousarray(h[::-1]).tobytes(), dtype="f4")
    heights.filter = (moderngl.NEAREST, moderngl.NEAREST)
    heights.repeat_x = heights.repeat_y = False
    targets = [gl.texture((cols, rows), 4, dtype="f4") for _ in range(HORIZON_SLICES // 4)]
    fbo = gl.framebuffer(targets)
    near = FullscreenPass(gl, "horizons_near.frag", (horizon_near_define(per_row),))
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    try:
        for sign in (1.0, -1.0):
            fbo.use()
            near.draw({"u_height": heights}, u_sign=sign)
            gpu = np.concatenate([np.frombuffer(t.read(), np.float32).reshape(rows, cols, 4)[::-1] for t in targets], axis=-1)
            z = sign * h.astype(np.float64)
            ref = np.zeros((rows, cols, HORIZON_SLICES))
            for k in range(HORIZON_SLICES):
                a = 2 * math.pi * k / HORIZON_SLICES
                dx, dy = math.cos(a) * per_row, math.sin(a)  # texels a texel of distance, rows up
                for t in range(1, HORIZON_NEAR + 1):
                    x, y = c + 0.5 + t * dx, rows - r - 0.5 + t * dy  # from the edges, the columns' and the rows' up
                    inside = (x >= 0) & (x <= cols) & (y >= 0) & (y <= rows)
                    rise = (_bilinear(z, c + t * dx, r - t * dy) - z) / t
                    ref[..., k] = np.where(inside, np.maximum(ref[..., k], rise), ref[..., k])
            ref *= rows
            assert np.abs(gpu - ref).max() < 1e-4 * rows, (sign, np.abs(gpu - ref).max())
            assert (ref > 0).mean() > 0.5  # (rises seen)
    finally:
        bind_default_framebuffer(gl)  # (never leave a released framebuffer bound)
        near.release()
        fbo.release()
        for t in targets + [heights]:
            t.release()


@pytest.mark.parametrize("size", [0.0, 6.0])
def test_the_gpu_lookup_of_the_horizon_map_is_the_numpy_one(renderer, size):
    """horizon_visibility.frag (impasto.glsl's impasto_horizon_visibility) against
    heightfield.horizon_visibility on the same map, lights on and between its azimuths, both signs of the
    height scale, overhead."""
    h = _strokes_and_bumps(64, 96)
    r = renderer(np.full(h.shape + (3,), 128, np.uint8), h)
    for scale in (0.08, -0.08):
        m = r.relief.read_horizons(scale)
        for azimuth, elevation in ((0.0, 20.0), (33.0, 15.0), (100.0, 30.0), (200.0, 12.0), (0.0, 90.0)):
            s = RenderSettings(height_scale=scale, light=Light.raking(azimuth, elevation), light_size=size)
            gpu = _read_r32f(r.relief.visibility(s, horizons=True))
            ref = horizon_visibility(m, scale, s.light.direction, size)
            assert np.abs(gpu - ref).max() < 1e-3 or (np.abs(gpu - ref) > 1e-3).mean() < 0.002, (scale, azimuth, elevation)
            if elevation < 90.0:
                assert 0.01 < (ref < 0.5).mean() < 0.9, (scale, azimuth, elevation)  # light and shadow


@pytest.mark.parametrize("method", ["sweep", "rays"])
def test_soft_shadows_from_the_horizon_map_have_the_march_s_penumbra(renderer, method):
    """A wall under a 30-degree light 4 and 10 degrees across, lit along one of the map's azimuths and
    between two: the penumbra (visibility strictly between 0.02 and 0.98) as wide as the march's, within
    10 %, and the core of the shadow (visibility 0.02 or less) as long to a texel."""
    h = _wall(256, 384, 192).astype(np.float32)
    r = renderer(np.full(h.shape + (3,), 128, np.uint8), h)
    r.relief.horizon_method = method
    m = r.relief.read_horizons()
    width = lambda v: int(((v > 0.02) & (v < 0.98)).sum())  # noqa: E731
    for azimuth in (0.0, 5.0):
        for size in (4.0, 10.0):
            d = _raking(azimuth, 30.0)
            ref = light_visibility(h, 0.2, direction=d, light_size=size)[128]
            got = horizon_visibility(m, 0.2, d, size)[128]
            assert width(ref) > 10 and abs(width(got) - width(ref)) <= 0.1 * width(ref), (azimuth, size, width(got), width(ref))
            umbra = lambda v: int((v <= 0.02).sum())  # noqa: E731
            assert abs(umbra(got) - umbra(ref)) <= 1 and np.abs(got - ref).max() < 0.25, (azimuth, size)


def test_a_renderer_for_a_moving_light_draws_the_march_s_shadows_from_one_horizon_map(renderer, monkeypatch):
    """``horizons=True``: every light and height scale from one horizon map, never a march, the picture the
    marched one's to 35 dB (32 under a hard light: the edges of a shadow fall a little apart where the map's
    rise and the march's meet the light between texels); ``"auto"``: lights are marched until they would
    have paid for the map (:data:`HORIZON_COST` steps), then looked up."""
    h = _strokes_and_bumps(96, 144)
    painting = np.random.default_rng(0).integers(60, 200, h.shape + (3,)).astype(np.uint8)
    marched, looked_up, auto = renderer(painting, h), renderer(painting, h, horizons=True), renderer(painting, h, horizons="auto")
    calls: dict = {looked_up: [], auto: []}  # whether each visibility asked for was looked up
    for r in (looked_up, auto):
        made = r.relief.visibility
        monkeypatch.setattr(r.relief, "visibility",
                            lambda s, horizons=False, r=r, made=made, **kw: calls[r].append(horizons) or made(s, horizons, **kw))
    for scale, az, el, size, camera, bound in ((0.06, 30.0, 15.0, 0.0, "top", 32.0), (0.08, 200.0, 20.0, 4.0, "top", 35.0),
                                               (0.06, 100.0, 20.0, 2.0, "oblique", 35.0)):
        s = RenderSettings(mode="both", shadows=True, occlusion=False, height_scale=scale, light=Light.raking(az, el),
                           light_size=size, size=(288, 192), camera=Camera(camera))
        a, b = marched.render(s).astype(float), looked_up.render(s).astype(float)
        psnr = 10 * math.log10(255.0 ** 2 / max(float(np.mean((a - b) ** 2)), 1e-9))
        assert psnr >= bound, (s.light, psnr)
        assert np.mean(np.abs(a - marched.render(s.replace(shadows=False)).astype(float))) > 1.0  # shadows show
    assert calls[looked_up] == [True] * 3 and looked_up.relief.has_horizons(0.06) and not marched.relief.has_horizons(0.06)
    # a light sweep, low over a tall relief: marched while the steps are fewer than the map's cost
    sweep = [RenderSettings(mode="both", shadows=True, occlusion=False, height_scale=0.3, light=Light.raking(7.0 * k, 10.0),
                            size=(48, 32)) for k in range(30)]
    steps = np.cumsum([auto.relief.march_steps(s) for s in sweep])
    for s in sweep:
        auto.render(s)
    switch = int(np.argmax(steps > HORIZON_COST[auto.relief.horizon_method]))
    assert 0 < switch < len(sweep) - 1, steps
    assert calls[auto] == [False] * switch + [True] * (len(sweep) - switch) and auto.relief.has_horizons(0.3)


def test_the_swept_horizon_map_sees_a_wall_past_a_dome_wider_than_its_hull(renderer):
    """A dome 360 texels across with a tall wall past it: from the flat ground before the dome the wall
    sets the horizon, far behind the dozens of vertices the dome's profile puts on the sweep's hull (a
    hull of 4 vertices loses it: 0.86). The swept map's shadows against the march's, intersection over
    union at least 0.9; and the sweep is what a context with compute shaders makes."""
    y, x = np.mgrid[0:320, 0:480]
    h = 0.25 * np.sqrt(np.clip(1.0 - ((x - 240.0) ** 2 + (y - 160.0) ** 2) / 180.0 ** 2, 0.0, None)).astype(np.float32)
    h[:, 450:456] = 1.0
    r = renderer(np.full(h.shape + (3,), 128, np.uint8), h)
    assert r.relief.horizon_method == ("sweep" if r.ctx.version_code >= 430 else "rays")
    r.relief.horizon_method = "sweep"
    m = r.relief.read_horizons(0.8)
    for azimuth, elevation in ((0.0, 20.0), (4.0, 25.0), (180.0, 15.0)):
        d = _raking(azimuth, elevation)
        ref = light_visibility(h, 0.8, direction=d)
        assert (ref[:, :40] < 0.5).mean() > 0.5 or azimuth == 180.0  # the wall's shadow reaches past the dome
        assert _iou(horizon_visibility(m, 0.8, d), ref) >= 0.9, (azimuth, elevation)


def test_a_heightfield_too_large_for_the_horizon_map_is_marched(renderer, monkeypatch):
    import impasto.gl.relief as relief

    h = _strokes_and_bumps(48, 72)
    r = renderer(np.full(h.shape + (3,), 128, np.uint8), h, horizons=True)
    monkeypatch.setattr(relief, "HORIZON_MAX_TEXELS", h.size - 1)
    s = RenderSettings(mode="both", shadows=True, height_scale=0.1, light=Light.raking(30.0, 15.0), size=(72, 48))
    shadowed = r.render(s)
    assert not r.relief.has_horizons(0.1) and not r.relief.horizons_fit()
    assert np.abs(shadowed.astype(int) - r.render(s.replace(shadows=False))).mean() > 1.0  # marched, not left out


def test_a_renderer_s_horizons_option_is_checked(gl):
    from impasto.errors import InputError
    from impasto.gl import Renderer

    with pytest.raises(InputError, match="True, False or 'auto'; got 'always'"):
        Renderer(np.full((8, 8, 3), 128, np.uint8), np.zeros((8, 8), np.float32), horizons="always")


def test_a_film_takes_one_shadow_method_throughout(gl):
    """A light sweep low over a tall relief: marching its 40 lights would cost more than the horizon map, so
    every frame is drawn from the map (none marched, none switched midway); a short sweep over a low
    relief is marched throughout; the renderer marches again afterwards."""
    from impasto.animate import frame_settings, render_film
    from impasto.gl import Renderer

    h = _strokes_and_bumps(48, 72)
    r = Renderer(np.full(h.shape + (3,), 128, np.uint8), h)
    try:
        asked = []
        made = r.relief.visibility
        r.relief.visibility = lambda s, horizons=False, **kw: asked.append(horizons) or made(s, horizons, **kw)
        tall = frame_settings(RenderSettings(shadows=True, height_scale=0.3, light=Light.raking(0.0, 10.0), size=(72, 48)), "light", 40)
        low = frame_settings(RenderSettings(shadows=True, height_scale=0.02, size=(72, 48)), "light", 6)
        assert r.relief.horizons_pay_for(tall) and not r.relief.horizons_pay_for(low)
        list(render_film(r, tall))
        assert asked == [True] * 40 and r.horizons is False
        asked.clear()
        list(render_film(r, low))
        assert asked == [False] * 6
    finally:
        r.release()
