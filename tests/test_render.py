"""Renderer tests on Mesa llvmpipe: analytic values first, then whole-image effects the paper describes."""

import math

import numpy as np
import pytest
from helpers.references import angle_deg, sine_height, srgb_decode, srgb_encode

import impasto
from impasto import Camera, InputError, Light, Material, RenderSettings
from impasto.heightfield import normals as np_normals

BLACK = (0.0, 0.0, 0.0)


def test_flat_heightfield_gives_exactly_the_lambert_value(renderer):
    grey = 150
    r = renderer(np.full((24, 32, 3), grey, np.uint8), np.full((24, 32), 0.4, np.float32))
    light = (0.3, -0.2, 0.8)
    L = np.array(light) / np.linalg.norm(light)
    mat = Material(ambient=0.1, diffuse=(0.9, 0.9, 0.9), specular=(0, 0, 0), shininess=10, blend=1)
    expected = srgb_encode(0.9 * (L[2] + 0.1) * srgb_decode(grey / 255)) * 255
    for mode in ("texture", "normal", "displacement", "both"):
        img = r.render(RenderSettings(mode=mode, material=mat, light=Light.directional(light), samples=1, height_scale=0.2))
        assert np.abs(img.astype(float) - expected).max() <= 1.0, mode


def test_specular_and_blend_follow_the_paper(renderer):
    r = renderer(np.full((16, 16, 3), 60, np.uint8), np.zeros((16, 16), np.float32))
    # light and eye straight above: N.H = 1, spec = 1
    mat = Material(ambient=0.0, diffuse=(0.5, 0.5, 0.5), specular=(0.2, 0.2, 0.2), shininess=50, blend=0.0, unpainted=1.0)
    img = r.render(RenderSettings(mode="normal", material=mat, light=Light.directional((0, 0, 1)), samples=1))
    expected = srgb_encode(0.5 * 1.0 * 1.0 + 0.2) * 255  # blend 0: decal replaced by the unpainted white
    assert np.abs(img.astype(float) - expected).max() <= 1.0


def test_sine_heightfield_shader_normals_match_numpy_and_analytic(renderer):
    h, du, dv = sine_height(96, 128, amplitude=0.5)
    s = 0.04
    r = renderer(np.full((96, 128, 3), 128, np.uint8), h.astype(np.float32))
    for mode in ("normal", "both"):
        img = r.render(RenderSettings(mode=mode, shading="normals", height_scale=s, samples=1))
        shader = img.astype(np.float64) / 255 * 2 - 1
        reference = np_normals(h, s, "central")
        a = 128 / 96
        exact = np.stack([-s * du / a, -s * dv, np.ones_like(du)], -1)
        inner = (slice(2, -2), slice(2, -2))
        assert np.percentile(angle_deg(shader, reference)[inner], 99) < 1.0, mode
        assert np.percentile(angle_deg(shader, exact)[inner], 99) < 1.2, mode


def test_top_view_of_both_equals_normal(renderer):
    h, _, _ = sine_height(64, 96)
    rng = np.random.default_rng(4)
    r = renderer(rng.integers(0, 256, (64, 96, 3)).astype(np.uint8), h.astype(np.float32))
    a = r.render(RenderSettings(mode="normal", height_scale=0.1, samples=1))
    b = r.render(RenderSettings(mode="both", height_scale=0.1, samples=1))
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 1
    # ...while displacement (vertex normals) shades differently from pixel normals
    c = r.render(RenderSettings(mode="displacement", height_scale=0.1, samples=1, grid=8))
    assert np.abs(a.astype(int) - c.astype(int)).mean() > 2


def test_top_view_is_pixel_exact(renderer):
    painting = np.zeros((20, 30, 3), np.uint8)
    painting[3, 5] = (255, 0, 0)
    painting[17, 22] = (0, 255, 0)
    r = renderer(painting, np.zeros((20, 30), np.float32))
    mat = Material(ambient=0.0, diffuse=(1, 1, 1), specular=(0, 0, 0))
    img = r.render(RenderSettings(mode="texture", material=mat, light=Light.directional((0, 0, 1)), samples=1))
    np.testing.assert_array_equal(img, painting)


def _coverage_above(img, row):
    return int((np.abs(img[:row].astype(int)).sum(-1) > 0).sum())


