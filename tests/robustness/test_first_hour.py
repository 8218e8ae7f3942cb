"""What a new user meets in the first hour: options typed as people type them, the relief a painting
was made with, warnings for likely mistakes, and help that tells the truth."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
import pytest
from _make import heights, photo
from PIL import Image

from impasto.cli import build_parser, main

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.usefixtures("gl_context")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("first")
    assert main(["paint", str(photo(root / "photo.png", size=(48, 36))), "-o", str(root / "d")]) == 0
    return root / "d"


def _read(path):
    return np.asarray(Image.open(path))


def test_negative_vectors_as_users_type_them(folder, tmp_path):
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert main(["render", str(folder), "-o", str(a), "--light-dir", "-1,0,1"]) == 0
    assert main(["render", str(folder), "-o", str(b), "--light-dir=-1,0,1"]) == 0
    assert (_read(a) == _read(b)).all()
    assert main(["render", str(folder), "-o", str(a), "--light-pos", "-1,-1,2", "--azimuth", "-1e1", "--samples", "1"]) == 0
    assert main(["render", str(folder), "-o", str(a), "--light-azimuth", "-30", "--background", "-0,0,0"]) == 0
    assert main(["export", str(folder), "-o", str(tmp_path / "x.glb"), "--midlevel", "-0.5", "--size-cm", "32,24"]) == 0


def test_the_relief_does_not_depend_on_how_the_painting_is_given(folder, tmp_path, capsys):
    scale = json.loads((folder / "params.json").read_text())["height_scale"]
    assert main(["render", str(folder), "-o", str(tmp_path / "a.png"), "--camera", "grazing"]) == 0
    assert main(["render", str(folder / "painting.png"), str(folder / "height.png"), "-o", str(tmp_path / "b.png"),
                 "--camera", "grazing"]) == 0
    err = capsys.readouterr().err
    assert f"height scale {scale:g} from {folder / 'params.json'}" in err
    assert (_read(tmp_path / "a.png") == _read(tmp_path / "b.png")).all()
    # normals takes the folder, and its scale, like every other command
    assert main(["normals", str(folder), "-o", str(tmp_path / "n.png")]) == 0
    # the folder's normal.png was made from the painter's float heights, this one from the 16-bit file
    assert np.abs(_read(tmp_path / "n.png").astype(int) - _read(folder / "normal.png")).max() <= 1
    assert main(["normals", str(folder), "-o", str(tmp_path / "n2.png"), "--height-scale", "0.3"]) == 0
    assert not (_read(tmp_path / "n2.png") == _read(folder / "normal.png")).all()


def test_likely_mistakes_are_warned_about(tmp_path, capsys):
    grey = tmp_path / "grey.png"
    Image.fromarray(np.full((30, 40), 128, np.uint8)).save(grey)
    heights(tmp_path / "h16.png", size=(40, 30))
    assert main(["render", str(tmp_path / "h16.png"), str(grey), "-o", str(tmp_path / "o.png")]) == 0
    assert "are PAINTING and HEIGHT swapped?" in capsys.readouterr().err
    heights(tmp_path / "tall.png", size=(30, 60))
    assert main(["render", str(grey), str(tmp_path / "tall.png"), "-o", str(tmp_path / "o.png")]) == 0
    assert "their aspects differ" in capsys.readouterr().err
    assert main(["render", str(grey), str(tmp_path / "h16.png"), "-o", str(tmp_path / "o.png")]) == 0
    assert "warning" not in capsys.readouterr().err  # the right way round: no warning
    colour = tmp_path / "colour.png"
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (30, 40, 3), dtype=np.uint8)).save(colour)
    assert main(["render", str(tmp_path / "h16.png"), str(colour), "-o", str(tmp_path / "o2.png")]) == 1
    assert "are PAINTING and HEIGHT swapped?" in capsys.readouterr().err  # swapped with a colour painting


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def test_every_option_has_help_and_view_tells_its_own_defaults():
    for name, p in _subparsers().items():
        for action in p._actions:
            assert action.help, f"impasto {name} {action.option_strings or action.dest} has no help"
    view = _subparsers()["view"].format_help()
    assert re.search(r"grazing\s+\(default\s+oblique\)", view) and re.search(r"per\s+pixel\s+\(default\s+1\)", view)
    assert "--size" not in view  # the viewer draws at its window's size
    render = _subparsers()["render"].format_help()
    assert re.search(r"grazing\s+\(default\s+top\)", render) and re.search(r"per\s+pixel\s+\(default\s+4\)", render)


def test_an_unknown_option_shows_the_subcommands_usage(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["render", "a.png", "-o", "b.png", "--frobnicate"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "usage: impasto render" in err and "unrecognized arguments: --frobnicate" in err


def test_export_flat_is_low_polygon_and_export_makes_its_folder(folder, tmp_path):
    from impasto.export import export_gltf

    out = export_gltf(folder, None, tmp_path / "new" / "flat.glb", flat=True)[0]
    assert out.is_file()
    import trimesh

    mesh = trimesh.load(out, force="mesh")
    assert len(mesh.vertices) == 4 and len(mesh.faces) == 2


def test_readme_links_resolve_and_its_examples_use_0_to_255(tmp_path):
    readme = (REPO / "README.md").read_text()
    for target in re.findall(r"\]\(([^)#]+)\)", readme):
        if "://" not in target:
            assert (REPO / target).exists(), f"README links to {target}, which is not in the repository"
    for m in re.finditer(r"--background\s+([\d.,]+)", readme):
        assert max(float(v) for v in m.group(1).split(",")) > 1, f"--background {m.group(1)} is on 0..255"


def test_the_maps_readme_says_how_blender_displaces_and_shows_the_colours(folder, tmp_path):
    assert main(["maps", str(folder), "-o", str(tmp_path / "maps")]) == 0
    text = (tmp_path / "maps" / "README.txt").read_text()
    assert "subdivide the plane" in text and "Standard" in text
