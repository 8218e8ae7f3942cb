"""strokes.json as the painting itself: a replay of strokes.json + params.json gives the folder's painting and
heights bit for bit; a paint film's frames are the replays of their strokes; a repaint at scale k is the
same strokes, k times larger; a strokes.json edited by hand is refused by stroke, never crashes."""

import json

import numpy as np
import pytest
from helpers.references import shapes
from PIL import Image

import impasto
from impasto.animate import paint_schedule
from impasto.cli import main
from impasto.folder import write_painting_folder
from impasto.io import read_height, read_painting
from impasto.painter.replay import Replay, read_record, replay


def bundled_photo():
    """The photo impasto ships (a camera's, not drawn for the test), small."""
    from impasto.samples import demo_photo_path

    return np.asarray(Image.open(demo_photo_path()).convert("RGB").resize((96, 64), Image.LANCZOS))


@pytest.fixture(scope="module")
def painted(tmp_path_factory, gl_context):
    """A painting folder of the synthetic shapes, impressionist."""
    d = tmp_path_factory.mktemp("painted") / "shapes"
    write_painting_folder(impasto.paint(shapes(96, 64), style="impressionist", seed=2), d)
    return d


@pytest.mark.parametrize("style", sorted(impasto.STYLES))
@pytest.mark.parametrize("photo", ["shapes", "bundled"])
def test_a_replay_of_the_record_gives_the_folder_bit_for_bit(gl, tmp_path, style, photo):
    img = shapes(96, 64) if photo == "shapes" else bundled_photo()
    write_painting_folder(impasto.paint(img, style=style, seed=1), tmp_path)
    # the replay reads strokes.json and params.json alone
    (tmp_path / "painting.png").rename(tmp_path / "kept_painting.png")
    (tmp_path / "height.png").rename(tmp_path / "kept_height.png")
    again = replay(tmp_path)
    assert np.array_equal(again.painting, read_painting(tmp_path / "kept_painting.png"))
    assert np.array_equal(again.height, read_height(tmp_path / "kept_height.png"))
    assert again.height_scale == json.loads((tmp_path / "params.json").read_text())["height_scale"]


