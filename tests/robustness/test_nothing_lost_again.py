"""Nothing lost on the folders users really have: outputs over mounts and over a command's own inputs,
batch manifests written by someone else, two batches into one folder, hostile strokes.json files, and
every failure of the newer commands said in one line.

The mount cases mount a tmpfs where this machine lets a test (root, or CAP_SYS_ADMIN) and skip, saying
so, elsewhere.
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import shutil
import struct
import subprocess
import warnings
import zlib

import numpy as np
import pytest
from _make import cli, leftovers, one_line_error, photo, snapshot
from PIL import Image

from impasto.cli import batch as batch_cli
from impasto.cli import main
from impasto.errors import ImpastoError, InputError
from impasto.outputs import Outputs, is_mount_point, other_filesystems, remove_tree
from impasto.painter.brush import BRUSH_VARIANTS
from impasto.painter.record import read_strokes
from impasto.painter.ribbons import CHUNK_POINTS, ribbon_chunks, tessellate
from impasto.painter.strokes import StrokeLayer

pytestmark = pytest.mark.usefixtures("gl_context")


@pytest.fixture(scope="module")
def painted(tmp_path_factory):
    """A photo and the folder 'impasto paint' made of it."""
    root = tmp_path_factory.mktemp("again")
    photo(root / "photo.png", size=(48, 36))
    assert main(["paint", str(root / "photo.png"), "-o", str(root / "painted"), "--seed", "1"]) == 0
    return root


@contextlib.contextmanager
def tmpfs(path):
    path.mkdir(parents=True, exist_ok=True)
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", str(path)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here (not root, or no CAP_SYS_ADMIN)")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=True)


# ---------------------------------------------------------------------- mounts


def test_a_folder_output_holding_a_mount_never_empties_it(painted, tmp_path, capsys):
    site = tmp_path / "site"
    (site / "deep").mkdir(parents=True)
    (site / "mine.txt").write_text("mine")
    with tmpfs(site / "deep" / "share") as share:
        (share / "important.txt").write_text("x")
        assert other_filesystems(site) == [site / "deep" / "share"]
        assert main(["web", str(painted / "painted"), "-o", str(site) + "/"]) == 0
        assert (share / "important.txt").read_text() == "x"  # the mounted file system is untouched
        assert is_mount_point(share)
        assert (site / "mine.txt").read_text() == "mine" and (site / "index.html").is_file()
        assert not leftovers(site, tmp_path)
        # and again, replacing the page: the old one goes, the mount stays
        assert main(["web", str(painted / "painted"), "-o", str(site) + "/", "--image-format", "png"]) == 0
        assert (share / "important.txt").read_text() == "x"
        assert not (site / "painting.jpg").exists() and (site / "painting.png").is_file()
        assert not leftovers(site, tmp_path)


def test_a_mount_point_itself_as_the_output_works(painted, tmp_path):
    with tmpfs(tmp_path / "out") as out:
        (out / "user.txt").write_text("u")
        assert main(["paint", str(painted / "photo.png"), "-o", str(out), "--seed", "2", "--no-preview"]) == 0
        assert (out / "user.txt").read_text() == "u" and (out / "painting.png").is_file()
        assert main(["paint", str(painted / "photo.png"), "-o", str(out), "--seed", "3"]) == 0  # replaced in place
        assert json.loads((out / "params.json").read_text())["params"]["seed"] == 3 and (out / "preview.png").is_file()
        assert not leftovers(out)


def test_an_owned_name_that_is_a_mount_is_refused_before_the_work(painted, tmp_path):
    with tmpfs(tmp_path / "site" / "index.html") as mounted:  # (a folder of the name the page writes)
        (mounted / "x").write_text("x")
        with pytest.raises(InputError, match="another file system"):
            Outputs().folder(tmp_path / "site", owned=("index.html",))
        assert (mounted / "x").read_text() == "x"


def test_removing_a_tree_stops_at_a_mount(tmp_path):
    (tmp_path / "old" / "a").mkdir(parents=True)
    (tmp_path / "old" / "a" / "f").write_text("f")
    with tmpfs(tmp_path / "old" / "a" / "m") as m:
        (m / "keep").write_text("keep")
        remove_tree(tmp_path / "old")
        assert (m / "keep").read_text() == "keep"
        assert not (tmp_path / "old" / "a" / "f").exists()


# ---------------------------------------------------------------------- batch


def _batch(*args):
    return cli("batch", *args, timeout=300)


def test_a_batch_into_its_own_inputs_is_refused_before_any_work(painted, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(painted / "painted", out / "a")
    before = snapshot(out)
    proc = _batch(str(out) + "/*", "-o", out, "--job", "render")
    assert "would replace its input" in one_line_error(proc, "batch")
    assert snapshot(out) == before


def test_a_manifest_names_inputs_and_options_never_outputs(painted, tmp_path):
    (tmp_path / "m.csv").write_text(f"path,output\n{painted / 'photo.png'},{tmp_path / 'evil'}\n")
    for column in ("output", "o", "save_settings", "help"):
        (tmp_path / "m.csv").write_text(f"path,{column}\n{painted / 'photo.png'},{tmp_path / 'evil'}\n")
        with pytest.raises(InputError, match="not an item's option|not an option"):
            batch_cli.items_from([tmp_path / "m.csv"])
    with pytest.raises(InputError, match="not an option of impasto paint"):
        batch_cli.items_from([painted / "photo.png"], options=["--save-settings", str(tmp_path / "x.json")])
    (tmp_path / "m.csv").write_text(f"path,style,no_preview,radii\n{painted / 'photo.png'},pointillist,yes,\"-1,2\"\n")
    [item] = batch_cli.items_from([tmp_path / "m.csv"])
    assert item["argv"][2:] == ["--style=pointillist", "--no-preview", "--radii=-1,2"]  # one argument each
    assert not (tmp_path / "evil").exists()


def test_manifests_and_inputs_are_checked_before_the_workers_start(painted, tmp_path):
    cases = {
        "m.jsonl": ("[1, 2]\n", "must be an object"),
        "n.jsonl": ('{"path": "photo.png"\n', "line 1 is not valid JSON"),
        "o.jsonl": ('{"path": 3}\n', "has no \"path\""),
        "p.csv": (b"path\n\xff\xfe.png\n", "is not UTF-8"),
        "q.csv": ("path\nmissing.png\n", "line 2: .*does not exist"),
        "r.csv": ("path\nphoto.png,extra\n", "more values than the header"),
    }
    for name, (text, message) in cases.items():
        path = painted / name
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        with pytest.raises(InputError, match=message):
            batch_cli.items_from([path])
    with pytest.raises(InputError, match="does not exist"):
        batch_cli.items_from([tmp_path / "missing"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="holds no photos"):
        batch_cli.items_from([tmp_path / "empty"])
    with pytest.raises(InputError, match="CAMERA"):
        batch_cli.items_from([painted / "photo.png"], then=["render:sideways"])
    with pytest.raises(InputError, match="no painting folder"):
        batch_cli.items_from([painted / "painted"], job="render", then=["web"])
    (tmp_path / "file").write_text("x")
    proc = _batch(painted / "photo.png", "-o", tmp_path / "file")
    assert "is not a folder" in one_line_error(proc, "batch") and ".manifest.jsonl.tmp" not in proc.stderr
    proc = _batch(tmp_path / "missing", "-o", tmp_path / "o")
    assert "does not exist" in one_line_error(proc, "batch") and not (tmp_path / "o").exists()


def test_a_photo_named_like_an_option_or_like_staging_is_an_ordinary_photo(painted, tmp_path, monkeypatch):
    shutil.copy(painted / "photo.png", tmp_path / "-rf.png")
    monkeypatch.chdir(tmp_path)
    [item] = batch_cli.items_from(["-rf.png"])
    assert item["argv"][1] == os.path.join(".", "-rf.png")
    out = tmp_path / "out"
    out.mkdir()
    shutil.copy(painted / "photo.png", out / ".impasto-batch-x.png")
    (out / ".impasto-batch-1-gone").mkdir()  # a stopped batch's item
    batch_cli._remove_staging(out)
    assert (out / ".impasto-batch-x.png").is_file() and not (out / ".impasto-batch-1-gone").exists()


def test_a_second_batch_into_the_same_folder_is_refused_and_removes_nothing(painted, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / ".impasto-batch-1-item").mkdir()  # the first batch's item, being made
    held = batch_cli._lock(out)  # the first batch's, held while it runs
    try:
        proc = _batch(painted / "photo.png", "-o", out, "--workers", "1")
        assert "another impasto batch is writing into" in one_line_error(proc, "batch")
        assert (out / ".impasto-batch-1-item").is_dir()
    finally:
        os.close(held)
    os.close(batch_cli._lock(out))  # free again once the first one is done


# ---------------------------------------------------------------------- strokes.json


def _strokes_file(painted, tmp_path, strokes):
    folder = tmp_path / "f"
    shutil.copytree(painted / "painted", folder)
    data = json.loads((folder / "strokes.json").read_text())
    data["strokes"] = strokes
    (folder / "strokes.json").write_text(json.dumps(data))
    return folder, data


def test_strokes_json_must_be_a_regular_file(painted, tmp_path):
    folder = tmp_path / "f"
    shutil.copytree(painted / "painted", folder)
    size = json.loads((folder / "params.json").read_text())["size"]
    (folder / "strokes.json").unlink()
    (folder / "strokes.json").symlink_to("/dev/zero")
    with pytest.raises(InputError, match="not a regular file"):
        read_strokes(folder / "strokes.json", size, 3, 8)
    (folder / "strokes.json").unlink()
    os.mkfifo(folder / "strokes.json")
    with pytest.raises(InputError, match="not a regular file"):  # (opening a FIFO would block for ever)
        read_strokes(folder / "strokes.json", size, 3, 8)


def test_hostile_numbers_in_strokes_json_are_one_line_errors(painted, tmp_path):
    data = json.loads((painted / "painted" / "strokes.json").read_text())
    first = data["strokes"][0]
    for field, value, message in (("points", [[10**400, 1]], "far outside"), ("points", [[1e300, 2]], "far outside"),
                                  ("pressure_phase", 10**400, "pressure_phase"), ("radius", 10**400, "radius")):
        folder, _ = _strokes_file(painted, tmp_path / field / str(len(str(value))), [dict(first, **{field: value})] + data["strokes"][1:])
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no RuntimeWarning of numpy's on the way
            proc = cli("repaint", folder, "-o", tmp_path / "r" / field)
        line = one_line_error(proc, "repaint")
        assert message in line and len(line) < 400, line
        assert "Warning" not in proc.stderr


def test_one_long_stroke_among_many_short_ones_is_drawn_in_bounded_chunks():
    rng = np.random.default_rng(0)
    s, long = 3000, 1001
    points = np.repeat(rng.random((s, 1, 2)).astype(np.float32) * 100, long, axis=1)
    count = np.ones(s, np.int32)
    count[7] = long
    points[7] = np.stack([np.linspace(0, 90, long), np.full(long, 50.0)], axis=1)
    layer = StrokeLayer(points, count, np.zeros((s, 3), np.float32), 3.0)
    assert layer.take(slice(100, 200)).points.shape == (100, 1, 2)  # padded only to the strokes taken
    chunks = list(ribbon_chunks(layer, 1 << 14))
    his = [0] + [hi for hi, _, _ in chunks]
    assert his[-1] == s and len(chunks) > 1
    for lo, hi in zip(his, his[1:]):
        assert hi - lo == 1 or (hi - lo) * int(count[lo:hi].max()) <= CHUNK_POINTS
    # the same triangles as the layer drawn whole (a known answer: the unchunked tessellation)
    whole_v, whole_t = tessellate(layer)
    v = np.concatenate([c[1] for c in chunks])
    assert np.array_equal(v, whole_v)
    assert sum(len(c[2]) for c in chunks) == len(whole_t)


# ---------------------------------------------------------------------- the web page


def test_the_page_escapes_every_lt_in_its_data(painted, tmp_path):
    from impasto.web import page_html

    html = page_html({"painting": {"name": "<!--<script>x.png"}, "x": "</script><script>alert(1)</script>"})
    assert "<!--<script>" not in html and "alert(1)</script>" not in html  # (the title is HTML-escaped)
    assert "\\u003c!--\\u003cscript>" in html and "alert(1)\\u003c/script>" in html


def test_page_outputs_with_dots_and_too_wide_paintings(painted, tmp_path):
    for name in ("site.v2/", "www.example.org/"):
        assert main(["web", str(painted / "painted"), "-o", f"{tmp_path}/{name}"]) == 0
        assert (tmp_path / name / "index.html").is_file()
    # a film's folder of frames follows the same rule (outputs.names_folder)
    assert main(["animate", str(painted / "painted"), "-o", f"{tmp_path}/frames.v2/", "--frames", "2", "--size", "48x36"]) == 0
    assert sorted(p.name for p in (tmp_path / "frames.v2").iterdir()) == ["frame_0000.png", "frame_0001.png"]
    Image.fromarray(np.zeros((5, 20000, 3), np.uint8)).save(tmp_path / "wide.png")
    Image.fromarray(np.zeros((5, 20000), np.uint16)).save(tmp_path / "wide_h.png")
    proc = cli("web", tmp_path / "wide.png", tmp_path / "wide_h.png", "-o", tmp_path / "w.html")
    assert "16383 pixels a side" in one_line_error(proc, "web") and not (tmp_path / "w.html").exists()


# ---------------------------------------------------------------------- capture


def _capture_set(folder):
    folder.mkdir()
    h, w = 24, 32
    yy, xx = np.mgrid[0:h, 0:w]
    n = np.dstack([0.1 * np.sin(xx / 5), 0.1 * np.cos(yy / 4), np.ones((h, w))])
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    lines = ["6"]
    for k, (lx, ly) in enumerate([(0.5, 0.3), (-0.4, 0.5), (0.1, -0.6), (-0.5, -0.2), (0.6, -0.1), (0.0, 0.0)]):
        light = np.array([lx, ly, np.sqrt(1 - lx * lx - ly * ly)])
        Image.fromarray(np.dstack([np.clip(n @ light, 0, 1) * 200] * 3).astype(np.uint8)).save(folder / f"p{k}.png")
        lines.append(f"p{k}.png {light[0]} {light[1]} {light[2]}")
    (folder / "lights.lp").write_text("\n".join(lines) + "\n")
    return folder


def test_capture_refuses_its_photos_folder_a_bad_sphere_and_a_huge_header(tmp_path):
    photos = _capture_set(tmp_path / "photos")
    before = snapshot(photos)
    assert "holds the photos" in one_line_error(cli("capture", photos, "-o", photos), "capture")
    assert snapshot(photos) == before
    for sphere in ("16,12,-5", "1e300,12,5"):
        assert "--sphere X,Y,R must be" in one_line_error(cli("capture", photos, "-o", tmp_path / "c", "--sphere", sphere), "capture")

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    (photos / "p5.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 60000, 60000, 8, 2, 0, 0, 0))
                                    + chunk(b"IDAT", zlib.compress(b"\0" * 10)) + chunk(b"IEND", b""))
    line = one_line_error(cli("capture", photos, "-o", tmp_path / "c"), "capture")
    assert "p5.png" in line and "limit" in line
    assert not (tmp_path / "c").exists()


# ---------------------------------------------------------------------- messages


def test_messages_name_the_file_and_key_the_user_wrote(painted, tmp_path):
    folder = tmp_path / "f"
    shutil.copytree(painted / "painted", folder)
    Image.fromarray(np.zeros((10, 12), np.uint16)).save(folder / "height.png")
    line = one_line_error(cli("animate", folder, "-o", tmp_path / "p.gif", "--motion", "paint", "--seconds", "1"), "animate")
    assert "height.png" in line and "12x10" in line
    shutil.copy(painted / "painted" / "height.png", folder / "height.png")
    params = json.loads((folder / "params.json").read_text())
    params["params"]["style"] = "cubist"
    (folder / "params.json").write_text(json.dumps(params))
    line = one_line_error(cli("repaint", folder, "-o", tmp_path / "r"), "repaint")
    assert "params.json" in line
    (tmp_path / "s.json").write_text(json.dumps({"height_scale": "tall"}))
    line = one_line_error(cli("render", painted / "painted", "-o", tmp_path / "x.png", "--settings", tmp_path / "s.json"), "render")
    assert "height_scale" in line and "--height-scale" not in line


def test_a_settings_file_without_a_height_scale_keeps_the_folders(painted, tmp_path):
    recorded = json.loads((painted / "painted" / "params.json").read_text())["height_scale"]
    for given, expected in (({"camera": {"preset": "oblique"}}, recorded), ({"height_scale": 0.5}, 0.5)):
        (tmp_path / "s.json").write_text(json.dumps(given))
        assert main(["render", str(painted / "painted"), "-o", str(tmp_path / "x.png"), "--settings", str(tmp_path / "s.json"),
                     "--save-settings", str(tmp_path / "used.json")]) == 0
        assert json.loads((tmp_path / "used.json").read_text())["height_scale"] == expected


def test_a_gif_too_large_to_hold_is_refused_before_the_first_frame(painted, tmp_path):
    proc = cli("animate", painted / "painted", "-o", tmp_path / "x.gif", "--frames", "100000", "--size", "640x480")
    line = one_line_error(proc, "animate")
    assert "GIF holds every frame" in line and not (tmp_path / "x.gif").exists()


def test_ctrl_c_while_the_command_line_is_parsed_is_one_line(monkeypatch, capsys):
    import sys

    run_module = sys.modules["impasto.cli.run"]  # (the package's name ``run`` is the function)

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "build_parser", interrupted)
    assert main(["render", "x", "-o", "y.png"]) == 130
    assert capsys.readouterr().err == "impasto: interrupted; nothing was written\n"


# ---------------------------------------------------------------------- fuzz


def test_fuzzed_manifests_are_read_or_refused_by_name(painted, tmp_path, tally):
    """Seeded random manifests (.jsonl and .csv): each is read, or refused with impasto's own error."""
    rng = random.Random(36)
    keys = ["path", "style", "output", "seed", "no_preview", "o", "radii", "", "-x", "height_scale", "relief"]
    values = ["photo.png", "missing.png", "", 3, -1, 1e308, None, True, [1], {"a": 1}, "yes", "no", "-rf", "a,b", "\u00e9"]
    broken = []
    cases = 300
    for k in range(cases):
        row = {rng.choice(keys): rng.choice(values) for _ in range(rng.randrange(0, 4))}
        if rng.random() < 0.7:
            row["path"] = rng.choice(["photo.png", "missing.png", 5, ""])
        if k % 2:
            path = painted / f"fuzz{k}.jsonl"
            text = json.dumps(row) if rng.random() < 0.9 else json.dumps(row)[: rng.randrange(1, 10)]
        else:
            path = painted / f"fuzz{k}.csv"
            cols = list(row)
            text = ",".join(map(str, cols)) + "\n" + ",".join(str(row[c]) for c in cols) + "\n"
        path.write_text(text)
        try:
            batch_cli.items_from([path])
        except ImpastoError:
            pass
        except Exception as exc:  # noqa: BLE001  (the point: anything else is a bug)
            broken.append(f"{text!r}: {type(exc).__name__}: {exc}")
        finally:
            path.unlink()
    tally("fuzzed batch manifests", cases, f"{cases - len(broken)} read or refused by name")
    assert not broken, broken[:5]


