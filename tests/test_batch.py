"""impasto batch on real Dask workers on 127.0.0.1: outputs equal the single commands', failures and a
killed worker do not stop a batch, a rerun does only what is missing, nothing half-written is left."""

import json
import os
import signal
import threading
import time

import numpy as np
import pytest
from PIL import Image

from impasto.cli import main

distributed = pytest.importorskip("distributed")


def _photos(folder, n=3, size=(64, 48)):
    folder.mkdir(exist_ok=True)
    paths = []
    for k in range(n):
        y, x = np.mgrid[0:size[1], 0:size[0]]
        img = np.stack([(x * 3 + k * 20) % 256, (y * 4) % 256, (200 - x) % 256], -1).astype(np.uint8)
        Image.fromarray(img).save(folder / f"p{k}.png")
        paths.append(folder / f"p{k}.png")
    return paths


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       host="127.0.0.1", silence_logs=50)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def _same_painting(a, b):
    for name in ("painting.png", "height.png", "normal.png", "strokes.json", "strokes.svg", "preview.png"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    pa, pb = json.loads((a / "params.json").read_text()), json.loads((b / "params.json").read_text())
    for p in (pa, pb):
        for layer in p["layers"]:
            layer.pop("seconds")
    assert pa == pb


def test_a_batch_equals_the_single_commands_and_survives_a_bad_photo(client, tmp_path):
    from impasto.cli.batch import run

    photos = _photos(tmp_path / "in")
    (tmp_path / "in" / "bad.png").write_bytes(b"not a png")
    out = tmp_path / "out"
    rows = run([str(p) for p in photos] + [str(tmp_path / "in" / "bad.png")], out, options=["--seed", "3"], client=client)
    assert [r["status"] for r in rows] == ["done", "done", "done", "failed"]
    assert "is not an image impasto can read" in rows[3]["error"] and not (out / "bad").exists()
    for p in photos:
        assert main(["paint", str(p), "-o", str(tmp_path / "single" / p.stem), "--seed", "3"]) == 0
        _same_painting(out / p.stem, tmp_path / "single" / p.stem)
    lines = [json.loads(x) for x in (out / "manifest.jsonl").read_text().splitlines()]
    assert [x["name"] for x in lines] == ["p0", "p1", "p2", "bad"] and all("worker" in x for x in lines)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging left
    # a rerun does only what is missing: the mended photo
    Image.open(photos[0]).save(tmp_path / "in" / "bad.png")
    before = (out / "p1" / "painting.png").stat().st_mtime_ns
    rows = run([str(p) for p in photos] + [str(tmp_path / "in" / "bad.png")], out, options=["--seed", "3"], client=client)
    assert [r["status"] for r in rows] == ["skipped", "skipped", "skipped", "done"]
    assert (out / "p1" / "painting.png").stat().st_mtime_ns == before
    # a photo replaced under the same name is another input: its painting is made again, of the new photo
    Image.fromarray(np.asarray(Image.open(photos[2]))[::-1].copy()).save(photos[1])
    rows = run([str(p) for p in photos], out, options=["--seed", "3"], client=client)
    assert [r["status"] for r in rows] == ["skipped", "done", "skipped"]
    assert main(["paint", str(photos[1]), "-o", str(tmp_path / "single" / "new1"), "--seed", "3"]) == 0
    _same_painting(out / "p1", tmp_path / "single" / "new1")


def test_a_killed_worker_loses_no_item(client, tmp_path):
    from impasto.cli.batch import run

    photos = _photos(tmp_path / "in", n=4, size=(300, 200))
    pids = list(client.run(os.getpid).values())
    result, arrived = {}, {}

    def progress(event, info):
        if event == "item":
            arrived[info["name"]] = time.monotonic()

    thread = threading.Thread(target=lambda: result.update(rows=run([str(p) for p in photos], tmp_path / "out", client=client,
                                                                     progress=progress)))
    thread.start()
    time.sleep(1.5)  # the first items are running
    assert thread.is_alive()  # the batch is not over: the kill lands mid-batch
    killed = time.monotonic()
    os.kill(pids[0], signal.SIGKILL)
    thread.join(timeout=240)
    assert [r["status"] for r in result["rows"]] == ["done"] * 4
    # what the killed worker finished, it finished before the kill (its result may still have been on its way
    # to the client when the kill landed: a few milliseconds); the rest was done elsewhere
    by_killed = [r["name"] for r in result["rows"] if r["worker"].endswith(f":{pids[0]}")]
    assert all(arrived[name] < killed + 0.25 for name in by_killed), (by_killed, arrived, killed)
    assert any(t > killed for t in arrived.values())
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["manifest.jsonl", "p0", "p1", "p2", "p3"]


def test_the_command_line_and_its_errors(tmp_path, capsys, monkeypatch):
    photos = _photos(tmp_path / "in", n=2)
    manifest = tmp_path / "list.jsonl"
    manifest.write_text("".join(json.dumps({"path": str(p), "style": "pointillist"}) + "\n" for p in photos))
    assert main(["batch", str(manifest), "-o", str(tmp_path / "out"), "--workers", "1", "--then", "render:top", "--then", "web:oblique",
                 "--then", "animate:paint", "--seed", "1"]) == 0
    assert (tmp_path / "out" / "p0" / "render_top.png").is_file()
    with Image.open(tmp_path / "out" / "p0" / "paint.gif") as film:  # 2 s of painting at 12 fps, the finished painting held 2 s
        first = np.asarray(film.convert("RGB"), float)
        durations = []
        for k in range(film.n_frames):
            film.seek(k)
            durations.append(film.info["duration"])
        last = np.asarray(film.convert("RGB"), float)
        assert film.size == (360, 240)
    # 24 frames of painting, the last of them held 2 s more (the GIF keeps a held frame as one frame)
    assert len(durations) == 24 and sum(durations) == 4000 and durations[-1] >= 2000, durations
    assert np.abs(first - last).mean() > 5  # it grows: the first frame is not the finished painting
    assert '"camera":{"preset":"oblique"}' in (tmp_path / "out" / "p1" / "page.html").read_text()
    assert json.loads((tmp_path / "out" / "p1" / "params.json").read_text())["params"]["style"] == "pointillist"
    capsys.readouterr()
    for step in ("sing:loud", "animate:walk"):
        assert main(["batch", str(photos[0]), "-o", str(tmp_path / "x"), "--then", step]) == 1
        assert "--then must be one of" in capsys.readouterr().err
    assert main(["batch", str(photos[0]), "-o", str(tmp_path / "y"), "--scheduler", "tcp://127.0.0.1:9"]) == 1
    assert "no Dask scheduler at tcp://127.0.0.1:9" in capsys.readouterr().err
    assert not (tmp_path / "y").exists()  # a batch that could not start leaves no OUT
    import importlib

    batch = importlib.import_module("impasto.cli.batch")

    def missing():
        raise batch.ImpastoError(batch._INSTALL)

    monkeypatch.setattr(batch, "_dask", missing)
    assert main(["batch", str(photos[0]), "-o", str(tmp_path / "z")]) == 1
    assert "pip install 'impasto[batch]'" in capsys.readouterr().err


def test_a_batch_over_an_earlier_batch_ignores_what_is_not_a_painting(client, tmp_path, capsys):
    from impasto.cli.batch import run

    _photos(tmp_path / "in", n=2)
    (tmp_path / "in" / "notes.txt").write_text("a photo's notes")
    first = run([str(tmp_path / "in" / "*")], tmp_path / "out", client=client)
    assert [(r["input"].split("/")[-1], r["status"]) for r in first] == [("p0.png", "done"), ("p1.png", "done"),
                                                                          ("notes.txt", "ignored")]
    assert first[-1]["note"] == "not an image" and not (tmp_path / "out" / "notes").exists()
    # every entry of the earlier batch's folder: its manifest is no painting
    assert main(["batch", str(tmp_path / "out" / "*"), "-o", str(tmp_path / "renders"), "--job", "render", "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert f"ignoring {tmp_path / 'out' / 'manifest.jsonl'}: not a painting folder" in err and "1 ignored" in err
    rows = [json.loads(line) for line in (tmp_path / "renders" / "manifest.jsonl").read_text().splitlines()]
    assert [r["status"] for r in rows] == ["done", "done", "ignored"]
    assert (tmp_path / "renders" / "p0" / "render.png").is_file()


class _Stop:
    """A progress callback that raises KeyboardInterrupt (a Ctrl-C) at the given event."""

    def __init__(self, at):
        self.at = at

    def __call__(self, event, info):
        if event == self.at:
            raise KeyboardInterrupt


def test_a_stopped_batch_leaves_out_as_it_was_or_its_finished_items(client, tmp_path):
    from impasto.cli.batch import run

    photos = [str(p) for p in _photos(tmp_path / "in", n=3)]
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt) as stopped:  # before any item finished: OUT was not there, and is not
        run(photos, out, client=client, progress=_Stop("start"))
    assert not out.exists() and stopped.value.__notes__ == ["nothing was written"]
    # after the first item, on its own cluster (as the command line runs), whose workers stop with it
    with pytest.raises(KeyboardInterrupt) as stopped:  # the finished item, and a manifest to resume from
        run(photos, out, workers=1, progress=_Stop("item"))
    names = sorted(p.name for p in out.iterdir())
    kept = [n for n in names if n != "manifest.jsonl"]
    assert "manifest.jsonl" in names and 1 <= len(kept) <= 2, names  # no staging folders, no half-made items
    assert all((out / name / "batch.json").is_file() and (out / name / "painting.png").is_file() for name in kept)
    rows = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]
    assert sorted(r["status"] for r in rows) == ["done"] * len(kept) + ["not run"] * (3 - len(kept))
    assert f"{len(kept)} finished item(s) kept in" in stopped.value.__notes__[-1]
    again = run(photos, out, client=client)  # the same batch again does the rest
    assert sorted(r["status"] for r in again) == ["done"] * (3 - len(kept)) + ["skipped"] * len(kept)
