"""Nothing lost, nothing half-written: every output switches whole, or not at all, whatever fails.

Faults are injected three ways: by patching the one place impasto writes (``impasto.outputs``), by real
file systems (a full tmpfs, a read-only mount, /proc) where this machine lets a test mount one, and by
refusing permissions to a child process without root's override (capsh drops CAP_DAC_OVERRIDE).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from _make import heights, leftovers, one_line_error, photo, snapshot

import impasto.outputs as outputs
from impasto.cli import main
from impasto.errors import ImpastoError, InputError
from impasto.outputs import Outputs

pytestmark = pytest.mark.usefixtures("gl_context")


@pytest.fixture(scope="module")
def painted(tmp_path_factory):
    """A photo and the folder 'impasto paint' made of it (seed 1), with a file of the user's beside."""
    root = tmp_path_factory.mktemp("painted")
    src = photo(root / "photo.png")
    assert main(["paint", str(src), "-o", str(root / "d"), "--seed", "1"]) == 0
    (root / "d" / "notes.txt").write_text("mine")
    (root / "d" / "sub").mkdir()
    (root / "d" / "sub" / "more.txt").write_text("mine too")
    return root


def full_disk_when(monkeypatch, fails):
    """Make :meth:`Outputs.write` fail as a full disk does for the writes where ``fails(path)`` is true."""
    real_write = Outputs.write

    def write(self, path, data):
        if fails(path):
            raise outputs.cannot_write(path, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
        return real_write(self, path, data)

    monkeypatch.setattr(Outputs, "write", write)


@contextlib.contextmanager
def tmpfs(tmp_path, name, options):
    """A small tmpfs mounted for the test (skips where this machine lets no test mount one)."""
    disk = tmp_path / name
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here (not root, or no CAP_SYS_ADMIN); the patched writes cover it")
    try:
        yield disk
    finally:
        subprocess.run(["umount", str(disk)], check=True)


@pytest.fixture
def work(painted, tmp_path):
    shutil.copytree(painted, tmp_path / "w")
    return tmp_path / "w"


def test_repaint_switches_the_folder_whole_and_keeps_the_users_files(work, capsys):
    before = snapshot(work / "d")
    assert main(["paint", str(work / "photo.png"), "-o", str(work / "d"), "--seed", "2", "--no-preview"]) == 0
    after = snapshot(work / "d")
    assert after["notes.txt"] == before["notes.txt"] and after["sub/more.txt"] == before["sub/more.txt"]
    assert "preview.png" not in after  # --no-preview: the old preview does not stay beside the new painting
    assert after["painting.png"] != before["painting.png"]
    assert json.loads((work / "d" / "params.json").read_text())["params"]["seed"] == 2
    assert leftovers(work, work / "d") == []


@pytest.mark.parametrize("fail_at", ["painting.png", "strokes.json", "preview.png"])
def test_a_write_that_fails_midway_leaves_the_old_painting_whole(work, monkeypatch, capsys, fail_at):
    before = snapshot(work / "d")
    full_disk_when(monkeypatch, lambda path: os.path.basename(path) == fail_at)
    assert main(["paint", str(work / "photo.png"), "-o", str(work / "d"), "--seed", "3"]) == 1
    err = capsys.readouterr().err
    assert f"cannot write '{work / 'd' / fail_at}': No space left on device" in err
    assert snapshot(work / "d") == before
    assert leftovers(work, work / "d") == []


def test_a_failed_switch_leaves_the_old_folder(work, monkeypatch, capsys):
    before = snapshot(work / "d")

    def broken(a, b):
        raise OSError(errno.EIO, os.strerror(errno.EIO), str(b))

    monkeypatch.setattr(outputs, "_exchange", broken)
    assert main(["paint", str(work / "photo.png"), "-o", str(work / "d"), "--seed", "3"]) == 1
    assert "cannot write" in capsys.readouterr().err
    assert snapshot(work / "d") == before and leftovers(work, work / "d") == []


def test_the_two_rename_switch_where_no_exchange_exists(work, monkeypatch):
    monkeypatch.setattr(outputs, "_exchange", lambda a, b: False)
    assert main(["paint", str(work / "photo.png"), "-o", str(work / "d"), "--seed", "4"]) == 0
    assert json.loads((work / "d" / "params.json").read_text())["params"]["seed"] == 4
    assert (work / "d" / "notes.txt").read_text() == "mine" and leftovers(work, work / "d") == []


def test_every_output_is_checked_before_any_work(work, capsys):
    out = work / "out.png"
    out.write_bytes(b"earlier")
    # --save-settings that cannot be written: -o must not have been replaced
    rc = main(["render", str(work / "d"), "-o", str(out), "--save-settings", "/proc/impasto-test.json"])
    assert rc == 1 and out.read_bytes() == b"earlier"
    assert "cannot write '/proc/impasto-test.json'" in capsys.readouterr().err
    # paint into a place it cannot write: refused before a single layer is painted
    rc = main(["paint", str(work / "photo.png"), "-o", "/proc/impasto-test"])
    err = capsys.readouterr().err
    assert rc == 1 and "cannot write '/proc/impasto-test'" in err and "layer" not in err


@pytest.mark.parametrize("argv, role", [
    (["render", "{w}/photo.png", "{w}/h.png", "-o", "{w}/photo.png"], "painting"),
    (["render", "{w}/photo.png", "{w}/h.png", "-o", "{w}/h.png"], "heightfield"),
    (["render", "{w}/d", "-o", "{w}/d/painting.png"], "painting"),
    (["normals", "{w}/h.png", "-o", "{w}/h.png"], "heightfield"),
    (["normals", "{w}/d", "-o", "{w}/d/height.png"], "heightfield"),
    (["paint", "{w}/d/painting.png", "-o", "{w}/d"], "photo"),
    (["export", "{w}/art_basecolor.png", "{w}/h.png", "-o", "{w}/art.gltf"], "painting"),
    (["maps", "{w}/d", "-o", "{w}/d"], "heightfield"),
    (["render", "{w}/d", "-o", "{w}/o.png", "--settings", "{w}/s.json", "--save-settings", "{w}/s.json"], "settings file"),
])
def test_an_output_that_is_an_input_is_refused(work, capsys, argv, role):
    heights(work / "h.png")
    shutil.copy(work / "photo.png", work / "art_basecolor.png")
    (work / "s.json").write_text("{}")
    before = snapshot(work)
    rc = main([a.format(w=work) for a in argv])
    err = capsys.readouterr().err
    assert rc == 1 and f"would overwrite the {role}" in err, err
    assert snapshot(work) == before


def test_multi_file_writers_are_all_or_nothing(work, monkeypatch, capsys):
    heights(work / "h.png")
    real_write = Outputs.write
    calls = []
    full_disk_when(monkeypatch, lambda path: calls.append(path) or len(calls) == 3)  # the third write of each
    before = snapshot(work)
    for argv in (["export", str(work / "photo.png"), str(work / "h.png"), "-o", str(work / "asset.gltf")],
                 ["maps", str(work / "d"), "-o", str(work / "maps")],
                 ["figures", str(work / "d"), "-o", str(work / "figs")]):
        calls.clear()
        assert main(argv) == 1, argv
        assert "No space left on device" in capsys.readouterr().err
        assert snapshot(work) == before, argv  # no .gltf without its .bin, no folder of some maps
    # figures with an unreadable input does not make its folder first
    monkeypatch.setattr(Outputs, "write", real_write)
    assert main(["figures", str(work / "missing.png"), str(work / "h.png"), "-o", str(work / "figs")]) == 1
    assert not (work / "figs").exists() and snapshot(work) == before


def test_a_real_full_disk(tmp_path, capsys):
    """A 256 KiB tmpfs: the painting folder cannot fit; the error says so and nothing stays."""
    with tmpfs(tmp_path, "disk", "size=256k") as disk:
        src = photo(tmp_path / "photo.png", size=(400, 300))
        (disk / "earlier.txt").write_text("earlier")
        rc = main(["paint", str(src), "-o", str(disk / "d")])
        err = capsys.readouterr().err
        assert rc == 1 and "No space left on device" in err and f"'{disk / 'd'}" in err, err
        assert sorted(os.listdir(disk)) == ["earlier.txt"]


def test_a_read_only_file_system(tmp_path, capsys):
    with tmpfs(tmp_path, "ro", "size=64k,ro") as disk:
        src = photo(tmp_path / "photo.png")
        for argv in (["paint", str(src), "-o", str(disk / "d")], ["glsl", "-o", str(disk / "x.glsl")]):
            assert main(argv) == 1
            assert "Read-only file system" in capsys.readouterr().err


def test_a_folder_without_write_permission_for_a_process_without_root_override(tmp_path):
    """CI runs as root, who writes anywhere: the child drops CAP_DAC_OVERRIDE (capsh) to see permissions."""
    locked = tmp_path / "locked"
    locked.mkdir()
    src = photo(tmp_path / "photo.png")
    heights(tmp_path / "h.png")
    os.chmod(locked, 0o555)
    if os.geteuid() == 0:
        capsh = shutil.which("capsh")
        if capsh is None:
            pytest.skip("running as root without capsh: cannot take away root's permission override")
        prefix = [capsh, "--drop=cap_dac_override,cap_dac_read_search", "--", "-c", 'exec "$0" "$@"', sys.executable]
    else:
        prefix = [sys.executable]
    proc = subprocess.run([*prefix, "-m", "impasto.cli", "render", str(src), str(tmp_path / "h.png"), "-o", str(locked / "o.png")],
                          capture_output=True, text=True, timeout=120)
    line = one_line_error(proc, "render")
    assert f"cannot write '{locked / 'o.png'}': Permission denied" in line
    assert os.listdir(locked) == []


def test_names_too_long_for_the_file_system(tmp_path, capsys):
    src = photo(tmp_path / "photo.png")
    heights(tmp_path / "h.png")
    ok = tmp_path / ("n" * 251 + ".png")  # 255 bytes: the longest name; its staging copy's name is short
    assert main(["render", str(src), str(tmp_path / "h.png"), "-o", str(ok)]) == 0 and ok.is_file()
    long = tmp_path / ("n" * 300 + ".png")
    assert main(["render", str(src), str(tmp_path / "h.png"), "-o", str(long)]) == 1
    assert "is longer than the 255 bytes" in capsys.readouterr().err
    assert leftovers(tmp_path) == []


def test_outputs_refuse_devices_and_folders(tmp_path):
    with pytest.raises(InputError, match="not a regular file"):
        Outputs().file("/dev/null")
    with pytest.raises(InputError, match="is a folder"):
        Outputs().file(tmp_path)
    with pytest.raises(InputError, match="given twice"):
        out = Outputs()
        out.file(tmp_path / "a.png")
        out.file(tmp_path / "a.png")
    out.abort()
    assert leftovers(tmp_path) == []


def test_leftovers_of_a_killed_process_are_removed_by_the_next_write(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)  # a process that has ended: its staging copies are leftovers
    (tmp_path / f".impasto-{pid}-abc.png").write_bytes(b"half")
    (tmp_path / f".impasto-{pid}-folder").mkdir()
    (tmp_path / f".impasto-{pid}-folder" / "painting.png").write_bytes(b"half")
    live = tmp_path / f".impasto-{os.getpid()}-mine.png"  # this process's own: still being written
    live.write_bytes(b"in use")
    from impasto.io import write_png

    write_png(tmp_path / "x.png", np.zeros((2, 2), np.uint8))
    assert leftovers(tmp_path) == [str(live)]


def test_concurrent_paints_into_one_folder_leave_one_whole_painting(tmp_path):
    src = photo(tmp_path / "photo.png")
    procs = [subprocess.Popen([sys.executable, "-m", "impasto.cli", "paint", str(src), "-o", str(tmp_path / "d"),
                               "--seed", str(seed)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for seed in (1, 2)]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    seed = json.loads((tmp_path / "d" / "params.json").read_text())["params"]["seed"]
    assert main(["paint", str(src), "-o", str(tmp_path / f"ref{seed}"), "--seed", str(seed)]) == 0
    for name in ("painting.png", "height.png", "strokes.json"):  # every file is of the painting params.json names
        assert (tmp_path / "d" / name).read_bytes() == (tmp_path / f"ref{seed}" / name).read_bytes(), name
    assert leftovers(tmp_path, tmp_path / "d") == []


def test_a_failed_render_leaves_the_gl_context_clean(gl, tmp_path):
    import impasto

    args = (np.full((4, 4, 3), 200, np.uint8), np.zeros((4, 4)))
    before = impasto.render(*args, mode="texture", samples=1)
    with pytest.raises(ImpastoError, match="16384"):
        impasto.render(np.zeros((2, 16400, 3), np.uint8), np.zeros((4, 4)), samples=1, size=(8, 8))
    with pytest.raises(ImpastoError, match="--samples 1"):
        impasto.render(np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4)), size=(16384, 16384), camera="oblique")
    assert (impasto.render(*args, mode="texture", samples=1) == before).all()


def test_outputs_through_symbolic_links_replace_what_they_point_to(work):
    real = work / "real"
    shutil.copytree(work / "d", real)
    (work / "link").symlink_to(real, target_is_directory=True)
    assert main(["paint", str(work / "photo.png"), "-o", str(work / "link"), "--seed", "5"]) == 0
    assert (work / "link").is_symlink()  # the link stays, and leads to the new painting
    assert json.loads((real / "params.json").read_text())["params"]["seed"] == 5 and (real / "notes.txt").is_file()
    (work / "out.png").symlink_to(work / "target.png")
    assert main(["render", str(work / "d"), "-o", str(work / "out.png")]) == 0
    assert (work / "out.png").is_symlink() and (work / "target.png").stat().st_size > 0
    assert leftovers(work, real) == []


def test_a_folder_made_by_another_process_between_check_and_rename_is_replaced_whole(tmp_path, monkeypatch):
    """The race two paints into one new folder run: both see no folder, one renames its copy into place
    first; the other's rename then meets a folder, and replaces it as it would any earlier one."""
    from pathlib import Path

    from impasto.outputs import Outputs

    final = tmp_path / "d"
    with Outputs() as first:
        folder = first.folder(final, owned=("a.txt",))
        first.write(folder / "a.txt", "first")
    real_exists = Path.exists
    monkeypatch.setattr(Path, "exists", lambda self: False if self == final else real_exists(self))
    with Outputs() as second:
        folder = second.folder(final, owned=("a.txt",))
        second.write(folder / "a.txt", "second")
    monkeypatch.undo()
    assert sorted(p.name for p in final.iterdir()) == ["a.txt"] and (final / "a.txt").read_text() == "second"
    assert leftovers(tmp_path) == []
