import numpy as np
import pytest
from helpers.references import angle_deg, sine_height

from impasto import InputError
from impasto.heightfield import decode_normal_map, encode_normal_map, gradient_uv, normals, paper_normals


@pytest.mark.parametrize("flt", ["central", "sobel", "scharr"])
def test_linear_ramp_gives_its_exact_slope(flt):
    rows, cols = 20, 30
    c = np.arange(cols)[None, :].repeat(rows, 0)
    r = np.arange(rows)[:, None].repeat(cols, 1)
    h = 0.01 * c + 0.02 * r  # rises to the right and downwards
    du, dv = gradient_uv(h, flt)
    inner = (slice(1, -1), slice(1, -1))
    np.testing.assert_allclose(du[inner], 0.01 * cols, rtol=1e-5)  # float32 heights
    np.testing.assert_allclose(dv[inner], -0.02 * rows, rtol=1e-5)  # v runs up, rows run down


def test_sine_normals_match_the_analytic_surface():
    h, du, dv = sine_height(192, 256, amplitude=0.5)
    s, a = 0.05, 256 / 192
    n = normals(h, s, "central")
    exact = np.stack([-s * du / a, -s * dv, np.ones_like(du)], -1)
    assert angle_deg(n, exact)[1:-1, 1:-1].max() < 0.3


def test_bump_normals_point_away_from_the_bump_and_paper_ones_do_not():
    y, x = np.mgrid[0:64, 0:64]
    h = np.exp(-((x - 32.0) ** 2 + (y - 32.0) ** 2) / 60.0)
    n = normals(h, 0.1, "central")
    assert n[32, 40, 0] > 0.05  # right flank of the bump faces right (+x)
    assert n[24, 32, 1] > 0.05  # upper flank (smaller row) faces up (+y)
    p = paper_normals(h)
    assert p[32, 40, 0] < -0.05  # the paper's sign flaw: the right flank faces left


def test_normals_scale_with_height_scale_and_flat_is_up():
    assert np.allclose(normals(np.full((8, 8), 0.3), 1.0), [0, 0, 1])
    h, _, _ = sine_height()
    tilt = lambda s: np.degrees(np.arccos(normals(h, s)[..., 2])).mean()  # noqa: E731
    assert tilt(0.01) < tilt(0.05) < tilt(0.2)


def test_normal_map_round_trip_and_conventions():
    h, _, _ = sine_height()
    n = normals(h, 0.1)
    for bits, tol in ((8, 0.5), (16, 0.01)):
        img = encode_normal_map(n, "opengl", bits)
        assert img.dtype == (np.uint8 if bits == 8 else np.uint16)
        assert angle_deg(decode_normal_map(img), n).max() < tol
    gl8, dx8 = encode_normal_map(n, "opengl"), encode_normal_map(n, "directx")
    np.testing.assert_array_equal(gl8[..., [0, 2]], dx8[..., [0, 2]])
    assert np.abs(gl8[..., 1].astype(int) + dx8[..., 1].astype(int) - 255).max() <= 1
    np.testing.assert_allclose(decode_normal_map(dx8, "directx"), decode_normal_map(gl8), atol=0.01)


def test_bad_inputs():
    with pytest.raises(InputError, match="2-D array"):
        normals(np.zeros(5))
    with pytest.raises(InputError, match="NaN"):
        normals(np.array([[0.0, np.nan], [0, 0]]))
    with pytest.raises(InputError, match="normal_filter"):
        normals(np.zeros((4, 4)), normal_filter="laplace")
    with pytest.raises(InputError, match="channels that differ"):
        normals(np.random.default_rng(0).random((4, 4, 3)))


@pytest.mark.parametrize("normal_filter", ["central", "sobel", "scharr", "paper"])
def test_normal_map_in_bands_equals_the_whole_map(monkeypatch, normal_filter):
    import impasto.heightfield as hf

    monkeypatch.setattr(hf, "_NORMAL_MAP_ROWS", 7)  # bands of 7 rows over 50: every seam is crossed
    h = np.random.default_rng(1).random((50, 33)).astype(np.float32)
    for convention, bits in (("opengl", 8), ("directx", 16)):
        whole = hf.encode_normal_map(hf.normals(h, 0.3, normal_filter), convention, bits)
        assert np.array_equal(hf.normal_map(h, 0.3, normal_filter, convention, bits), whole)