def test_grazing_silhouette_grows_with_height_scale_only_when_displaced(renderer):
    rng = np.random.default_rng(5)
    h = rng.random((64, 96)).astype(np.float32)
    r = renderer(np.full((64, 96, 3), 200, np.uint8), h)
    size = (240, 160)
    base = RenderSettings(size=size, samples=1, background=BLACK, camera=Camera("grazing"))
    flat = r.render(base.replace(mode="texture"))
    rows = np.nonzero(flat.sum(-1).sum(-1))[0]
    top = int(rows.min())  # the flat painting's far edge
    counts = {}
    for mode in ("normal", "displacement", "both"):
        counts[mode] = [_coverage_above(r.render(base.replace(mode=mode, height_scale=s)), top) for s in (0.02, 0.06, 0.12)]
    assert counts["normal"] == [0, 0, 0]
    for mode in ("displacement", "both"):
        c = counts[mode]
        assert 0 < c[0] < c[1] < c[2], (mode, c)


def test_a_renderer_frames_each_height_scale_as_a_fresh_one_does(renderer):
    """The views a renderer keeps follow the height scale (its depth range grows with the relief): a
    tall relief drawn after a low one at the same camera is the picture a fresh renderer draws of it."""
    h = np.random.default_rng(6).random((64, 96)).astype(np.float32)
    painting = np.full((64, 96, 3), 200, np.uint8)
    kept, fresh = renderer(painting, h), renderer(painting, h)
    base = RenderSettings(size=(240, 160), samples=1, background=BLACK, camera=Camera("grazing", distance=1.2),
                          mode="displacement", shadows=False, occlusion=False)
    kept.render(base.replace(height_scale=0.01))
    tall = base.replace(height_scale=0.6)
    assert np.array_equal(kept.render(tall), fresh.render(tall))


def test_16bit_heights_shade_smoother_than_8bit(renderer):
    rows, cols = 128, 128
    y, x = np.mgrid[0:rows, 0:cols]
    h = (0.5 + 0.05 * np.sin(x / 20.0) + 0.04 * np.cos(y / 17.0))  # gentle: 8 bits shows terraces
    s = 1.5
    exact = np_normals(h, s)
    errors = {}
    for bits, q in ((8, 255), (16, 65535)):
        hq = (np.rint(h * q) / q).astype(np.float32)
        r = renderer(np.full((rows, cols, 3), 128, np.uint8), hq)
        img = r.render(RenderSettings(mode="normal", shading="normals", height_scale=s, samples=1))
        errors[bits] = float(np.percentile(angle_deg(img.astype(float) / 255 * 2 - 1, exact)[2:-2, 2:-2], 95))
    assert errors[16] < 1.0
    assert errors[8] > 2 * errors[16]


def test_wireframe_overlay_and_only(renderer):
    r = renderer(np.full((32, 48, 3), 230, np.uint8), np.zeros((32, 48), np.float32))
    base = RenderSettings(size=(192, 128), samples=1, grid=4, camera=Camera("top"))
    plain = r.render(base)
    over = r.render(base.replace(wireframe="overlay"))
    only = r.render(base.replace(wireframe="only", background=(1.0, 1.0, 1.0)))
    dark = lambda im: (im.sum(-1) < 60).mean()  # noqa: E731
    assert dark(plain) == 0
    assert 0.01 < dark(over) < 0.5  # the lines, not the surface
    assert 0.01 < dark(only) < 0.5 and (only.sum(-1) == 765).mean() > 0.5  # lines on the white background
    # the grid of 4 segments draws lines at the quarter heights
    assert (over[32, :, 0] < 60).mean() > 0.8 and (over[48, :, 0] < 60).mean() < 0.2


def test_point_light_above_the_centre_lights_the_centre_most(renderer):
    r = renderer(np.full((40, 40, 3), 180, np.uint8), np.zeros((40, 40), np.float32))
    img = r.render(RenderSettings(mode="normal", light=Light.point((0, 0, 0.5)), samples=1,
                                  material=Material(specular=(0, 0, 0))))
    lum = img.astype(float).sum(-1)
    assert lum[20, 20] > lum[2, 2] + 20 and lum[20, 20] >= lum.max() - 3


def test_paper_filter_flips_the_relief(renderer):
    y, x = np.mgrid[0:64, 0:64]
    h = np.exp(-((x - 32.0) ** 2 + (y - 32.0) ** 2) / 80.0).astype(np.float32)
    r = renderer(np.full((64, 64, 3), 180, np.uint8), h)
    light = Light.directional((-1, 0, 0.6))  # from the left
    mat = Material(specular=(0, 0, 0), ambient=0.0)
    ours = r.render(RenderSettings(mode="normal", light=light, material=mat, height_scale=0.2, samples=1)).astype(float)
    paper = r.render(RenderSettings(mode="normal", light=light, material=mat, normal_filter="paper", samples=1)).astype(float)
    assert ours[32, 26].sum() > ours[32, 38].sum()  # left flank faces the light
    assert paper[32, 26].sum() < paper[32, 38].sum()  # the paper's sign flaw turns it into a dent


