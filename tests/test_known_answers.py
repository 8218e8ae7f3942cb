"""Known answers that a plausible slip in a shader, a normal formula or an export would change.

Each test here fails on one small edit that leaves the rest of the suite green: the Sobel or Scharr
weights of the GLSL stencils, Blinn-Phong's half vector, the sign of a slope in the displaced mesh's
vertex normals, the midlevel (renderer and glTF positions), the back-face normal flip, the glTF tangent
handedness of a mirrored UV mapping.
"""

import numpy as np
import pytest
from helpers.files import glb_accessor, glb_json, square_obj
from helpers.references import angle_deg, sine_height, srgb_decode, srgb_encode

from impasto import Camera, Light, Material, RenderSettings
from impasto.heightfield import NORMAL_FILTERS
from impasto.heightfield import normals as np_normals


def _shown_normals(img):
    """The shading normal a ``shading="normals"`` image shows, (H, W, 3), from its (n + 1) / 2 colours."""
    return img.astype(np.float64) / 255 * 2 - 1


def _rough_height(rows=48, cols=64):
    """A heightfield whose slopes differ between every pair of filters: a sum of a few bumps and
    ridges at the scale of the 3x3 stencils, not separable, with no symmetry a weight could hide in."""
    y, x = np.mgrid[0:rows, 0:cols].astype(np.float64)
    h = (0.5 + 0.2 * np.sin(x * 0.9 + 0.3 * y) * np.cos(y * 0.7 - 0.2 * x) + 0.15 * np.sin(1.7 * x - 1.3 * y)
         + 0.1 * np.cos(2.1 * y + 0.4 * x))
    return ((h - h.min()) / (h.max() - h.min())).astype(np.float32)


def test_gpu_normals_match_numpy_for_every_filter(renderer):
    """Every normal filter's GLSL stencil gives the NumPy reference's normals (the paper's formula
    included), and the filters differ from each other by far more than the tolerance, so a changed weight
    is caught."""
    h = _rough_height()
    s = 0.02
    r = renderer(np.full(h.shape + (3,), 128, np.uint8), h)
    reference = {f: np_normals(h, s, f) for f in NORMAL_FILTERS}
    inner = (slice(2, -2), slice(2, -2))
    for f in NORMAL_FILTERS:
        img = r.render(RenderSettings(mode="normal", shading="normals", normal_filter=f, height_scale=s, samples=1))
        err = angle_deg(_shown_normals(img), reference[f])[inner]
        assert np.percentile(err, 99) < 0.8, f
        for other in NORMAL_FILTERS:
            if other != f:  # the picture tells the filters apart
                assert np.median(angle_deg(reference[other], reference[f])[inner]) > 3 * np.percentile(err, 99), (f, other)


def test_specular_uses_the_half_vector(renderer):
    """A flat surface seen from straight above under a light 60 degrees up: N.L = sin 60 and
    N.H = cos 15 (H halfway between L and the eye), so spec = cos(15)^s; with L in place of H it
    would be sin(60)^s, ten times less at s = 32."""
    r = renderer(np.full((16, 16, 3), 255, np.uint8), np.zeros((16, 16), np.float32))
    el = np.radians(60.0)
    light = Light.directional((np.cos(el), 0.0, np.sin(el)))
    mat = Material(ambient=0.0, diffuse=(0.2, 0.2, 0.2), specular=(0.6, 0.6, 0.6), shininess=32, blend=0.0, unpainted=1.0)
    img = r.render(RenderSettings(mode="normal", material=mat, light=light, samples=1))
    n_dot_l = np.sin(el)
    n_dot_h = np.cos(np.radians(15.0))
    expected = srgb_encode(0.2 * n_dot_l + 0.6 * n_dot_h ** 32) * 255
    assert np.abs(img.astype(float) - expected).max() <= 1.0
    wrong = srgb_encode(0.2 * n_dot_l + 0.6 * n_dot_l ** 32) * 255
    assert abs(expected - wrong) > 20  # the two formulas are far apart here


@pytest.mark.parametrize("mode", ["texture", "normal", "both"])
def test_no_highlight_on_a_face_turned_away_from_the_light(renderer, mode):
    """A light just below the painting's plane: N.L < 0 everywhere, yet N.H = 0.15 > 0 for the eye straight
    above, so a highlight computed without the paper's N.L > 0 guard would add 0.6 * 0.15 (shininess 1)
    where there must be only the ambient term."""
    r = renderer(np.full((16, 16, 3), 255, np.uint8), np.zeros((16, 16), np.float32))
    light = Light.directional((0.0, 0.99, -0.14))  # 8 degrees below the plane, from the top of the painting
    mat = Material(ambient=0.1, diffuse=(1.0, 1.0, 1.0), specular=(0.6, 0.6, 0.6), shininess=1, blend=0.0, unpainted=1.0)
    img = r.render(RenderSettings(mode=mode, material=mat, light=light, samples=1, shadows=False, occlusion=False))
    assert np.abs(img.astype(float) - srgb_encode(0.1) * 255).max() <= 1.0
    above = r.render(RenderSettings(mode=mode, material=mat, light=Light.directional((0.0, 0.99, 0.14)), samples=1,
                                    shadows=False, occlusion=False))  # the same light mirrored above: lit, with a highlight
    assert above.astype(float).min() > srgb_encode(0.1 + 0.14 + 0.6 * 0.5) * 255 - 2


