"""Batches: items per minute of ``impasto batch --job paint`` with 1 and 2 local workers, and the
scheduling overhead per item for tiny items (64x64 photos), each measured on a warm local cluster.

    python benchmarks/bench_batch.py [--items 8]

The photos are the bundled one (600x400) under different seeds' names (copies), so every item is the
same work; the overhead is a batch's time per tiny item less that item's own painting time (as the
manifest reports it).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--items", type=int, default=8)
    args = ap.parse_args()
    import distributed
    from PIL import Image

    from impasto.cli.batch import run
    from impasto.samples import demo_photo_path

    work = Path(tempfile.mkdtemp(prefix="impasto-bench-batch-"))
    (work / "big").mkdir()
    (work / "tiny").mkdir()
    for k in range(args.items):
        shutil.copy(demo_photo_path(), work / "big" / f"p{k}.png")
        Image.open(demo_photo_path()).convert("RGB").resize((64, 64)).save(work / "tiny" / f"t{k}.png")
    rows = []
    for workers in (1, 2):
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                                           silence_logs=50)
        client = distributed.Client(cluster)
        try:
            run([str(work / "tiny" / "t0.png")], work / f"warm{workers}", client=client)  # workers import impasto, make EGL
            t = time.perf_counter()
            run([str(work / "big")], work / f"big{workers}", client=client)
            big = time.perf_counter() - t
            t = time.perf_counter()
            tiny_rows = run([str(work / "tiny")], work / f"tiny{workers}", client=client)
            tiny = time.perf_counter() - t
        finally:
            client.close()
            cluster.close()
        own = sum(r["seconds"] for r in tiny_rows) / workers
        rows.append((workers, args.items / big * 60, (tiny - own) / args.items * 1000))
    print(f"machine: {os.cpu_count()} cores")
    print()
    print(f"| workers | paint items / min (600x400, {args.items} items) | x 1 worker | overhead per tiny item (ms) |")
    print("|---:|---:|---:|---:|")
    for workers, rate, overhead in rows:
        print(f"| {workers} | {rate:.1f} | {rate / rows[0][1]:.2f} | {overhead:.0f} |")
    json.dumps(rows)


if __name__ == "__main__":
    main()