def test_strokes_laid_in_pieces_give_the_strokes_laid_at_once(gl, painted):
    record = read_record(painted)
    with Replay(record) as a, Replay(record) as b:
        for n in (1, 7, 500, record.stroke_count // 2, record.stroke_count):
            a.advance(n)
        b.advance(record.stroke_count)
        assert all(np.array_equal(x, y) for x, y in zip(a.canvas(), b.canvas()))
    half = replay(painted, strokes=record.stroke_count // 2)
    assert not np.array_equal(half.painting, read_painting(painted / "painting.png"))  # (so the test can fail)


def test_the_schedule_paints_even_areas_and_stops_at_each_layer_end(gl, painted):
    record = read_record(painted)
    counts = paint_schedule(record.batches, 48, pause=3)
    assert len(counts) == 48 and counts[-1] == record.stroke_count and all(b >= a for a, b in zip(counts, counts[1:]))
    ends, total = [], 0
    for b in record.batches:
        total += len(b)
        if ends and ends[-1][0] == b.layer:
            ends[-1] = (b.layer, total)
        else:
            ends.append((b.layer, total))
    for _, end in ends[:-1]:  # each layer's last stroke ends a frame, held 3 frames more
        k = counts.index(end)
        assert counts[k : k + 4] == [end] * 4
    # the painted area a frame is even: between moving frames it varies by less than the largest stroke
    area = np.concatenate([2 * b.strokes.radius * (np.linalg.norm(np.diff(b.strokes.points, axis=1), axis=2).sum(1)
                                                   + 2 * b.strokes.radius) for b in record.batches])
    cum = np.concatenate([[0], np.cumsum(area)])
    steps = np.diff([cum[n] for n in sorted(set(counts))])
    plain = steps[np.isin(sorted(set(counts))[1:], [e for _, e in ends], invert=True)]
    assert plain.max() - np.median(plain) <= area.max() + 1e-6, (plain.max(), np.median(plain), area.max())
    # the first layer's few large strokes take as many frames as their area asks, not one
    first = counts.index(ends[0][1])
    assert first >= 0.3 * 48 * cum[ends[0][1]] / cum[-1]


def test_each_frame_of_a_paint_film_is_its_strokes_rendered_and_the_last_is_impasto_render(gl, painted, tmp_path):
    record = read_record(painted)
    options = dict(light_azimuth=30.0, light_elevation=25.0, samples=1)
    frames = list(impasto.animate(painted, motion="paint", frames=6, hold=0.5, fps=4, **options))
    schedule = paint_schedule(record.batches, 6, pause=1)  # (0.25 s a layer's rest at 4 fps: one frame)
    assert len(frames) == 6 + 2  # and the hold: 0.5 s at 4 fps
    for k in (0, 2, 5):
        p = replay(painted, strokes=schedule[k])
        with Replay(record) as r:
            r.advance(schedule[k])
            shown_painting, shown_height = r.surface()
        assert np.array_equal(shown_painting, p.painting)
        expected = impasto.render(shown_painting, shown_height, height_scale=record.height_scale, **options)
        assert np.array_equal(frames[k], expected), k
    assert not np.array_equal(frames[0], frames[5])
    assert np.array_equal(frames[-1], impasto.render(painted, **options)) and np.array_equal(frames[-1], frames[-3])


def test_repaint_at_two_and_four_is_the_same_strokes_larger(gl, painted, tmp_path):
    original = read_painting(painted / "painting.png").astype(np.float64)
    strokes = json.loads((painted / "strokes.json").read_text())["strokes"]
    for k in (2, 4):
        out = tmp_path / f"x{k}"
        assert main(["repaint", str(painted), "-o", str(out), "--scale", str(k), "--no-preview"]) == 0
        big = read_painting(out / "painting.png")
        assert big.shape == (64 * k, 96 * k, 3)
        down = np.asarray(Image.fromarray(big).resize((96, 64), Image.BOX)).astype(np.float64)
        diff = np.linalg.norm(down - original, axis=2).mean()
        assert diff < 4.0, (k, diff)  # sRGB levels: strokes' edges anti-aliased at another size
        again = json.loads((out / "strokes.json").read_text())["strokes"]
        assert len(again) == len(strokes)
        for a, b in zip(strokes[::97], again[::97]):
            assert b["order"] == a["order"] and b["radius"] == k * a["radius"] and b["color"] == a["color"]
            assert np.allclose(np.array(b["points"]), k * np.array(a["points"]), atol=0.006)
        # the larger folder is itself a complete record: its replay gives its files
        assert np.array_equal(replay(out).painting, big)
        # the relief in object units (the painting 1 unit tall) is the same relief: its mean within 10 % (its
        # highest point, one texel's brush peak, is read off a texture sampled at another size)
        def relief(d):
            return read_height(d / "height.png").mean() * json.loads((d / "params.json").read_text())["height_scale"]
        assert abs(relief(out) / relief(painted) - 1) < 0.1, (relief(out), relief(painted))


def _edited(painted, tmp_path, edit):
    d = tmp_path / "edited"
    d.mkdir(exist_ok=True)
    for name in ("params.json", "painting.png", "height.png"):
        (d / name).write_bytes((painted / name).read_bytes())
    data = json.loads((painted / "strokes.json").read_text())
    edit(data)
    (d / "strokes.json").write_text(json.dumps(data))
    return d


def _set(index, field, value):
    def edit(data):
        data["strokes"][index][field] = value
    return edit


def _drop(index, field):
    def edit(data):
        del data["strokes"][index][field]
    return edit


def _million(data):
    data["strokes"] = [{"order": i} for i in range(1_000_000)]  # refused by their count, before any is read


def _old(data):
    del data["format"]


@pytest.mark.parametrize("edit, words", [
    (_drop(5, "points"), ["stroke 5", "lacks 'points'"]),
    (_set(7, "points", [[1.0, float("nan")]]), ["stroke 7", "finite"]),
    (_set(3, "radius", 0), ["stroke 3", "radius", "0.5"]),
    (_set(3, "radius", 1e9), ["stroke 3", "radius", "1000000000.0"]),
    (_set(9, "color", [1, 2]), ["stroke 9", "color"]),
    (_set(2, "batch", 5), ["stroke 2", "batch 5"]),
    (_set(4, "points", []), ["stroke 4", "points"]),
    (_set(4, "points", [[1e7, 3.0]]), ["stroke 4", "far outside"]),
    (_million, ["1,000,000 strokes", "at most"]),
    (_old, ["older impasto", "paint the photo again"]),
])
def test_a_hand_edited_record_is_refused_by_stroke(gl, painted, tmp_path, capsys, edit, words):
    d = _edited(painted, tmp_path, edit)
    out = tmp_path / "out"
    assert main(["repaint", str(d), "-o", str(out), "--scale", "2"]) == 1
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert not out.exists()
    assert main(["animate", str(d), "--motion", "paint", "-o", str(tmp_path / "f.gif")]) == 1
    assert not (tmp_path / "f.gif").exists()


def test_folders_that_cannot_be_replayed_say_why(gl, painted, tmp_path, capsys):
    captured = tmp_path / "captured"
    captured.mkdir()
    for name in ("painting.png", "height.png"):
        (captured / name).write_bytes((painted / name).read_bytes())
    assert main(["animate", str(captured), "--motion", "paint", "-o", str(tmp_path / "f.gif")]) == 1
    assert "records no strokes" in capsys.readouterr().err
    assert main(["animate", str(painted), "--motion", "light", "--hold", "1", "-o", str(tmp_path / "f.gif")]) == 1
    assert "hold is for the paint motion" in capsys.readouterr().err
    assert main(["repaint", str(painted), "-o", str(tmp_path / "r"), "--scale", "1.3"]) == 1
    assert "scale must make whole pixels of the 96x64 painting; got 1.3" in capsys.readouterr().err
    for scale, words in (("0.5", "--scale must be at least 1; got '0.5'"), ("17", "--scale must be at most 16")):
        with pytest.raises(SystemExit):
            main(["repaint", str(painted), "-o", str(tmp_path / "r"), "--scale", scale])
        assert words in capsys.readouterr().err
    assert not (tmp_path / "r").exists() and not (tmp_path / "f.gif").exists()


def test_the_cli_writes_a_paint_film_and_a_larger_folder(gl, painted, tmp_path, capsys):
    assert main(["animate", str(painted), "--motion", "paint", "-o", str(tmp_path / "frames"), "--seconds", "0.5",
                 "--hold", "0.25", "--fps", "8", "--samples", "1"]) == 0
    assert len(list((tmp_path / "frames").glob("frame_*.png"))) == 4 + 2
    assert "6 frames" in capsys.readouterr().err
    assert main(["repaint", str(painted), "-o", str(tmp_path / "big"), "--scale", "2"]) == 0
    err = capsys.readouterr().err
    assert "repainted 192x128" in err and "stroke" in err
    assert {p.name for p in (tmp_path / "big").iterdir()} >= {"painting.png", "height.png", "normal.png", "strokes.json",
                                                              "strokes.svg", "params.json", "preview.png"}
    assert json.loads((tmp_path / "big" / "params.json").read_text())["size"] == [192, 128]
