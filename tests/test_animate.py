"""impasto animate: what each frame is, that it is the render of its settings, and the films' files."""

import math

import numpy as np
import pytest
from PIL import Image

import impasto
from impasto.animate import film_length, frame_settings
from impasto.cli import main
from impasto.scene import Camera, Light, RenderSettings


@pytest.fixture
def folder(tmp_path):
    """A small painting folder: a bumpy relief, so a moving light changes the picture."""
    rng = np.random.default_rng(7)
    y, x = np.mgrid[0:36, 0:54]
    h = 0.5 + 0.3 * np.sin(x / 3.0) * np.cos(y / 4.0) + 0.05 * rng.random((36, 54))
    d = tmp_path / "painted"
    d.mkdir()
    colour = np.stack([80 + 2 * x, 60 + 3 * y, 180 - x - y], axis=-1) + rng.integers(0, 12, (36, 54, 3))
    Image.fromarray(colour.astype(np.uint8)).save(d / "painting.png")  # smooth colour, as paint is
    Image.fromarray(np.rint(h * 65535).astype(np.uint16)).save(d / "height.png")
    (d / "params.json").write_text('{"height_scale": 0.04}')
    return d


def test_the_motions_turn_a_full_circle_and_loop_without_a_repeated_frame():
    base = RenderSettings(light=Light.raking(135.0, 30.0), camera=Camera("oblique"), height_scale=0.2)
    light = frame_settings(base, "light", 8)
    angles = [math.degrees(math.atan2(s.light.direction[1], s.light.direction[0])) % 360 for s in light]
    assert angles == pytest.approx([(135 + 45 * k) % 360 for k in range(8)])
    assert all(math.degrees(math.asin(s.light.direction[2])) == pytest.approx(30.0) for s in light)
    orbit = frame_settings(base, "orbit", 6)
    assert [s.camera.azimuth for s in orbit] == pytest.approx([-90, -30, 30, 90, 150, -150])
    assert all(s.camera.preset == "oblique" and s.light == base.light for s in orbit)
    height = [s.height_scale for s in frame_settings(base, "height", 8)]
    assert height[0] == 0 and height[4] == pytest.approx(0.2) and height[1] == pytest.approx(height[7]) and height[1] > 0
    assert film_length(None, 24, None) == (96, 24.0) and film_length(None, 10, 2.5) == (25, 10.0)


