"""A private X display for the viewer's tests and benchmarks on machines without a screen (not shipped:
a user runs ``xvfb-run impasto view ...`` or has a screen)."""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import time
from pathlib import Path


class NoDisplayError(RuntimeError):
    """Neither a DISPLAY nor Xvfb is there."""


@contextlib.contextmanager
def virtual_display(screen: str = "1920x1080x24"):
    """Yield an X display for windows: ``$DISPLAY`` if set, else a private Xvfb started here and stopped
    after. Raises :class:`NoDisplayError` when there is neither (install xvfb)."""
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        raise NoDisplayError("no DISPLAY and no Xvfb to open a window on: apt-get install xvfb, or run with a screen")
    number = next(n for n in range(90, 200)
                  if not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists())
    proc = subprocess.Popen([xvfb, f":{number}", "-screen", "0", screen, "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(200):
            if Path(f"/tmp/.X11-unix/X{number}").exists():
                break
            time.sleep(0.05)
        yield f":{number}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)
