"""Settings files: what the viewer saves is what 'impasto render --settings' reads."""

import numpy as np
import pytest
from PIL import Image

from impasto.cli import main
from impasto.errors import InputError
from impasto.scene import Camera, Light, Material, RenderSettings
from impasto.settings_file import load_settings, save_settings, settings_from_dict, settings_to_dict

ODD = RenderSettings(
    mode="displacement", height_scale=0.12, midlevel=0.25, normal_filter="sobel", grid=17, mesh="torus",
    size=(64, 40), samples=2, wireframe="overlay", background=(0.5, 0.25, 0.0), shading="normals",
    material=Material(ambient=0.1, diffuse=(0.9, 0.8, 0.7), specular=(0.5, 0.5, 0.5), shininess=12, blend=0.3),
    light=Light.point((0.3, -0.2, 1.5)),
    camera=Camera("grazing", azimuth=-60, elevation=25, distance=3.0, fov=40, pan=(0.1, -0.2)),
)


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_round_trip_keeps_every_setting(tmp_path, suffix):
    for s in (RenderSettings(), ODD):
        path = save_settings(tmp_path / f"s{suffix}", s)
        assert load_settings(path) == s
    assert settings_from_dict(settings_to_dict(ODD)) == ODD


def test_partial_files_keep_defaults_and_bad_files_are_named(tmp_path):
    (tmp_path / "a.toml").write_text('mode = "normal"\n[camera]\npreset = "oblique"\n')
    s = load_settings(tmp_path / "a.toml")
    assert s == RenderSettings(mode="normal", camera=Camera("oblique"))
    cases = {
        "b.toml": ('mode = "cubism"\n', "mode must be one of"),
        "c.json": ('{"height_scal": 1}', "unknown setting(s) height_scal"),
        "d.json": ('{"camera": {"preset": "top", "zom": 2}}', "[camera] has unknown setting(s) zom"),
        "e.toml": ("mode = \n", "is not valid TOML"),
        "f.json": ('{"camera": 3}', "[camera] must be a table"),
    }
    for name, (text, message) in cases.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(InputError) as exc:
            load_settings(tmp_path / name)
        assert message in str(exc.value) and name in str(exc.value)
    with pytest.raises(InputError, match="must end in .json or .toml"):
        save_settings(tmp_path / "s.yaml", ODD)
    with pytest.raises(InputError, match="does not exist"):
        load_settings(tmp_path / "missing.json")


def test_render_with_settings_reproduces_and_options_override(gl, tmp_path):
    rng = np.random.default_rng(0)
    Image.fromarray(rng.integers(0, 255, (24, 32, 3), dtype=np.uint8)).save(tmp_path / "p.png")
    Image.fromarray((rng.random((24, 32)) * 255).astype(np.uint8)).save(tmp_path / "h.png")
    p, h = str(tmp_path / "p.png"), str(tmp_path / "h.png")
    args = ["--mode", "both", "--camera", "oblique", "--height-scale", "0.1", "--light-azimuth", "200",
            "--light-elevation", "30", "--samples", "1", "--size", "48x32", "--shininess", "8"]
    assert main(["render", p, h, "-o", str(tmp_path / "a.png"), *args, "--save-settings", str(tmp_path / "seen.toml")]) == 0
    assert main(["render", p, h, "-o", str(tmp_path / "b.png"), "--settings", str(tmp_path / "seen.toml")]) == 0
    a, b = (np.asarray(Image.open(tmp_path / f)) for f in ("a.png", "b.png"))
    assert np.array_equal(a, b)
    assert main(["render", p, h, "-o", str(tmp_path / "c.png"), "--settings", str(tmp_path / "seen.toml"), "--mode", "texture"]) == 0
    c = np.asarray(Image.open(tmp_path / "c.png"))
    assert c.shape == a.shape and not np.array_equal(a, c)
    assert load_settings(tmp_path / "seen.toml").light.direction[2] == pytest.approx(0.5)  # sin 30 deg