@pytest.mark.parametrize("mesh", ["sphere", "cylinder", "torus"])
def test_builtin_meshes_render_their_shape(renderer, mesh):
    r = renderer(np.full((32, 64, 3), 200, np.uint8), np.zeros((32, 64), np.float32))
    img = r.render(RenderSettings(mesh=mesh, mode="both", size=(128, 128), samples=1, background=BLACK, grid=32))
    covered = img.sum(-1) > 0
    rows = covered.sum(1)
    if mesh == "sphere":  # a disc filling the frame: pi / 4 of it
        assert abs(covered.mean() - math.pi / 4) < 0.03
    elif mesh == "cylinder":  # seen from the top camera, side on: a rectangle, every covered row as wide
        widths = rows[rows > 0]
        assert widths.max() - widths.min() <= 2 and covered.mean() > 0.2
    else:  # the torus' hole faces the camera: an annulus of radii 0.2 and 0.5 in a frame 1 unit wide
        assert not covered[60:68, 60:68].any() and covered[64, 5:20].all()
        assert abs(covered.mean() - math.pi * (0.5**2 - 0.2**2)) < 0.03


def test_mesh_file_renders_like_the_builtin(renderer, tmp_path):
    trimesh = pytest.importorskip("trimesh")
    from impasto.mesh import sphere

    s = sphere(24)
    trimesh.Trimesh(s.positions, s.triangles, visual=trimesh.visual.TextureVisuals(uv=s.uvs), process=False).export(tmp_path / "s.obj")
    r = renderer(np.full((32, 64, 3), 200, np.uint8), np.zeros((32, 64), np.float32))
    base = RenderSettings(mode="texture", size=(96, 96), samples=1, background=BLACK)
    a = r.render(base.replace(mesh="sphere", grid=24))
    b = r.render(base.replace(mesh=str(tmp_path / "s.obj")))
    assert np.abs(a.astype(int) - b.astype(int)).mean() < 2


def test_decal_and_heightfield_may_differ_in_size(renderer):
    # a 48x64 heightfield under a 96x128 painting: the normals follow the heightfield, stretched over it
    h, du, dv = sine_height(48, 64, amplitude=0.5)
    s = 0.03
    r = renderer(np.full((96, 128, 3), 128, np.uint8), h.astype(np.float32))
    img = r.render(RenderSettings(mode="both", shading="normals", height_scale=s, samples=1))
    assert img.shape == (96, 128, 3)
    # analytic slope at the output pixels' texture coordinates (same aspect, 128/96 = 64/48)
    from helpers.references import sine_height as sh

    _, du2, dv2 = sh(96, 128, amplitude=0.5)
    a = 128 / 96
    exact = np.stack([-s * du2 / a, -s * dv2, np.ones_like(du2)], -1)
    assert np.percentile(angle_deg(img.astype(float) / 255 * 2 - 1, exact)[4:-4, 4:-4], 95) < 1.5


def test_multisampling_smooths_edges(renderer):
    r = renderer(np.full((16, 16, 3), 255, np.uint8), np.zeros((16, 16), np.float32))
    base = RenderSettings(mode="texture", size=(64, 64), background=BLACK, camera=Camera("top", azimuth=-70),
                          material=Material(specular=(0, 0, 0), ambient=1.0))
    one = r.render(base.replace(samples=1))
    four = r.render(base.replace(samples=4))
    levels = lambda im: len(np.unique(im[..., 0]))  # noqa: E731
    assert levels(one) <= 3 < levels(four)


def test_api_render_and_bad_inputs(gl, tmp_path):
    img = impasto.render(np.full((8, 12, 3), 99, np.uint8), np.zeros((8, 12)), mode="texture", samples=1)
    assert img.shape == (8, 12, 3) and img.dtype == np.uint8
    with pytest.raises(InputError, match="mode must be one of"):
        impasto.render(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8)), mode="bump")
    with pytest.raises(InputError, match="size must be positive"):
        impasto.render(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8)), size=(-5, 3))
    with pytest.raises(InputError, match="NaN"):
        impasto.render(np.zeros((8, 8, 3), np.uint8), np.full((8, 8), np.nan))
    with pytest.raises(InputError, match="must not be empty"):
        impasto.render(np.zeros((0, 8, 3), np.uint8), np.zeros((8, 8)))
    with pytest.raises(InputError, match="unknown render option"):
        impasto.render(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8)), colour="red")
    with pytest.raises(InputError, match="one light"):
        impasto.render(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8)), light_dir=(0, 0, 1), light_pos=(0, 0, 1))


