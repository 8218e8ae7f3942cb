"""Exports: every file passes the Khronos glTF Validator, reads back with the right geometry and textures,
and renders in impasto's own renderer as the heightfield does; the texture set is consistent."""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers.files import glb_accessor, glb_json
from PIL import Image

from impasto.cli import main
from impasto.errors import InputError
from impasto.export import ambient_occlusion, export_gltf, roughness_from_shininess
from impasto.heightfield import decode_normal_map, normals, slopes_from_normals
from impasto.io import read_height

trimesh = pytest.importorskip("trimesh")

VALIDATOR = Path(__file__).resolve().parents[1] / "tools" / "gltf-validator"


def validate(path: Path) -> dict:
    """The Khronos validator's report; fails (never skips) when the validator is not installed."""
    node = shutil.which("node")
    if node is None or not (VALIDATOR / "node_modules" / "gltf-validator").is_dir():
        pytest.fail("the Khronos glTF Validator is missing: run `npm ci --prefix tools/gltf-validator` (.ci/run does)")
    p = subprocess.run([node, str(VALIDATOR / "validate.js"), str(path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def assert_valid(path: Path):
    report = validate(path)
    issues = report["issues"]
    bad = [m for m in issues["messages"] if m["severity"] <= 1]  # 0 error, 1 warning
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, bad


@pytest.fixture
def inputs(tmp_path):
    rows, cols = 48, 72
    rng = np.random.default_rng(4)
    painting = rng.integers(0, 255, (rows, cols, 3), dtype=np.uint8)
    v = 1.0 - (np.arange(rows) + 0.5) / rows
    u = (np.arange(cols) + 0.5) / cols
    U, V = np.meshgrid(u, v)
    height = 0.5 + 0.4 * np.sin(2 * np.pi * 2 * U) * np.sin(2 * np.pi * 1.5 * V)
    Image.fromarray(painting).save(tmp_path / "p.png")
    Image.fromarray(np.rint(height * 65535).astype(np.uint16)).save(tmp_path / "h.png")
    return tmp_path / "p.png", tmp_path / "h.png", painting, read_height(tmp_path / "h.png")


def load(path):
    scene = trimesh.load(path)
    (geom,) = scene.geometry.values()
    return geom


@pytest.mark.parametrize("kind", ["glb", "gltf", "flat", "sphere", "cylinder", "torus", "size", "file"])
def test_every_export_passes_the_validator_and_reads_back(inputs, tmp_path, kind):
    p, h, painting, height = inputs
    out = tmp_path / ("painting.gltf" if kind == "gltf" else "painting.glb")
    opts = dict(grid=24, height_scale=0.1)
    if kind == "flat":
        opts["flat"] = True
    if kind in ("sphere", "cylinder", "torus"):
        opts["mesh"] = kind
    if kind == "size":
        opts["size_cm"] = (60.0, 40.0)
    if kind == "file":
        from impasto.mesh import torus

        t = torus(12)
        trimesh.Trimesh(t.positions, t.triangles, visual=trimesh.visual.TextureVisuals(uv=t.uvs), process=False).export(tmp_path / "t.obj")
        opts["mesh"] = str(tmp_path / "t.obj")
    files = export_gltf(p, h, out, **opts)
    assert files[0] == out and all(f.exists() for f in files)
    if kind == "gltf":
        assert sorted(f.name for f in files) == ["painting.bin", "painting.gltf", "painting_basecolor.png", "painting_normal.png"]
    assert_valid(out)
    g = load(out)
    material = g.visual.material
    assert material.baseColorTexture.size == (72, 48) and material.normalTexture.size == (72, 48)
    assert np.array_equal(np.asarray(material.baseColorTexture.convert("RGB")), painting)
    assert material.roughnessFactor == pytest.approx(roughness_from_shininess(32)) and material.metallicFactor == 0
    lo, hi = g.vertices.min(0), g.vertices.max(0)
    if kind in ("glb", "gltf", "flat", "size"):
        assert len(g.vertices) == 25 * 37  # (grid + 1) x (grid * aspect + 1)
        k = 0.4 if kind == "size" else 1.0  # 40 cm tall
        half = (0.30, 0.20) if kind == "size" else (0.75, 0.5)  # 60 x 40 cm, or the 1-unit-tall plane
        assert lo[:2] == pytest.approx([-half[0], -half[1]], abs=1e-6) and hi[:2] == pytest.approx(half, abs=1e-6)
        if kind == "flat":
            assert lo[2] == hi[2] == 0
        else:
            # the relief: 0.1 x the heights at the vertices, within 0.1 x [min, max] of the heightfield
            assert height.min() * 0.1 * k - 1e-6 <= lo[2] and hi[2] <= height.max() * 0.1 * k + 1e-6
            assert hi[2] - lo[2] > 0.06 * k


def test_tangent_frame_and_green_channel_follow_gltf(tmp_path):
    rows, cols = 32, 32
    v = 1.0 - (np.arange(rows) + 0.5) / rows
    ramp = np.repeat(v[:, None], cols, axis=1)  # rises towards the top of the painting
    out = export_gltf(np.full((rows, cols, 3), 128, np.uint8), ramp, tmp_path / "r.glb", grid=8, height_scale=0.2)[0]
    assert_valid(out)
    doc = glb_json(out)
    prim = doc["meshes"][0]["primitives"][0]
    assert set(prim["attributes"]) == {"POSITION", "NORMAL", "TANGENT", "TEXCOORD_0"}
    tangents = glb_accessor(out, doc, prim["attributes"]["TANGENT"])
    assert np.allclose(tangents, [1, 0, 0, 1], atol=1e-6)  # +x, w = +1 on the plane (PITFALLS)
    g = load(out)
    nmap = np.asarray(g.visual.material.normalTexture.convert("RGB"))
    # the surface faces down the slope: n = normalize(0, -0.2 dh/dv, 1) with dh/dv = 1, green = up
    green = (1 - 0.2 / np.sqrt(1.04)) / 2 * 255
    assert np.all(np.abs(nmap[4:-4, 4:-4, 1] - green) <= 1)
    assert abs(nmap[4:-4, 4:-4, 0].astype(float).mean() - 128) < 2


def test_flat_export_renders_like_the_heightfield(gl, inputs, tmp_path):
    from impasto.gl import Renderer
    from impasto.scene import RenderSettings

    p, h, painting, height = inputs
    s = 0.08
    out = export_gltf(p, h, tmp_path / "flat.glb", grid=8, height_scale=s, flat=True)[0]
    g = load(out)
    nmap = np.asarray(g.visual.material.normalTexture.convert("RGB"))
    du, dv = slopes_from_normals(decode_normal_map(nmap), s, aspect=72 / 48)
    settings = RenderSettings(mode="normal", height_scale=s, samples=1, shadows=False, occlusion=False)  # the normals alone
    direct = Renderer(painting, height)
    shipped = Renderer(painting, np.zeros_like(height))
    shipped.relief.use_slopes(du, dv)
    try:
        a, b = direct.render(settings), shipped.render(settings)
    finally:
        direct.release()
        shipped.release()
    diff = np.abs(a.astype(int) - b.astype(int))
    assert diff.mean() < 0.6 and np.percentile(diff, 99) <= 3  # 8-bit normal map quantisation only


def test_bad_input_and_grid_limit(inputs, tmp_path):
    p, h, _, _ = inputs
    with pytest.raises(InputError, match="must end in .glb or .gltf"):
        export_gltf(p, h, tmp_path / "x.obj")
    with pytest.raises(InputError, match="over the export limit of 20,000,000"):
        export_gltf(p, h, tmp_path / "x.glb", grid=8000)
    with pytest.raises(InputError, match="does not exist"):
        export_gltf(tmp_path / "missing.png", h, tmp_path / "x.glb")
    with pytest.raises(InputError, match="does not exist"):  # a folder made for the output goes again on failure
        export_gltf(tmp_path / "missing.png", h, tmp_path / "no" / "x.glb")
    assert not (tmp_path / "no").exists()
    assert not list(tmp_path.glob("x.*")) and not list(tmp_path.glob(".impasto-*"))
    code = main(["export", str(p), str(h), "-o", str(tmp_path / "y.glb"), "--grid", "8000"])
    assert code == 1 and not (tmp_path / "y.glb").exists()


def test_maps_are_consistent(inputs, tmp_path):
    p, h, painting, height = inputs
    out = tmp_path / "maps"
    assert main(["maps", str(p), str(h), "-o", str(out), "--height-scale", "0.1", "--midlevel", "0.5"]) == 0
    names = sorted(f.name for f in out.iterdir())
    assert names == ["README.txt", "ao.png", "basecolor.png", "height.png", "maps.json", "normal_directx.png", "normal_opengl.png"]
    gl_map = np.asarray(Image.open(out / "normal_opengl.png"))
    dx_map = np.asarray(Image.open(out / "normal_directx.png"))
    assert np.array_equal(gl_map[..., [0, 2]], dx_map[..., [0, 2]])
    assert np.all(np.abs(gl_map[..., 1].astype(int) + dx_map[..., 1] - 255) <= 1)
    n = normals(height, 0.1, aspect=72 / 48)
    assert np.abs(decode_normal_map(gl_map) - n).max() < 0.01
    assert np.abs(read_height(out / "height.png") - height).max() < 1e-6
    info = json.loads((out / "maps.json").read_text())
    assert info["height_scale"] == 0.1 and info["midlevel"] == 0.5
    text = (out / "README.txt").read_text()
    for tool in ("Blender", "three.js", "Unity", "Unreal"):
        assert tool in text


def test_ambient_occlusion_known_answers():
    flat = np.full((40, 40), 0.3)
    assert np.allclose(ambient_occlusion(flat, 0.1), 1.0)
    groove = np.ones((40, 40))
    groove[:, 18:22] = 0.0  # a trench 4 px wide, 0.1 units deep (the painting 1 unit = 40 px tall)
    ao = ambient_occlusion(groove, 0.1, radius=0.1)
    assert ao[20, 20] < 0.7 and ao[20, 5] > 0.99  # dark at the bottom of the trench, open far from it
    assert ao[20, 17] == pytest.approx(1.0)  # on the rim nothing rises


def test_bounds_equal_the_height_scale_and_folders_give_theirs(tmp_path):
    rows, cols = 40, 40
    step = np.zeros((rows, cols))
    step[: rows // 2] = 1.0  # the top half 1, the bottom half 0: vertices sample exactly 0 or 1
    folder = tmp_path / "painted"
    folder.mkdir()
    Image.fromarray(np.full((rows, cols, 3), 90, np.uint8)).save(folder / "painting.png")
    Image.fromarray(np.rint(step * 65535).astype(np.uint16)).save(folder / "height.png")
    (folder / "params.json").write_text(json.dumps({"height_scale": 0.037}))
    out = tmp_path / "f.glb"
    assert main(["export", str(folder), "-o", str(out), "--grid", "10"]) == 0
    assert_valid(out)
    g = load(out)
    lo, hi = g.vertices.min(0), g.vertices.max(0)
    assert lo[2] == pytest.approx(0.0, abs=1e-7) and hi[2] == pytest.approx(0.037, abs=1e-7)  # the folder's relief
    assert glb_json(out)["extras"]["impasto"]["height_scale"] == 0.037
    out2 = tmp_path / "g.glb"
    assert main(["export", str(folder), "-o", str(out2), "--grid", "10", "--height-scale", "0.2", "--size-cm", "30,30"]) == 0
    hi2 = load(out2).vertices.max(0)
    assert hi2[2] == pytest.approx(0.2 * 0.3, abs=1e-6)  # 0.2 of a 30 cm tall painting, in metres


def test_vertex_count_known_before_building():
    from impasto.mesh import build_mesh, grid_vertex_count

    for mesh in ("plane", "sphere", "cylinder", "torus"):
        for grid in (3, 17):
            assert grid_vertex_count(mesh, grid, 1.5) == len(build_mesh(mesh, grid, 1.5).positions), (mesh, grid)


def test_build_then_serialise_without_files(tmp_path, monkeypatch):
    """build_gltf makes the document and buffers in memory; glb_bytes and gltf_files give the same
    document (the .gltf names its side files); ExportSettings refuses bad values once, by name."""
    import struct

    from impasto.export import ExportSettings, build_gltf, glb_bytes, gltf_files

    monkeypatch.chdir(tmp_path)
    rng = np.random.default_rng(2)
    painting, height = rng.integers(0, 255, (12, 18, 3), dtype=np.uint8), rng.random((12, 18))
    asset = build_gltf(painting, height, ExportSettings(height_scale=0.1, grid=6))
    glb = glb_bytes(asset)
    n = struct.unpack("<I", glb[12:16])[0]
    doc = json.loads(glb[20:20 + n])
    files = gltf_files(asset, "p.gltf")
    assert set(files) == {"p.gltf", "p.bin", "p_basecolor.png", "p_normal.png"} and list(tmp_path.iterdir()) == []
    text = json.loads(files["p.gltf"])
    assert text["accessors"] == doc["accessors"] and text["meshes"] == doc["meshes"]
    assert [i["uri"] for i in text["images"]] == ["p_basecolor.png", "p_normal.png"]
    assert [i["mimeType"] for i in doc["images"]] == ["image/png"] * 2
    assert doc["extras"]["impasto"]["height_scale"] == 0.1 and doc["extras"]["impasto"]["grid"] == 6
    for bad, words in ((dict(grid=0), "grid must be at least 1"), (dict(normal_filter="paper"), "normal_filter must be one of"),
                       (dict(size_cm=(10, 0)), "size_cm must be greater than 0")):
        with pytest.raises(InputError, match=words):
            ExportSettings(**bad)
    with pytest.raises(InputError, match="needs settings with a height_scale"):
        build_gltf(painting, height, ExportSettings())


def test_a_real_size_of_another_shape_is_refused_and_a_width_alone_keeps_the_shape(inputs, tmp_path, capsys):
    p, h, painting, height = inputs
    rows, cols = painting.shape[:2]
    square = f"60,{60 * 1.3 * rows / cols:g}"
    assert main(["export", str(p), str(h), "-o", str(tmp_path / "sq.glb"), "--grid", "8", "--size-cm", square]) == 1
    err = capsys.readouterr().err
    assert "would be stretched" in err and f"({cols}x{rows})" in err and not (tmp_path / "sq.glb").exists()
    assert main(["export", str(p), str(h), "-o", str(tmp_path / "w.glb"), "--grid", "8", "--height-scale", "0", "--size-cm", "60"]) == 0
    lo, hi = load(tmp_path / "w.glb").vertices.min(0), load(tmp_path / "w.glb").vertices.max(0)
    assert hi[0] - lo[0] == pytest.approx(0.6, abs=1e-6) and hi[1] - lo[1] == pytest.approx(0.6 * rows / cols, abs=1e-6)


def test_maps_into_a_file_name_is_refused(inputs, tmp_path, capsys):
    p, h, _, _ = inputs
    assert main(["maps", str(p), str(h), "-o", str(tmp_path / "maps.zip")]) == 1
    err = capsys.readouterr().err
    assert "names a .zip file, but a folder is written here" in err and not (tmp_path / "maps.zip").exists()
