"""A seeded random fuzz of the Python API and of the command line's options.

Every call must either succeed or raise impasto's own error (:class:`impasto.ImpastoError`); every
command must exit 0, 1 or 2 with no traceback. Each suite runs a fixed number of cases from a fixed
seed, so that what it covers is the same on every machine, and reports them in the test summary. A failure lists the calls that broke the
promise, so that each can be replayed.
"""

from __future__ import annotations

import argparse
import io
import random
import traceback
import warnings
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from _make import heights, photo
from PIL import Image

import impasto
from impasto.cli import build_parser, main
from impasto.errors import ImpastoError
from impasto.export import export_gltf, export_maps
from impasto.heightfield import decode_normal_map, encode_normal_map, normals
from impasto.io import read_height, read_painting
from impasto.painter.params import style_params
from impasto.settings_file import settings_from_dict
from impasto.validate import as_height, as_painting

pytestmark = pytest.mark.usefixtures("gl_context")

SCALARS = [None, 0, 1, -1, 0.5, 2, 3.7, 1e308, -1e308, float("nan"), float("inf"), -0.0, 10**30, True, "", "abc",
           "1", "top", "both", "plane"]
SEQUENCES = [[], [1], [1, 2], [1, 2, 3], [-1, 0, 1], [[1, 2], 3], (0, 0, 1), (1e200, 0, 0), (0, 0, 0), {}, {"a": 1},
             b"xyz", np.zeros(3), np.ones((2, 2)), np.array(["a", "b", "c"]), (float("nan"), 0, 1), [1, 2, 3, 4]]
VALUES = SCALARS + SEQUENCES


def _array(rng: random.Random):
    shape = rng.choice([(6, 8), (6, 8, 3), (6, 8, 4), (6, 8, 2), (0, 8), (6,), (6, 8, 5), (1, 1), (6, 8, 3, 1), ()])
    dtype = rng.choice([np.uint8, np.uint16, np.float32, np.float64, np.int32, np.bool_, np.complex64, object])
    a = np.random.default_rng(rng.randrange(2**31)).random(shape) * rng.choice([1, 255, 70000, -1])
    if rng.random() < 0.1:
        a = np.full(shape, np.nan)
    try:
        with np.errstate(invalid="ignore", over="ignore"):
            return a.astype(dtype)
    except (TypeError, ValueError):
        return a


def _kwargs(rng: random.Random, names, n_max=3):
    return {name: rng.choice(VALUES) for name in rng.sample(list(names), rng.randint(1, min(n_max, len(names))))}


