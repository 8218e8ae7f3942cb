import json

import numpy as np
import pytest
from PIL import Image

from impasto.cli import main
from impasto.folder import FOLDER_FILES
from impasto.heightfield import decode_normal_map, normals
from impasto.io import read_height


@pytest.fixture
def inputs(tmp_path):
    rng = np.random.default_rng(0)
    Image.fromarray(rng.integers(0, 256, (24, 36, 3)).astype(np.uint8)).save(tmp_path / "p.png")
    y, x = np.mgrid[0:24, 0:36]
    h = (32768 + 20000 * np.sin(x / 4.0) * np.cos(y / 5.0)).astype(np.uint16)
    Image.fromarray(h).save(tmp_path / "h.png")
    return tmp_path


def test_render_writes_an_image(gl, inputs, capsys):
    out = inputs / "out.png"
    rc = main(["render", str(inputs / "p.png"), str(inputs / "h.png"), "-o", str(out), "--mode", "both",
               "--camera", "oblique", "--size", "64x48", "--samples", "1", "--light-azimuth", "45", "--wireframe", "overlay",
               "--grid", "4"])
    assert rc == 0
    img = np.asarray(Image.open(out))
    assert img.shape == (48, 64, 3) and img.std() > 5
    assert "wrote" in capsys.readouterr().err


def test_render_folder_input(gl, inputs):
    (inputs / "p.png").rename(inputs / "painting.png")
    (inputs / "h.png").rename(inputs / "height.png")
    assert main(["render", str(inputs), "-o", str(inputs / "o.png"), "--samples", "1"]) == 0


@pytest.mark.parametrize("convention", ["opengl", "directx"])
@pytest.mark.parametrize("bits", [8, 16])
def test_normals_command_matches_the_reference(inputs, convention, bits):
    out = inputs / "n.png"
    assert main(["normals", str(inputs / "h.png"), "-o", str(out), "--bits", str(bits), "--convention", convention,
                 "--height-scale", "0.1"]) == 0
    import png

    with open(out, "rb") as f:
        w, h, rows, info = png.Reader(file=f).asDirect()
        data = np.vstack([np.asarray(r) for r in rows]).reshape(h, w, 3)
    assert info["bitdepth"] == bits
    expected = normals(read_height(inputs / "h.png"), 0.1)
    got = decode_normal_map(data.astype(np.uint8 if bits == 8 else np.uint16), convention)
    assert np.abs(got - expected).max() < (0.01 if bits == 8 else 1e-4)
    if convention == "opengl":  # green = +v: the upper flank of a bump faces up
        assert (np.sign(got[..., 1]) == np.sign(expected[..., 1])).mean() > 0.95