def test_fuzzed_strokes_files_are_read_or_refused_by_name(painted, tmp_path, tally):
    """Seeded random edits of a real strokes.json (a field of a stroke, a point, the header): each is read,
    or refused with impasto's own error, with no warning."""
    rng = random.Random(3602)
    data = json.loads((painted / "painted" / "strokes.json").read_text())
    size = tuple(json.loads((painted / "painted" / "params.json").read_text())["size"])
    layers = len(json.loads((painted / "painted" / "params.json").read_text())["layers"])
    fields = ["order", "layer", "batch", "radius", "color", "opacity", "brush_variant", "mirror", "load", "pressure_phase",
              "pressure_period", "points", "width", "height", "format"]
    values = [None, 0, 1, -1, 0.5, 3, 1e300, -1e300, 10**400, float("nan"), float("inf"), True, "", "a", [], [1], [1, 2],
              [1e300, 1], [[1, 2]], [[10**400, 0]], [[float("nan"), 1]], {"x": 1}, [[1, 2]] * 1002]
    path = tmp_path / "strokes.json"
    broken = []
    cases = 300
    for _ in range(cases):
        case = json.loads(json.dumps(data))
        field, value = rng.choice(fields), rng.choice(values)
        if field in ("width", "height", "format"):
            case[field] = value
        else:
            case["strokes"][rng.randrange(len(case["strokes"]))][field] = value
        path.write_text(json.dumps(case))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                read_strokes(path, size, layers, BRUSH_VARIANTS)
        except ImpastoError:
            pass
        except Exception as exc:  # noqa: BLE001  (the point: anything else is a bug)
            broken.append(f"{field}={str(value)[:40]}: {type(exc).__name__}: {str(exc)[:80]}")
    tally("fuzzed strokes.json files", cases, f"{cases - len(broken)} read or refused by name")
    assert not broken, broken[:5]
