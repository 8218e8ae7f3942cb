import math

import numpy as np
import pytest

from impasto import Camera, InputError
from impasto.camera import frame_camera
from impasto.mesh import load_mesh, plane, sphere, torus


def _ndc(view, p):
    c = view.view_proj @ np.append(p, 1.0)
    return c[:3] / c[3]


def test_top_view_frames_the_painting_exactly():
    a = 1.5
    v = frame_camera(Camera("top"), (-a / 2, -0.5, 0), (a / 2, 0.5, 0), (300, 200), depth_margin=0.2)
    assert v.orthographic
    np.testing.assert_allclose(_ndc(v, [-a / 2, -0.5, 0])[:2], [-1, -1], atol=1e-12)
    np.testing.assert_allclose(_ndc(v, [a / 2, 0.5, 0])[:2], [1, 1], atol=1e-12)
    # displaced points stay inside the depth range
    assert -1 < _ndc(v, [0, 0, 0.2])[2] < _ndc(v, [0, 0, -0.2])[2] < 1


@pytest.mark.parametrize("preset", ["oblique", "grazing"])
def test_perspective_presets_frame_the_flat_painting_whatever_the_height(preset):
    a = 1.5
    lo, hi = (-a / 2, -0.5, 0), (a / 2, 0.5, 0)
    v1 = frame_camera(Camera(preset), lo, hi, (400, 300), depth_margin=0.01)
    v2 = frame_camera(Camera(preset), lo, hi, (400, 300), depth_margin=0.3)
    corners = [[x, y, 0] for x in (-a / 2, a / 2) for y in (-0.5, 0.5)]
    pts = np.array([_ndc(v1, c)[:2] for c in corners])
    assert np.abs(pts).max() <= 0.93 and np.abs(pts).max() > 0.85
    assert all(np.allclose(_ndc(v1, c)[:2], _ndc(v2, c)[:2]) for c in corners)
    # the painting's top edge appears above its bottom edge
    assert _ndc(v1, [0, 0.5, 0])[1] > _ndc(v1, [0, -0.5, 0])[1]


def test_plane_gradients_and_winding():
    m = plane(2.0, 4)
    np.testing.assert_allclose(m.grad_u, np.tile([0.5, 0, 0], (len(m.uvs), 1)), atol=1e-6)
    np.testing.assert_allclose(m.grad_v, np.tile([0, 1, 0], (len(m.uvs), 1)), atol=1e-6)
    p = m.positions[m.triangles]
    assert (np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0).all()  # counter-clockwise from +z
    assert m.n_triangles == 2 * 4 * 8
    np.testing.assert_allclose(m.bounds[0], [-1, -0.5, 0], atol=1e-6)


@pytest.mark.parametrize("make, rows, cols", [(lambda: sphere(64), 64, 128), (lambda: torus(64), 64, 128)])
def test_primitive_gradients_are_dual_to_the_tangents(make, rows, cols):
    m = make()
    p = m.positions.reshape(rows + 1, cols + 1, 3).astype(np.float64)
    gu = m.grad_u.reshape(rows + 1, cols + 1, 3)[2:-2, 1:-1]
    gv = m.grad_v.reshape(rows + 1, cols + 1, 3)[2:-2, 1:-1]
    # dP/du and dP/dv by central differences over the grid (away from the poles and the seam)
    dpu = (p[2:-2, 2:] - p[2:-2, :-2]) * (cols / 2.0)
    dpv = (p[3:-1, 1:-1] - p[1:-3, 1:-1]) * (rows / 2.0)
    dot = lambda a, b: (a * b).sum(-1)  # noqa: E731
    np.testing.assert_allclose(dot(gu, dpu), 1.0, atol=0.02)
    np.testing.assert_allclose(dot(gv, dpv), 1.0, atol=0.02)
    np.testing.assert_allclose(dot(gu, dpv), 0.0, atol=0.02)
    np.testing.assert_allclose(dot(gv, dpu), 0.0, atol=0.02)
    assert np.abs((m.grad_u * m.normals).sum(1)).max() < 1e-4  # in the tangent plane
    np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1, atol=1e-5)
    faces = m.positions[m.triangles]
    outward = np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0])
    big = np.linalg.norm(outward, axis=1) > 1e-8
    assert ((outward * m.normals[m.triangles].mean(1)).sum(1)[big] > 0).mean() > 0.99  # counter-clockwise from outside


def test_mesh_file_without_uvs_is_refused(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "box.ply"
    trimesh.creation.box().export(path)
    with pytest.raises(InputError, match="no texture coordinates"):
        load_mesh(path)
    with pytest.raises(InputError, match="neither a built-in mesh"):
        load_mesh(tmp_path / "nothing.obj")


def test_mesh_file_with_uvs_is_normalised(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    from impasto.mesh import sphere as make_sphere

    s = make_sphere(12)
    tm = trimesh.Trimesh(s.positions * 7.0 + 3.0, s.triangles, visual=trimesh.visual.TextureVisuals(uv=s.uvs), process=False)
    path = tmp_path / "ball.obj"
    tm.export(path)
    m = load_mesh(path)
    lo, hi = m.bounds
    assert math.isclose(float((hi - lo).max()), 1.0, rel_tol=1e-5)
    np.testing.assert_allclose((lo + hi) / 2, 0, atol=1e-5)
    # smooth normals point outwards on a sphere
    assert ((m.normals * m.positions).sum(1) > 0).mean() > 0.99


def test_mesh_names_and_mesh_files_are_told_apart(tmp_path):
    """A built-in is its exact name (a str); anything else, and any path object, is a file (a Path), so a
    file called "plane" is reached as ./plane, and a settings file round-trips which one it was."""
    from pathlib import Path

    from impasto import RenderSettings
    from impasto.settings_file import load_settings, save_settings

    assert RenderSettings(mesh="plane").mesh == "plane"
    assert RenderSettings(mesh="./plane").mesh == Path("plane")
    assert RenderSettings(mesh=Path("sphere")).mesh == Path("sphere")
    for mesh in ("torus", Path("meshes/bunny.obj")):
        save_settings(tmp_path / "s.json", RenderSettings(mesh=mesh))
        assert load_settings(tmp_path / "s.json").mesh == mesh


def test_a_loaded_mesh_has_the_gradients_of_its_surface(tmp_path):
    """The texture-coordinate gradients of a mesh read from a file are those of the surface (the built-in
    sphere's, exported and read back), not scaled by its faces' areas and count (they were: a sum)."""
    import numpy as np
    import pytest

    trimesh = pytest.importorskip("trimesh")
    from impasto.mesh import load_mesh, sphere

    s = sphere(24)
    trimesh.Trimesh(s.positions, s.triangles, visual=trimesh.visual.TextureVisuals(uv=s.uvs), process=False).export(tmp_path / "s.obj")
    m = load_mesh(tmp_path / "s.obj")
    scale = np.abs(m.positions).max() / np.abs(s.positions).max()  # load_mesh rescales to a unit box
    inner = (s.uvs[:, 1] > 0.15) & (s.uvs[:, 1] < 0.85) & (s.uvs[:, 0] > 0.05) & (s.uvs[:, 0] < 0.95)
    assert len(m.positions) == len(s.positions)
    for ours, built in ((m.grad_u, s.grad_u), (m.grad_v, s.grad_v)):
        ratio = np.linalg.norm(ours[inner], axis=1) * scale / np.linalg.norm(built[inner], axis=1)
        assert np.median(ratio) == pytest.approx(1.0, abs=0.05) and np.percentile(np.abs(ratio - 1), 95) < 0.15