def test_png_frames_are_the_renders_of_their_settings(gl, folder, tmp_path):
    out = tmp_path / "frames"
    assert main(["animate", str(folder), "-o", str(out), "--frames", "5", "--samples", "1", "--light-elevation", "25"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [f"frame_{k:04d}.png" for k in range(5)]
    base = impasto.build_settings(height_scale=0.04, samples=1, light_elevation=25.0)
    for k, s in enumerate(frame_settings(base, "light", 5)):
        assert np.array_equal(np.asarray(Image.open(out / names[k])), impasto.render(folder, settings=s))
    frames = [np.asarray(Image.open(out / n), int) for n in names]
    assert all(np.abs(a - b).max() > 10 for a, b in zip(frames, frames[1:]))  # the light moved
    # a shorter film into the same folder leaves no frame of the longer one
    assert main(["animate", str(folder), "-o", str(out), "--frames", "2", "--samples", "1"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["frame_0000.png", "frame_0001.png"]


# imageio-ffmpeg's reader leaves its pipes to the garbage collector
@pytest.mark.filterwarnings("ignore::ResourceWarning", "ignore::pytest.PytestUnraisableExceptionWarning")
def test_an_mp4_decodes_to_the_frames_within_the_codec_loss(gl, folder, tmp_path, capsys):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "sweep.mp4"
    assert main(["animate", str(folder), "-o", str(out), "--frames", "12", "--fps", "12", "--samples", "1",
                 "--size", "81x55"]) == 0
    assert "rounded to 80x54" in capsys.readouterr().err
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = reader.__next__()
    assert tuple(meta["size"]) == (80, 54) and meta["fps"] == pytest.approx(12)
    # tagged, so that players do not guess: limited range, BT.709 matrix and primaries, the sRGB curve
    assert "yuv420p(tv, bt709/bt709/iec61966-2-1" in meta["pix_fmt"], meta
    decoded = [np.frombuffer(f, np.uint8).reshape(54, 80, 3) for f in reader]
    assert len(decoded) == 12
    base = impasto.build_settings(height_scale=0.04, samples=1, size=(80, 54))
    for frame, s in zip(decoded, frame_settings(base, "light", 12)):
        mse = np.mean((frame.astype(float) - impasto.render(folder, settings=s).astype(float)) ** 2)
        assert 10 * math.log10(255 ** 2 / max(mse, 1e-12)) >= 35


def test_a_gif_has_one_palette_loops_and_keeps_time(gl, folder, tmp_path):
    out = tmp_path / "turn.gif"
    assert main(["animate", str(folder), "-o", str(out), "--motion", "orbit", "--frames", "6", "--fps", "10",
                 "--samples", "1", "--size", "60x40"]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 6 and im.info["loop"] == 0 and im.info["duration"] == 100 and im.size == (60, 40)
        palettes = []
        for k in range(im.n_frames):
            im.seek(k)
            palettes.append(im.getpalette())
    assert palettes[0] is not None and all(p in (None, palettes[0]) for p in palettes)  # the global one for every frame


@pytest.mark.parametrize("argv, words", [
    (["--motion", "spin"], "invalid choice"),
    (["--frames", "0"], "--frames must be at least 1"),
    (["--fps", "500"], "--fps must be at most 120"),
    (["--frames", "3", "--seconds", "2"], "give frames or seconds, not both"),
])
def test_bad_films_are_refused_and_write_nothing(gl, folder, tmp_path, capsys, argv, words):
    out = tmp_path / "x.mp4"
    try:
        code = main(["animate", str(folder), "-o", str(out), *argv])
    except SystemExit as exc:
        code = exc.code
    assert code in (1, 2) and words in capsys.readouterr().err and not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["painted"]


def test_a_film_stopped_midway_or_without_its_codec_leaves_nothing(gl, folder, tmp_path, monkeypatch, capsys):
    import importlib

    from impasto.folder import resolve_inputs

    animate_module = importlib.import_module("impasto.animate")

    inputs = resolve_inputs(folder)
    base = RenderSettings(samples=1, size=(40, 26))

    def stop(done, total):
        if done == 2:
            raise KeyboardInterrupt

    for name in ("stopped.gif", "stopped.mp4", "frames"):
        with pytest.raises(KeyboardInterrupt):
            animate_module.write_film(inputs, base, "light", 5, 24.0, tmp_path / name, progress=stop)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["painted"]  # no film, no staging copy
    assert main(["animate", str(folder), "-o", str(tmp_path / "bad.avi")]) == 1
    assert "must end in .mp4, .webm, .gif" in capsys.readouterr().err

    def missing():
        raise impasto.ImpastoError(animate_module._INSTALL)

    monkeypatch.setattr(animate_module, "_ffmpeg", missing)
    assert main(["animate", str(folder), "-o", str(tmp_path / "x.webm"), "--frames", "2"]) == 1
    assert "pip install 'impasto[video]'" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["painted"]


def test_the_python_api_yields_frames_or_writes(gl, folder, tmp_path):
    frames = list(impasto.animate(folder, motion="height", frames=4, samples=1))
    assert len(frames) == 4 and frames[0].shape == (36, 54, 3)
    assert np.array_equal(frames[0], impasto.render(folder, height_scale=0.0, samples=1))
    files = impasto.animate(folder, motion="light", frames=3, samples=1, out=tmp_path / "f.gif")
    with Image.open(files[0]) as im:
        assert files == [tmp_path / "f.gif"] and im.n_frames == 3


def test_a_gif_at_24_frames_a_second_plays_at_24(gl, folder, tmp_path):
    # a GIF counts in hundredths: 41.67 ms frames are 40 and 50 ms in turn, a second for every 24 frames
    out = tmp_path / "sweep.gif"
    assert main(["animate", str(folder), "-o", str(out), "--frames", "48", "--fps", "24", "--samples", "1",
                 "--size", "30x20"]) == 0
    with Image.open(out) as im:
        delays = []
        for k in range(im.n_frames):
            im.seek(k)
            delays.append(im.info["duration"])
    assert len(delays) == 48 and set(delays) == {40, 50} and sum(delays[:24]) == sum(delays[24:]) == 1000
    assert all(abs(sum(delays[:k]) - 1000 * k / 24) <= 5 for k in range(49))  # every frame within 5 ms of its time
