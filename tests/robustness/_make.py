"""Small inputs and helpers the robustness tests share (made here, never downloaded)."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def photo(path: Path, size=(40, 30), seed: int = 0) -> Path:
    """A small colourful photo: smooth gradients and a few discs, so the painter paints real strokes."""
    w, h = size
    y, x = np.mgrid[0:h, 0:w] / max(w, h)
    rng = np.random.default_rng(seed)
    img = np.stack([x, y, 1 - x * y], axis=-1)
    for _ in range(4):
        cx, cy, r = rng.random() * w, rng.random() * h, 3 + rng.random() * 6
        mask = (np.mgrid[0:h, 0:w][1] - cx) ** 2 + (np.mgrid[0:h, 0:w][0] - cy) ** 2 < r * r
        img[mask] = rng.random(3)
    Image.fromarray(np.rint(img * 255).astype(np.uint8)).save(path)
    return path


def heights(path: Path, size=(40, 30)) -> Path:
    w, h = size
    y, x = np.mgrid[0:h, 0:w]
    Image.fromarray(np.rint((0.5 + 0.5 * np.sin(x / 3.0) * np.cos(y / 4.0)) * 65535).astype(np.uint16)).save(path)
    return path


def _content(p: Path) -> bytes:
    if p.name == "params.json":  # the same painting made twice differs only in its timings and its source's path
        data = json.loads(p.read_text())
        data.pop("source", None)
        for layer in data.get("layers", []):
            layer.pop("seconds", None)
        return json.dumps(data, sort_keys=True).encode()
    return p.read_bytes()


def snapshot(folder: Path) -> dict[str, str]:
    """Every entry under ``folder`` (hidden ones too) with a digest of its bytes: equal snapshots, equal trees."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        out[rel] = hashlib.sha256(_content(p)).hexdigest() if p.is_file() else "dir"
    return out


def leftovers(*folders: Path) -> list[str]:
    """Hidden staging entries of impasto in these folders."""
    return sorted(str(p) for f in folders if f.is_dir() for p in f.iterdir() if p.name.startswith(".impasto-"))


def cli(*args, timeout: float = 120, env=None, **kw) -> subprocess.CompletedProcess:
    """``impasto ARGS`` in a child process (what a user runs), its output captured."""
    return subprocess.run([sys.executable, "-m", "impasto.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **(env or {})}, stdin=subprocess.DEVNULL, **kw)


def one_line_error(proc, command: str) -> str:
    """The error a failed command printed, checked to be impasto's own one-line error (no traceback)."""
    assert proc.returncode != 0, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith(f"impasto {command}: ")]
    assert lines, proc.stderr
    return lines[-1]