def test_displaced_vertex_normals_follow_the_analytic_surface(renderer):
    """``displacement`` shades with the displaced grid's own vertex normals: seen from the top they are
    the analytic normal of the sine surface (to the grid's resolution), the sign of both slopes included."""
    rows, cols = 96, 128
    h, du, dv = sine_height(rows, cols, amplitude=0.5)
    s = 0.04
    r = renderer(np.full((rows, cols, 3), 128, np.uint8), h.astype(np.float32))
    img = r.render(RenderSettings(mode="displacement", shading="normals", height_scale=s, samples=1, grid=rows))
    a = cols / rows
    exact = np.stack([-s * du / a, -s * dv, np.ones_like(du)], -1)
    inner = (slice(3, -3), slice(3, -3))
    err = angle_deg(_shown_normals(img), exact)[inner]
    assert np.percentile(err, 99) < 1.5
    for flip in ((1, -1, 1), (-1, 1, 1)):  # one slope's sign flipped would be this far off
        assert np.median(angle_deg(exact * flip, exact)[inner]) > 5 * np.percentile(err, 99)


def test_midlevel_is_the_height_that_stays_on_the_surface(renderer):
    """A constant heightfield at the midlevel is not displaced at all: the grazing view of ``both`` is the
    undisplaced ``normal`` view; at midlevel 0 the same heights lift the surface and the view changes."""
    r = renderer(np.full((32, 48, 3), 180, np.uint8), np.full((32, 48), 0.5, np.float32))
    base = RenderSettings(camera=Camera("grazing"), height_scale=0.3, samples=1, size=(160, 120),
                          background=(0.0, 0.0, 0.0))
    flat = r.render(base.replace(mode="normal"))
    at_mid = r.render(base.replace(mode="both", midlevel=0.5))
    lifted = r.render(base.replace(mode="both", midlevel=0.0))
    assert np.abs(at_mid.astype(int) - flat.astype(int)).max() <= 1
    rows = lambda img: np.nonzero(img.max(axis=(1, 2)) > 0)[0]  # noqa: E731
    assert rows(lifted).min() < rows(flat).min() - 5  # lifted by 0.15 units: its far edge rises in the image


def test_back_faces_are_lit_by_their_own_side(renderer):
    """Seen from below, the plane's back face turns its normal towards the eye: a light from below lights
    it with N.L of the flipped normal (without the flip it would get ambient alone)."""
    grey = 200
    r = renderer(np.full((16, 16, 3), grey, np.uint8), np.zeros((16, 16), np.float32))
    mat = Material(ambient=0.1, diffuse=(1, 1, 1), specular=(0, 0, 0))
    settings = RenderSettings(mode="normal", material=mat, light=Light.directional((0, 0, -1)), samples=1,
                              camera=Camera("oblique", elevation=-60), size=(64, 64), background=(0.0, 0.0, 0.0))
    img = r.render(settings).astype(float)
    centre = img[28:36, 28:36]
    expected = srgb_encode(min(1.0, (1.0 + 0.1) * srgb_decode(grey / 255))) * 255
    assert np.abs(centre - expected).max() <= 1.0
    unflipped = srgb_encode(0.1 * srgb_decode(grey / 255)) * 255
    assert expected - unflipped > 100


@pytest.mark.parametrize("mirror, w", [(False, 1.0), (True, -1.0)])
def test_gltf_tangent_handedness_follows_the_uv_mapping(tmp_path, mirror, w):
    """glTF's bitangent is cross(N, T) * w: a UV mapping mirrored in u must export w = -1 (tangent -x)."""
    pytest.importorskip("trimesh")

    from impasto.export import export_gltf

    mesh = square_obj(tmp_path / ("mirrored.obj" if mirror else "plain.obj"), mirror)
    out = export_gltf(np.full((8, 8, 3), 128, np.uint8), np.zeros((8, 8)), tmp_path / "m.glb", mesh=str(mesh),
                      height_scale=0.0)[0]
    doc = glb_json(out)
    prim = doc["meshes"][0]["primitives"][0]
    tangents = glb_accessor(out, doc, prim["attributes"]["TANGENT"])
    assert np.allclose(tangents[:, 3], w)
    assert np.allclose(tangents[:, 0], 1.0 if not mirror else -1.0, atol=1e-5)  # T = dP/du


def test_gltf_positions_keep_the_midlevel_on_the_surface(tmp_path):
    """Exported positions are displaced by height_scale * (h - midlevel) along the normal."""

    from impasto.export import export_gltf

    h = np.linspace(0.0, 1.0, 8 * 8).reshape(8, 8)
    out = export_gltf(np.full((8, 8, 3), 128, np.uint8), h, tmp_path / "mid.glb", grid=7, height_scale=0.5,
                      midlevel=0.25)[0]
    doc = glb_json(out)
    z = glb_accessor(out, doc, doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"])[:, 2]
    assert z.min() == pytest.approx(0.5 * (0.0 - 0.25), abs=1e-6)
    assert z.max() == pytest.approx(0.5 * (1.0 - 0.25), abs=1e-6)


def test_a_fresh_brush_equals_the_cached_one_and_callers_get_copies():
    """The cached brush is what the maker makes (called past the cache), and a caller's change to its copy
    reaches neither the cache nor the next caller."""
    import inspect

    from impasto.painter import brush as brush_module

    seed = inspect.signature(brush_module.brush_textures).parameters["seed"].default
    shape = (brush_module.BRUSH_VARIANTS, tuple(brush_module.BRUSH_SHAPE))
    cached = brush_module.brush_textures("bristle")
    fresh = brush_module._brush_textures.__wrapped__("bristle", *shape, seed)
    assert cached is not fresh and np.array_equal(cached, fresh)
    cached[...] = 0
    assert np.array_equal(brush_module.brush_textures("bristle"), fresh)
    other = brush_module._brush_textures.__wrapped__("bristle", *shape, seed + 1)
    assert not np.array_equal(other, fresh)  # the seed matters: the comparison above can fail