@pytest.mark.parametrize(
    "argv, code, words",
    [
        (["render", "MISSING.png", "{h}", "-o", "{o}"], 1, ["MISSING.png", "does not exist"]),
        (["render", "{p}", "{bad}", "-o", "{o}"], 1, ["not an image"]),
        (["render", "{p}", "{nan}", "-o", "{o}"], 1, ["NaN"]),
        (["render", "{p}", "{h}", "-o", "{o}", "--size", "-5x3"], 2, ["--size"]),
        (["render", "{p}", "{h}", "-o", "{o}", "--mode", "bump"], 2, ["--mode", "bump"]),
        (["render", "{p}", "{h}", "-o", "{o}", "--light-dir", "1,2"], 2, ["--light-dir", "3 comma-separated"]),
        (["render", "{p}", "{h}", "-o", "{o}", "--mesh", "{nouv}"], 1, ["no texture coordinates"]),
        (["render", "{p}", "{h}", "-o", "{o}", "--mesh", "blob"], 1, ["blob", "built-in mesh"]),
        (["render", "{p}", "{h}", "-o", "{p}/o.png"], 1, ["is not a folder"]),
        (["render", "{p}", "{h}", "-o", "{dir}/o.gif"], 1, ["must end in"]),
        (["render", "{p}", "{empty}", "-o", "{o}"], 1, ["empty"]),
    ],
)
def test_bad_input_gives_a_clear_error_and_no_output(gl, inputs, capsys, argv, code, words):
    trimesh = pytest.importorskip("trimesh")
    trimesh.creation.box().export(inputs / "box.ply")
    (inputs / "bad.png").write_text("hello")
    np.save(inputs / "nan.npy", np.full((4, 4), np.nan))
    np.save(inputs / "empty.npy", np.zeros((0, 4)))
    names = {"p": inputs / "p.png", "h": inputs / "h.png", "o": inputs / "o.png", "bad": inputs / "bad.png",
             "nan": inputs / "nan.npy", "nouv": inputs / "box.ply", "dir": inputs, "empty": inputs / "empty.npy"}
    argv = [a.format(**names) for a in argv]
    before = set(inputs.iterdir())
    with pytest.raises(SystemExit) if code == 2 else _nothing() as exc:
        rc = main(argv)
    rc = exc.value.code if code == 2 else rc
    assert rc == code
    err = capsys.readouterr().err
    for w in words:
        assert w in err
    assert "Traceback" not in err
    assert set(inputs.iterdir()) == before  # nothing written, not even half


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_figures_and_demo(gl, inputs, tmp_path, capsys):
    out = tmp_path / "figs"
    assert main(["figures", str(inputs / "p.png"), str(inputs / "h.png"), "-o", str(out), "--panel-width", "96", "--samples", "1"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["contact_sheet.png", "fig2.png", "fig3.png", "fig4.png", "fig5.png", "fig8.png", "fig9.png", "shadow.png"]
    sheet = np.asarray(Image.open(out / "contact_sheet.png"))
    assert sheet.shape[0] > 6 * 64 and sheet.std() > 10
    demo = tmp_path / "demo"
    assert main(["demo", "-o", str(demo)]) == 0
    assert "impasto demo painted coffee.png" in capsys.readouterr().out
    for name in FOLDER_FILES + ("contact_sheet.png", "render_oblique.png", "fig9.png"):
        assert (demo / name).is_file(), name
    assert np.asarray(Image.open(demo / "painting.png")).shape == (400, 600, 3)  # the bundled photo, painted
    h = read_height(demo / "height.png")
    assert len(np.unique(h)) > 256  # 16-bit heights
    # the demo's render and film are those of its folder: the oblique view, and a light sweep 20 degrees high
    import impasto
    from impasto.animate import frame_settings, gif_durations

    assert np.array_equal(np.asarray(Image.open(demo / "render_oblique.png")), impasto.render(demo, camera="oblique", size=(960, 640)))
    # its web page is impasto web's of the folder, opening on the oblique view
    from impasto.web import write_page

    write_page(demo, out=tmp_path / "again.html", camera="oblique")
    assert (demo / "page.html").read_text() == (tmp_path / "again.html").read_text()
    with Image.open(demo / "light_sweep.gif") as gif:
        frames, delays = [], []
        for k in range(gif.n_frames):
            gif.seek(k)
            frames.append(np.asarray(gif.convert("RGB")).astype(int))
            delays.append(gif.info["duration"])
    assert len(frames) == 24 and delays == gif_durations(24, 12)
    base = impasto.build_settings(height_scale=json.loads((demo / "params.json").read_text())["height_scale"],
                                  light_elevation=20.0, size=(360, 240))
    for k, s in list(enumerate(frame_settings(base, "light", 24)))[::6]:
        # one palette for the film: within a few levels of the frame's own render, and nearer it than its neighbours
        own = np.abs(frames[k] - impasto.render(demo, settings=s)).mean()
        assert own < 4 and own < np.abs(frames[(k + 6) % 24] - impasto.render(demo, settings=s)).mean(), (k, own)


def test_painting_folders_bring_their_height_scale(gl, inputs, tmp_path):
    """render and figures on an 'impasto paint' folder use its params.json height scale unless told otherwise."""
    import json
    import shutil

    folder = tmp_path / "painted"
    folder.mkdir()
    shutil.copy(inputs / "p.png", folder / "painting.png")
    shutil.copy(inputs / "h.png", folder / "height.png")
    (folder / "params.json").write_text(json.dumps({"height_scale": 0.3}))
    common = ["--camera", "oblique", "--samples", "1", "--size", "72x48"]
    paths = {}
    for name, extra in (("folder", []), ("given", ["--height-scale", "0.3"]), ("default", [])):
        src = [str(folder)] if name != "default" else [str(inputs / "p.png"), str(inputs / "h.png")]
        paths[name] = tmp_path / f"{name}.png"
        assert main(["render", *src, "-o", str(paths[name]), *common, *extra]) == 0
    img = {k: np.asarray(Image.open(v)) for k, v in paths.items()}
    assert np.array_equal(img["folder"], img["given"]) and not np.array_equal(img["folder"], img["default"])
    out = tmp_path / "figs"
    assert main(["figures", str(folder), "-o", str(out), "--panel-width", "48", "--samples", "1"]) == 0
    out2 = tmp_path / "figs2"
    assert main(["figures", str(folder), "-o", str(out2), "--panel-width", "48", "--samples", "1", "--height-scale", "0.3"]) == 0
    assert (out / "fig3.png").read_bytes() == (out2 / "fig3.png").read_bytes()
    # and in Python: figure_images of the folder, as the command line's, not at the default height scale
    from impasto.figures import figure_images

    python = figure_images(folder, panel_width=48, samples=1)["fig3.png"]
    assert np.array_equal(python, np.asarray(Image.open(out / "fig3.png")))
    assert not np.array_equal(python, figure_images(inputs / "p.png", inputs / "h.png", panel_width=48, samples=1)["fig3.png"])


@pytest.mark.parametrize("option, key, build", [
    ("--fov", "fov", lambda v: __import__("impasto").Camera("oblique", fov=v)),
    ("--distance", "distance", lambda v: __import__("impasto").Camera("oblique", distance=v)),
    ("--zoom", "zoom", lambda v: __import__("impasto").Camera("top", zoom=v)),
    ("--elevation", "elevation", lambda v: __import__("impasto").Camera("oblique", elevation=v)),
    ("--height-scale", "height_scale", lambda v: __import__("impasto").RenderSettings(height_scale=v)),
    ("--samples", "samples", lambda v: __import__("impasto").RenderSettings(samples=v)),
    ("--shininess", "shininess", lambda v: __import__("impasto").Material(shininess=v)),
    ("--blend", "blend", lambda v: __import__("impasto").Material(blend=v)),
])
def test_options_accept_exactly_what_the_settings_accept(option, key, build):
    """Each range is written once (impasto.validate.RANGES): at its ends and just beyond them, the command
    line and the settings class say the same (they disagreed: --fov stopped at 178, Camera at 179)."""
    from impasto.cli import build_parser
    from impasto.errors import InputError
    from impasto.validate import RANGES

    r = RANGES[key]
    step = 1 if r.get("integer") else 1e-6 * max(1.0, abs(r["maximum"]))
    for value, ok in ((r["maximum"], True), (r["maximum"] + step, False), (r["minimum"] - step, False),
                      (r["minimum"], not r.get("exclusive_minimum"))):
        text = f"{value:.17g}" if not r.get("integer") else str(int(value))
        try:
            build(int(value) if r.get("integer") else value)
            api_ok = True
        except InputError:
            api_ok = False
        try:
            build_parser().parse_args(["render", "p.png", "h.png", "-o", "x.png", option, text])
            cli_ok = True
        except SystemExit:
            cli_ok = False
        assert (api_ok, cli_ok) == (ok, ok), (option, text)


def test_distance_is_for_perspective_views_and_zoom_for_any(gl, inputs, tmp_path, capsys):
    import impasto
    from impasto.errors import InputError

    with pytest.raises(InputError, match="orthographic.*zoom"):
        impasto.Camera("top", distance=2.0)
    y, x = np.mgrid[0:40, 0:60]
    smooth = np.stack([x * 4, y * 6, 255 - x * 2], axis=-1).astype(np.uint8)  # gentle ramps
    painting, height = tmp_path / "smooth.png", tmp_path / "flat.png"
    Image.fromarray(smooth).save(painting)
    Image.fromarray(np.zeros((40, 60), np.uint8)).save(height)
    plain, out = tmp_path / "plain.png", tmp_path / "z.png"
    assert main(["render", str(painting), str(height), "-o", str(plain), "--mode", "texture", "--size", "60x40"]) == 0
    assert main(["render", str(painting), str(height), "-o", str(out), "--mode", "texture", "--size", "60x40", "--zoom", "2"]) == 0
    ref = np.asarray(Image.open(plain).convert("RGB"), float)
    zoomed = np.asarray(Image.open(out).convert("RGB"), float)
    # the middle half, twice as large, fills the frame: zoomed pixels 2i+1/2j+1 lie a quarter pixel from plain's 15+i
    assert np.abs(zoomed[1::2, 1::2] - ref[10:30, 15:45]).max() <= 4
    assert np.abs(zoomed - ref).mean() > 20  # and it is not the unzoomed picture
    assert main(["render", str(painting), str(height), "-o", str(out), "--distance", "2"]) == 1
    assert "orthographic" in capsys.readouterr().err


def test_library_errors_name_the_options(gl, inputs, tmp_path, capsys):
    """What the library says of parameters, the command line says of its options."""
    p, h, out = str(inputs / "p.png"), str(inputs / "h.png"), str(tmp_path / "o.png")
    assert main(["render", p, h, "-o", out, "--light-dir", "0,0,1", "--light-pos", "0,0,2"]) == 1
    err = capsys.readouterr().err
    assert "give one light: --light-dir, --light-pos, or --light-azimuth/--light-elevation" in err
    assert main(["paint", p, "-o", str(tmp_path / "f"), "--min-length", "9", "--max-length", "3"]) == 1
    assert "--min-length must not exceed --max-length" in capsys.readouterr().err
    assert main(["render", p, h, "-o", out, "--distance", "2"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("impasto render: error: --distance is") and "the top view" in err


def test_shadow_options(gl, tmp_path, capsys):
    """--shadows and --occlusion take on/off (default on for render, off for the paper's figures), and
    --light-size softens the shadows; a wrong word is a usage error naming the option."""
    h = np.zeros((40, 60), np.uint16)
    h[:, 30:] = 65535  # a wall: its shadow falls before it under a light from the right
    Image.fromarray(np.full((40, 60, 3), 200, np.uint8)).save(tmp_path / "p.png")
    Image.fromarray(h).save(tmp_path / "h.png")
    base = ["render", str(tmp_path / "p.png"), str(tmp_path / "h.png"), "--mode", "normal", "--samples", "1",
            "--light-azimuth", "0", "--light-elevation", "20", "--height-scale", "0.1"]

    def run(*extra):
        out = tmp_path / "o.png"
        assert main(base + ["-o", str(out), *extra]) == 0
        return np.asarray(Image.open(out).convert("L"), float)

    default, on, off = run(), run("--shadows", "on"), run("--shadows", "off", "--occlusion", "off")
    assert np.array_equal(default, on)
    assert (off[20, 20:28] - on[20, 20:28]).min() > 40  # the wall's shadow: 40 px x 0.1 / tan 20 = 11 px before it
    assert np.abs(off[20, :15] - on[20, :15]).max() <= 1  # and the ground beyond it lit
    hard, soft = run("--light-size", "0"), run("--light-size", "12")
    edge = lambda img: int(((img[20, :30] > img[20, :30].min() + 5) & (img[20, :30] < img[20, :30].max() - 5)).sum())  # noqa: E731
    assert edge(soft) > edge(hard)
    with pytest.raises(SystemExit) as exc:
        main(base + ["-o", str(tmp_path / "x.png"), "--shadows", "maybe"])
    assert exc.value.code == 2 and "--shadows must be on or off" in capsys.readouterr().err
    from impasto.cli import build_parser

    assert "(default off)" in build_parser()._subparsers._group_actions[0].choices["figures"].format_help()


def test_options_are_taken_only_as_written(tmp_path, capsys):
    # argparse would take --radi for --radii, and --height for --height-scale
    for argv in (["paint", "photo.png", "-o", str(tmp_path / "o"), "--radi", "8"],
                 ["render", "p.png", "h.png", "-o", str(tmp_path / "r.png"), "--height", "0.1"]):
        with pytest.raises(SystemExit) as stop:
            main(argv)
        assert stop.value.code == 2
        assert f"unrecognized arguments: {argv[-2]} {argv[-1]}" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("option, value, keyword", [
    ("--camera", "grazing", dict(camera="grazing")),
    ("--light-azimuth", "300", dict(light_azimuth=300.0)),
    ("--light-elevation", "15", dict(light_elevation=15.0)),
    ("--wireframe", "overlay", dict(wireframe="overlay")),
    ("--mode", "texture", dict(mode="texture")),
    ("--height-scale", "0.2", dict(height_scale=0.2)),
    ("--shadows", "off", dict(shadows=False, light_elevation=8.0, height_scale=0.3)),  # a low light and high relief: shadows
    ("--specular", "1,0,0", dict(specular=(1.0, 0.0, 0.0))),
    ("--blend", "0", dict(blend=0.0)),
])
def test_each_render_option_reaches_the_picture(gl, inputs, tmp_path, option, value, keyword):
    """The command line's picture is the library's with the same option, and not the picture without it."""
    import impasto

    common = ["--samples", "1", "--size", "72x48", "--camera", "oblique"]
    kwargs = dict(samples=1, size=(72, 48), camera="oblique")
    scene = {k: v for k, v in keyword.items() if f"--{k.replace('_', '-')}" != option}  # what both pictures share
    for k, v in scene.items():
        common += [f"--{k.replace('_', '-')}", f"{v:g}"]
    src = [str(inputs / "p.png"), str(inputs / "h.png")]
    assert main(["render", *src, "-o", str(tmp_path / "plain.png"), *common]) == 0
    assert main(["render", *src, "-o", str(tmp_path / "with.png"), *common, option, value]) == 0
    plain, given = (np.asarray(Image.open(tmp_path / f"{n}.png")) for n in ("plain", "with"))
    assert np.array_equal(given, impasto.render(*src, **{**kwargs, **keyword}))
    assert np.array_equal(plain, impasto.render(*src, **{**kwargs, **scene}))
    assert np.abs(given.astype(int) - plain).max() > 10, option
