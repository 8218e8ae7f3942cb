"""What the benchmarks share: one synthetic painting and one way to time GPU work."""

from __future__ import annotations

import time

import numpy as np


def synthetic_inputs(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A square ``n x n`` random painting (uint8 RGB) and a wavy heightfield with noise (float32 in [0, 1])."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:n, 0:n]
    height = (0.5 + 0.25 * np.sin(x / 9.0) * np.cos(y / 13.0) + 0.05 * rng.random((n, n))).astype(np.float32)
    painting = rng.integers(0, 256, (n, n, 3)).astype(np.uint8)
    return painting, height


def gpu_times(ctx, fn, reps: int, warmup: int = 2) -> list[float]:
    """Seconds of ``reps`` calls of ``fn`` after ``warmup`` calls, each timed to ``ctx.finish()``."""
    for _ in range(warmup):
        fn()
    ctx.finish()
    out = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ctx.finish()
        out.append(time.perf_counter() - t)
    return out