def _api_cases(rng: random.Random, tmp):
    """(label, thunk) pairs, one random API call each."""
    settings_fields = [f for f in impasto.RenderSettings.__dataclass_fields__]
    options = list(impasto.render.__globals__["RENDER_OPTIONS"])
    makers = [
        lambda: ("RenderSettings", _kwargs(rng, settings_fields), lambda kw: impasto.RenderSettings(**kw)),
        lambda: ("Material", _kwargs(rng, ["ambient", "diffuse", "specular", "shininess", "blend"]), lambda kw: impasto.Material(**kw)),
        lambda: ("DirectionalLight", _kwargs(rng, ["direction"]), lambda kw: impasto.DirectionalLight(**kw)),
        lambda: ("PointLight", _kwargs(rng, ["position"]), lambda kw: impasto.PointLight(**kw)),
        lambda: ("Light.directional", {"d": rng.choice(VALUES)}, lambda kw: impasto.Light.directional(kw["d"])),
        lambda: ("Light.point", {"p": rng.choice(VALUES)}, lambda kw: impasto.Light.point(kw["p"])),
        lambda: ("Light.raking", {"a": rng.choice(VALUES), "e": rng.choice(VALUES)}, lambda kw: impasto.Light.raking(kw["a"], kw["e"])),
        lambda: ("Camera", _kwargs(rng, ["preset", "azimuth", "elevation", "distance", "fov", "pan", "zoom"]),
                 lambda kw: impasto.Camera(**kw)),
        lambda: ("build_settings", _kwargs(rng, options), lambda kw: impasto.build_settings(**kw)),
        lambda: ("render", {"p": _array(rng), "h": _array(rng),
                            **_kwargs(rng, [o for o in options if o not in ("size", "grid", "mesh", "samples")], 2)},
                 lambda kw: impasto.render(kw.pop("p"), kw.pop("h"), samples=1, size=(12, 9), **kw)),
        lambda: ("render-valid-arrays", _kwargs(rng, [o for o in options if o not in ("size", "grid", "mesh", "samples")], 3),
                 lambda kw: impasto.render(np.full((6, 8, 3), 120, np.uint8), np.random.default_rng(1).random((6, 8)),
                                           samples=1, size=(12, 9), **kw)),
        lambda: ("normals", {"h": _array(rng), "s": rng.choice(VALUES), "f": rng.choice(["central", "sobel", "x", None, 3]),
                             "a": rng.choice(VALUES)}, lambda kw: normals(kw["h"], kw["s"], kw["f"], aspect=kw["a"])),
        lambda: ("encode_normal_map", {"n": _array(rng), "c": rng.choice(["opengl", "directx", "x", None]),
                                       "b": rng.choice([8, 16, 7, "8"])},
                 lambda kw: encode_normal_map(kw["n"], kw["c"], kw["b"])),
        lambda: ("decode_normal_map", {"n": _array(rng), "c": rng.choice(["opengl", "directx", "x"])},
                 lambda kw: decode_normal_map(kw["n"], kw["c"])),
        lambda: ("as_painting", {"a": _array(rng)}, lambda kw: as_painting(kw["a"])),
        lambda: ("as_height", {"a": _array(rng)}, lambda kw: as_height(kw["a"])),
        lambda: ("PaintParams", _kwargs(rng, impasto.PaintParams.__dataclass_fields__), lambda kw: impasto.PaintParams(**kw)),
        lambda: ("style_params", {"style": rng.choice(["impressionist", "pointillist", "x", None, 3]),
                                  **_kwargs(rng, ["threshold", "radii", "alpha", "seed", "brush"])},
                 lambda kw: style_params(kw.pop("style"), **kw)),
        lambda: ("paint", _kwargs(rng, ["threshold", "radii", "curvature", "blur", "alpha", "grid", "min_length", "max_length",
                                        "jitter_hue", "brush", "relief", "buildup", "seed"], 2),
                 lambda kw: impasto.paint(np.random.default_rng(2).integers(0, 255, (10, 12, 3), dtype=np.uint8), **kw)),
        lambda: ("export_gltf", {"p": _array(rng), "h": _array(rng),
                                 **_kwargs(rng, ["grid", "height_scale", "midlevel", "size_cm", "flat", "mesh"], 2)},
                 lambda kw: export_gltf(kw.pop("p"), kw.pop("h"), tmp / rng.choice(["x.glb", "x.gltf", "x.obj"]), **kw)),
        lambda: ("export_maps", {"p": np.full((6, 8, 3), 9, np.uint8), "h": _array(rng),
                                 **_kwargs(rng, ["height_scale", "midlevel", "normal_filter"], 2)},
                 lambda kw: export_maps(kw.pop("p"), kw.pop("h"), tmp / "maps", **kw)),
        lambda: ("settings_from_dict", {"d": {rng.choice(settings_fields + ["x"]): rng.choice(VALUES + [{"ambient": 2},
                                                                                             {"preset": "top"}])}},
                 lambda kw: settings_from_dict(kw["d"])),
    ]
    return makers


def _mutated_file(rng: random.Random, tmp, source: bytes, suffix: str):
    data = bytearray(source)
    for _ in range(rng.randint(1, 8)):
        kind = rng.random()
        if kind < 0.5 and data:
            data[rng.randrange(len(data))] = rng.randrange(256)
        elif kind < 0.8:
            data = data[: rng.randrange(len(data) + 1)]
        else:
            at = rng.randrange(len(data) + 1)
            data[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 64)))
    path = tmp / f"mut{rng.randrange(10**9)}{suffix}"
    path.write_bytes(bytes(data))
    return path


#: The calls the API fuzz makes (from its seed).
API_CASES = 700


def test_api_fuzz(tmp_path, tally):
    rng = random.Random(20261216)
    makers = _api_cases(rng, tmp_path)
    pngs = {".png": (photo(tmp_path / "p.png")).read_bytes(), ".npy": None}
    buf = io.BytesIO()
    np.save(buf, np.random.default_rng(0).random((6, 8)).astype(np.float32))
    pngs[".npy"] = buf.getvalue()
    heights(tmp_path / "h16.png")
    pngs[".tif"] = b""
    Image.fromarray(np.zeros((6, 8), np.float32)).save(tmp_path / "f.tif")
    pngs[".tif"] = (tmp_path / "f.tif").read_bytes()
    failures, cases, ok = [], 0, 0
    while cases < API_CASES:
        cases += 1
        if rng.random() < 0.2:  # a corrupted file
            suffix = rng.choice(list(pngs))
            path = _mutated_file(rng, tmp_path, pngs[suffix], suffix)
            label, kwargs = "read a mutated " + suffix, {"path": path}
            reader = read_height if suffix != ".png" or rng.random() < 0.5 else read_painting
            thunk = lambda kw, reader=reader: reader(kw["path"])  # noqa: E731
        else:
            label, kwargs, thunk = rng.choice(makers)()
        shown = {k: (f"array{v.shape}{v.dtype}" if isinstance(v, np.ndarray) else v) for k, v in kwargs.items()}
        try:
            with warnings.catch_warnings():
                # Pillow warns about damaged metadata it reads past; numpy's and impasto's warnings stay errors
                warnings.filterwarnings("ignore", category=UserWarning, module=r"PIL\.")
                thunk(dict(kwargs))
            ok += 1
        except ImpastoError:
            pass
        except Exception as exc:  # anything else breaks the promise
            where = traceback.extract_tb(exc.__traceback__)[-1]
            failures.append(f"{label}({shown}): {type(exc).__name__}: {exc} @ {where.filename.split('/')[-1]}:{where.lineno}")
    tally("API fuzz (seeded)", cases, f"{ok} succeeded, {cases - ok - len(failures)} impasto errors, {len(failures)} other")
    assert not failures, f"{len(failures)} of {cases} calls raised something other than ImpastoError:\n" + "\n".join(failures[:15])


