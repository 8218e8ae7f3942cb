"""Hostile files and values: each is refused with impasto's own one-line error, at once, before any work."""

from __future__ import annotations

import io
import json
import os
import struct
import threading
import types
import zlib

import numpy as np
import pytest
from _make import cli, heights, leftovers, one_line_error, photo
from PIL import Image

import impasto
from impasto.cli import main
from impasto.errors import ImpastoError, InputError

pytestmark = pytest.mark.usefixtures("gl_context")


@pytest.fixture
def files(tmp_path):
    photo(tmp_path / "p.png")
    heights(tmp_path / "h.png")
    return tmp_path


def _png_with_chunk(path, kind: bytes, payload: bytes):
    """A valid 1x1 PNG with one extra ancillary chunk before IDAT."""
    buf = io.BytesIO()
    Image.new("RGB", (1, 1)).save(buf, format="PNG")
    data = buf.getvalue()
    at = data.index(b"IDAT") - 4
    chunk = struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF)
    path.write_bytes(data[:at] + chunk + data[at:])
    return path


def _png_claiming(path, source, width, height):
    """``source`` with its header (IHDR, CRC fixed) claiming another size: a decompression bomb's shape."""
    data = bytearray(source.read_bytes())
    data[16:24] = struct.pack(">II", width, height)
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])) & 0xFFFFFFFF)
    path.write_bytes(bytes(data))
    return path


def _npy_header_claiming(path, shape):
    header = {"descr": "<f4", "fortran_order": False, "shape": shape}
    text = repr(header).encode("latin1")
    text += b" " * (63 - (10 + len(text)) % 64) + b"\n"
    path.write_bytes(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text + b"\0" * 64)
    return path


HOSTILE_SETTINGS = {
    "nested.json": "[" * 100000 + "]" * 100000,
    "nested.toml": "a = " + "[" * 100000 + "]" * 100000,
    "inf-size.json": '{"size": [Infinity, 10]}',
    "inf-size.toml": "size = [inf, 10]\n",
    "huge-size.toml": "size = [1e400, 10]\n",
    "float-size.json": '{"size": [12.5, 10]}',
    "string-scale.json": '{"height_scale": "lots"}',
    "list.json": "[1, 2, 3]",
    "binary.json": "\udcff",
    "ragged-light.json": '{"light": {"direction": [[1, 2], 3]}}',
    "scalar-light.json": '{"light": {"direction": 5}}',
    "bad-camera.json": '{"camera": {"preset": ["top"]}}',
    "nan.json": '{"height_scale": NaN}',
}


@pytest.mark.parametrize("name", sorted(HOSTILE_SETTINGS))
def test_hostile_settings_files(files, capsys, name):
    path = files / name
    text = HOSTILE_SETTINGS[name]
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    rc = main(["render", str(files / "p.png"), str(files / "h.png"), "-o", str(files / "o.png"), "--settings", str(path)])
    err = capsys.readouterr().err
    assert rc == 1 and f"settings file '{path}'" in err and "Traceback" not in err, err
    assert not (files / "o.png").exists() and leftovers(files) == []


def test_hostile_image_and_array_files(files, capsys):
    cases = {
        "zero-byte .npy": (files / "zero.npy", lambda p: p.write_bytes(b""), "not a readable .npy"),
        ".npy claiming 100000x100000": (files / "big.npy", lambda p: _npy_header_claiming(p, (100000, 100000)), "larger than"),
        ".npy of objects": (files / "obj.npy", lambda p: np.save(p, np.array([{"a": 1}], dtype=object), allow_pickle=True),
                            "Python objects"),
        "PNG with a 64 MB zTXt chunk": (files / "ztxt.png", lambda p: _png_with_chunk(
            p, b"zTXt", b"k\0\0" + zlib.compress(b"x" * 64_000_000)), "corrupt or not a supported image"),
        "PNG cut in half": (files / "cut.png", lambda p: p.write_bytes((files / "h.png").read_bytes()[:200]), "could not be read"),
        "PNG claiming 100000x100000": (files / "wide.png", lambda p: _png_claiming(p, files / "h.png", 100000, 100000),
                                       "larger than impasto's limit"),
        # over impasto's limit but under twice Pillow's: Pillow would warn (an error here) before impasto refused it
        "PNG claiming 10000x10300": (files / "warned.png", lambda p: _png_claiming(p, files / "h.png", 10000, 10300),
                                     "larger than impasto's limit"),
    }
    for label, (path, make, words) in cases.items():
        make(path)
        for argv in (["render", str(files / "p.png"), str(path), "-o", str(files / "o.png")],
                     ["render", str(path), str(files / "h.png"), "-o", str(files / "o.png")]):
            if path.suffix == ".npy" and argv[1] == str(path):
                continue  # a painting is an image file
            rc = main(argv)
            err = capsys.readouterr().err
            assert rc == 1 and words in err and str(path) in err, (label, err)
    assert not (files / "o.png").exists() and leftovers(files) == []


def test_a_pipe_as_input_is_refused_not_waited_on(files):
    fifo = files / "pipe.png"
    os.mkfifo(fifo)
    for argv in (["render", fifo, files / "h.png", "-o", files / "o.png"],
                 ["render", files / "p.png", fifo, "-o", files / "o.png"],
                 ["render", files / "p.png", files / "h.png", "-o", files / "o.png", "--settings", files / "pipe.json"],
                 ["paint", fifo, "-o", files / "d"],
                 ["render", files / "p.png", files / "h.png", "-o", files / "o.png", "--mesh", fifo]):
        if not (files / "pipe.json").exists():
            os.mkfifo(files / "pipe.json")
        proc = cli(*argv, timeout=60)  # a blocking read would hang here until the timeout fails the test
        assert "not a regular file" in one_line_error(proc, argv[0])