def test_renderer_keeps_only_recent_meshes_and_targets(gl):
    """A viewer's grid slider and window resizes ask for many meshes and sizes: the renderer keeps a few."""
    from impasto.gl import Renderer
    from impasto.gl.recent import KEEP_RECENT
    from impasto.scene import Camera, RenderSettings

    r = Renderer(np.full((16, 16, 3), 100, np.uint8), np.zeros((16, 16)))
    try:
        for grid in range(1, 12):
            for size in ((8 + grid, 8), (9, 9)):
                img = r.render(RenderSettings(grid=grid, size=size, samples=1, mode="texture", camera=Camera("oblique")))
                assert img.shape == (size[1], size[0], 3)
        assert len(r._meshes) == KEEP_RECENT and len(r._targets) <= KEEP_RECENT
        assert r.has_mesh(RenderSettings(grid=11)) and not r.has_mesh(RenderSettings(grid=1))
        assert r._targets and ((9, 9), 0) in r._targets  # the size used all along stayed
    finally:
        r.release()


def test_a_view_the_painting_fills_straight_down_is_drawn_single_sampled(gl):
    """Multisampling smooths edges, and a straight-down view that the flat plane fills edge to edge has
    none but the diagonal its two triangles share: it is drawn with one sample (the same picture as
    --samples 1), while every view that shows an edge keeps its samples."""
    from impasto.gl import Renderer
    from impasto.scene import Camera, RenderSettings

    h, _, _ = sine_height(60, 90)
    painting = np.random.default_rng(2).integers(0, 256, (60, 90, 3), dtype=np.uint8)
    r = Renderer(painting, h)
    try:
        s = RenderSettings(height_scale=0.05)
        for size, camera in (((90, 60), Camera("top")), ((45, 30), Camera("top")), ((90, 90), Camera("top", zoom=1.5))):
            view = s.replace(camera=camera, size=size)
            assert r.edgeless(view, size), (size, camera)
            assert np.array_equal(r.render(view), r.render(view.replace(samples=1)))
        # the background shows (another shape, zoomed out by half a pixel, turned), or the view is
        # not straight down: its edges are smoothed, and the picture differs from one sample's
        for size, camera in (((91, 60), Camera("top")), ((90, 60), Camera("top", zoom=0.995)),
                             ((90, 60), Camera("top", azimuth=-80.0, zoom=1.2)), ((90, 60), Camera("oblique"))):
            view = s.replace(camera=camera, size=size)
            assert not r.edgeless(view, size), (size, camera)
            assert not np.array_equal(r.render(view), r.render(view.replace(samples=1))), (size, camera)
    finally:
        r.release()


def test_a_straight_down_view_draws_the_same_without_the_grid(gl):
    """The top view under a directional light needs neither the displaced grid nor mipmaps: the fast path
    (two triangles, level 0) gives the grid's picture but for float rounding, and other views keep both."""
    from impasto.gl import Renderer
    from impasto.scene import Camera, Light, RenderSettings

    h, _, _ = sine_height(96, 128)
    rng = np.random.default_rng(5)
    painting = rng.integers(0, 256, (96, 128, 3), dtype=np.uint8)
    r = Renderer(painting, h)
    try:
        modes = ("both", "normal", "texture")
        settings = {m: RenderSettings(mode=m, height_scale=0.08, light=Light.raking(135, 25)) for m in modes}
        fast = {m: r.render(s) for m, s in settings.items()}
        assert list(r._meshes) == [("plane", 1)] and r._no_mipmaps  # neither the grid nor mipmaps were made
        for mode, s in settings.items():
            assert Renderer.flat_equivalent(s).grid == 1
            # the same picture through the grid: a view a hair off straight down leaves the fast path
            grid = r.render(s.replace(camera=Camera("top", elevation=89.999999)))
            diff = np.abs(fast[mode].astype(int) - grid)
            assert diff.max() <= 1 and (diff > 0).mean() < 0.005, mode
        for s in (RenderSettings(mode="displacement"), RenderSettings(light=Light.point((0, 0, 2))),
                  RenderSettings(camera=Camera("oblique")), RenderSettings(wireframe="overlay")):
            assert Renderer.flat_equivalent(s) is s
    finally:
        r.release()
