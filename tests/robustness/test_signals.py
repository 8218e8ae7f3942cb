"""Signals mid-write: SIGINT, SIGTERM and SIGHUP clean up at once; SIGKILL leaves only hidden staging
copies, which the next run removes. In every case the earlier painting stays whole."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time

import pytest
from _make import leftovers, photo, snapshot

from impasto.cli import main

pytestmark = pytest.mark.usefixtures("gl_context")


def _start(src, out, seed):
    return subprocess.Popen([sys.executable, "-m", "impasto.cli", "paint", str(src), "-o", str(out), "--seed", str(seed)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)


def _wait_for_staging(proc, folder, timeout=60.0) -> bool:
    """Wait until the child has made its staging folder beside ``folder`` (its outputs are being written)."""
    end = time.monotonic() + timeout
    mine = f".impasto-{proc.pid}-"
    while time.monotonic() < end and proc.poll() is None:
        if any(mine in name for name in leftovers(folder.parent)):
            return True
        time.sleep(0.002)
    return False


@pytest.fixture(scope="module")
def earlier(tmp_path_factory):
    root = tmp_path_factory.mktemp("signals")
    src = photo(root / "photo.png", size=(160, 120))
    assert main(["paint", str(src), "-o", str(root / "d"), "--seed", "1"]) == 0
    return root, src, snapshot(root / "d")


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGHUP, 128 + signal.SIGHUP),
                                       (signal.SIGINT, 130)])
def test_term_hup_and_int_clean_up_at_once(earlier, sig, code, tally):
    root, src, before = earlier
    proc = _start(src, root / "d", seed=7)
    assert _wait_for_staging(proc, root / "d")
    time.sleep(0.3)  # inside the painting, with the staging folder in place
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.fail("the painting finished before the signal came; use a larger photo")
    assert proc.returncode == code, err
    assert "Traceback" not in err and "nothing was written" in err, err
    assert snapshot(root / "d") == before
    assert leftovers(root, root / "d") == []
    tally(f"signal {signal.Signals(sig).name} mid-paint", 1, "old folder intact, nothing left")


def test_kill_at_random_moments_never_breaks_the_folder_and_the_next_run_cleans_up(earlier, tally):
    """SIGKILL cannot be caught: wherever it lands (painting, writing the staging folder, switching),
    the folder is the old painting or the new one, whole, and the next run removes the leftovers."""
    root, src, before = earlier
    rng = random.Random(1)
    t = time.monotonic()
    subprocess.run([sys.executable, "-m", "impasto.cli", "paint", str(src), "-o", str(root / "timing"), "--seed", "9"],
                   check=True, capture_output=True)
    full = time.monotonic() - t
    outcomes = {"old": 0, "new": 0}
    kills = 6
    for k in range(kills):
        proc = _start(src, root / "d", seed=9)
        assert _wait_for_staging(proc, root / "d")
        time.sleep(rng.uniform(0.3, 1.1) * full)  # from mid-painting to past the switch
        proc.kill()
        proc.communicate(timeout=60)
        now = snapshot(root / "d")
        new = snapshot(root / "timing")
        assert now in (before, new), f"kill {k}: the folder is neither the old painting nor the new one"
        outcomes["old" if now == before else "new"] += 1
        if now != before:  # the new painting landed: put the old one back for the next kill
            assert main(["paint", str(src), "-o", str(root / "d"), "--seed", "1"]) == 0
    # the next run in that place removes what the killed ones left
    assert main(["paint", str(src), "-o", str(root / "d"), "--seed", "1"]) == 0
    assert leftovers(root, root / "d") == []
    assert snapshot(root / "d") == before
    tally("SIGKILL at random moments of a paint", kills, f"old {outcomes['old']}, new {outcomes['new']}, never mixed")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stop_that_lands_inside_exec_still_exits_with_the_commands_status(tmp_path, sig, code):
    """A Ctrl-C or SIGTERM that lands while a module is imported mid-command lands inside dataclasses'
    exec() of a string. Raised there as a plain KeyboardInterrupt, it left CPython's mark of an unhandled
    Ctrl-C set: under ``python -m`` the process then killed itself with SIGINT at exit (-2) instead of
    exiting with 130."""
    pkg = tmp_path / "runs_impasto"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "__main__.py").write_text(
        "import runpy\n"
        "from impasto.cli.commands import COMMANDS\n"
        "def stopped(args):\n"
        f"    exec('import signal; signal.raise_signal({int(sig)})')\n"
        "COMMANDS['maps'] = stopped\n"
        "runpy.run_module('impasto.cli', run_name='__main__', alter_sys=True)\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-m", "runs_impasto", "maps", "p.png", "-o", str(tmp_path / "o")],
                          capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    assert "nothing was written" in proc.stderr and "Traceback" not in proc.stderr