# ---------------------------------------------------------------- the command line
#: The command lines the CLI fuzz runs (from its seed).
CLI_CASES = 400
PLAUSIBLE = ["1", "0.5", "2", "0.02", "-30", "45", "-1,0,1", "0.2,0.3,1", "16x12", "8,4", "255,255,255", "3"]
TEXTS = ["-1", "0", "1", "2", "0.5", "-0.5", "1e308", "-1e308", "nan", "inf", "abc", "", "1,2,3", "-1,0,1", "1,2",
         "1e200,0,0", "0,0,0", "2x2", "16x12", "99999x2", "0x5", "#ff00ff", "#ggg", "255,255,255", "300,0,0", "8,4", "0.1,2",
         "top", "oblique", "both", "sphere", "plane", "bristle", "x.json", "99999"]


def _options(parser: argparse.ArgumentParser):
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def test_cli_fuzz(tmp_path, tally):
    rng = random.Random(1216)
    src = photo(tmp_path / "p.png", size=(16, 12))
    heights(tmp_path / "h.png", size=(16, 12))
    assert main(["paint", str(src), "-o", str(tmp_path / "d")]) == 0
    (tmp_path / "bad.png").write_text("not an image")
    (tmp_path / "s.json").write_text('{"mode": "normal", "samples": 1}')
    inputs = [src, tmp_path / "h.png", tmp_path / "d", tmp_path / "missing.png", tmp_path / "bad.png", tmp_path]
    commands = {name: p for name, p in _options(build_parser()).items() if name not in ("view", "demo")}
    outs = {"render": ["o.png", "o.jpg", "o.gif", "d/painting.png", "/proc/o.png", "sub/o.png"],
            "paint": ["pd", "d", "p.png", "/proc/x"], "figures": ["figs", "/proc/f"], "maps": ["maps", "p.png"],
            "export": ["x.glb", "x.gltf", "x.obj"], "normals": ["n.png", "h.png", "n.jpg"], "glsl": ["x.glsl", "/proc/g"]}
    failures, cases, codes = [], 0, {0: 0, 1: 0, 2: 0}
    while cases < CLI_CASES:
        cases += 1
        name = rng.choice(list(commands))
        p = commands[name]
        argv = [name]
        positionals = [a for a in p._actions if not a.option_strings]
        for _ in positionals[: len(positionals) if rng.random() < 0.85 else rng.randint(0, len(positionals))]:
            argv.append(str(rng.choice(inputs)))
        if rng.random() < 0.95 and name in outs:
            argv += ["-o", str(tmp_path / rng.choice(outs[name]))]
        valued = [a for a in p._actions if a.option_strings and a.option_strings[0] not in ("-h", "-o")]
        for a in rng.sample(valued, rng.randint(0, min(4, len(valued)))):
            opt = rng.choice(a.option_strings)
            if isinstance(a, argparse._StoreAction):
                if a.choices and rng.random() < 0.6:
                    value = str(rng.choice(list(a.choices)))
                else:
                    value = rng.choice(PLAUSIBLE if rng.random() < 0.5 else TEXTS)
                if opt in ("--settings", "--params") and rng.random() < 0.5:
                    value = str(tmp_path / "s.json")
                argv += [opt, value] if rng.random() < 0.8 else [f"{opt}={value}"]
            else:
                argv.append(opt)
        err = io.StringIO()
        try:
            with redirect_stderr(err), redirect_stdout(io.StringIO()):
                code = main(argv)
        except SystemExit as exc:
            code = exc.code
        except Exception as exc:
            failures.append(f"impasto {' '.join(argv)}: {type(exc).__name__}: {exc}")
            continue
        if code not in (0, 1, 2) or "Traceback" in err.getvalue():
            failures.append(f"impasto {' '.join(argv)}: exit {code}: {err.getvalue()[-300:]}")
        else:
            codes[code] += 1
    tally("CLI fuzz (seeded)", cases, f"exit 0: {codes[0]}, exit 1: {codes[1]}, usage (2): {codes[2]}, other: {len(failures)}")
    assert not failures, f"{len(failures)} of {cases} commands broke the promise:\n" + "\n".join(failures[:15])