def test_an_unreadable_settings_file(files, monkeypatch, capsys):
    path = files / "s.json"
    path.write_text("{}")
    real = type(path).read_text

    def denied(self, *a, **k):
        if self == path:
            raise PermissionError(13, "Permission denied", str(self))
        return real(self, *a, **k)

    monkeypatch.setattr(type(path), "read_text", denied)
    rc = main(["render", str(files / "p.png"), str(files / "h.png"), "-o", str(files / "o.png"), "--settings", str(path)])
    assert rc == 1 and "cannot be read: Permission denied" in capsys.readouterr().err


def test_a_string_in_params_json_is_refused_before_painting(files, capsys):
    assert main(["paint", str(files / "p.png"), "-o", str(files / "d")]) == 0
    params = json.loads((files / "d" / "params.json").read_text())
    for key, value in (("threshold", "100"), ("radii", "8,4"), ("seed", "x"), ("max_length", [1]), ("brush", 3)):
        bad = json.loads(json.dumps(params))
        bad["params"][key] = value
        (files / "bad.json").write_text(json.dumps(bad))
        capsys.readouterr()
        rc = main(["paint", str(files / "p.png"), "-o", str(files / "d2"), "--params", str(files / "bad.json")])
        err = capsys.readouterr().err
        assert rc == 1 and key in err and "layer" not in err, (key, err)
    assert not (files / "d2").exists()


@pytest.mark.parametrize("argv, words", [
    (["--distance", "1e308"], "--distance must be at most 10000"),
    (["--height-scale", "1e308"], "--height-scale must be at most 100"),
    (["--light-pos", "0,0,1e300"], "--light-pos must be numbers of at most 10000"),
    (["--shininess", "1e300"], "--shininess must be at most 10000"),
    (["--azimuth", "1e300"], "--azimuth must be at most"),
    (["--size", "16384x16384"], "--samples 1"),
    (["--size", "99999x10"], "at most 16384 pixels a side"),
    (["--grid", "1e9"], "--grid must be at most 4096"),
])
def test_values_whose_results_overflow_are_refused(files, capsys, argv, words):
    rc = None
    try:
        rc = main(["render", str(files / "p.png"), str(files / "h.png"), "-o", str(files / "o.png"), *argv])
    except SystemExit as exc:  # argparse's usage error
        rc = exc.code
    err = capsys.readouterr().err
    assert rc in (1, 2) and words in err and "Traceback" not in err, err
    assert not (files / "o.png").exists()


def test_a_huge_light_vector_is_its_direction(files):
    big = impasto.render(files / "p.png", files / "h.png", light_dir=(1e200, 0, 1e200), samples=1)
    unit = impasto.render(files / "p.png", files / "h.png", light_dir=(1, 0, 1), samples=1)
    assert (big == unit).all()
    assert impasto.Light.directional((1e-300, 0, 0)).direction == (1.0, 0.0, 0.0)


def test_export_never_writes_infinity_into_gltf(files):
    from impasto.export import export_gltf

    with pytest.raises(InputError, match="height_scale must be at most 100"):
        export_gltf(files / "p.png", files / "h.png", files / "x.gltf", height_scale=1e308)
    out = export_gltf(files / "p.png", files / "h.png", files / "y.gltf", height_scale=100, midlevel=-1000)[0]
    text = out.read_text()
    assert "Infinity" not in text and "NaN" not in text
    assert not (files / "x.gltf").exists()


@pytest.mark.parametrize("call", [
    lambda: impasto.Light.directional(5),
    lambda: impasto.Light.directional([[1, 2], 3]),
    lambda: impasto.Light.directional("up"),
    lambda: impasto.Light.point(None),
    lambda: impasto.PointLight(position=["point"]),
    lambda: impasto.Camera(np.array(["top", "top"])),
    lambda: impasto.Material(diffuse={"r": 1}),
    lambda: impasto.RenderSettings(size=(float("inf"), 3)),
    lambda: impasto.RenderSettings(size="12x"),
    lambda: impasto.RenderSettings(size=(1.5, 2)),
    lambda: impasto.RenderSettings(mode=None),
    lambda: impasto.build_settings(light_dir=3),
    lambda: impasto.PaintParams(radii="8"),
    lambda: impasto.PaintParams(threshold="100"),
    lambda: impasto.PaintParams.from_dict([1, 2]),
])
def test_the_api_raises_its_own_error_for_wrong_types(call):
    with pytest.raises(ImpastoError):
        call()


def test_reading_images_leaves_pillows_globals_alone(files):
    """Pillow's MAX_IMAGE_PIXELS is the whole process's: impasto checks its own limit and never sets it."""
    sets = []

    class Watched(types.ModuleType):
        def __setattr__(self, name, value):
            if name != "__class__":  # the watch being taken off again
                sets.append(name)
            super().__setattr__(name, value)

    original = Image.__class__
    Image.__class__ = Watched
    try:
        threads = [threading.Thread(target=impasto.read_painting, args=(files / "p.png",)) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        impasto.read_height(files / "h.png")
    finally:
        Image.__class__ = original
    assert sets == []
