"""glTF export: time and file size per grid, against the floor of writing the same bytes.

Run:  python benchmarks/bench_export.py [--grids 256,512,1024] [--size 1024]

A square painting and heightfield of ``--size`` pixels are exported as .glb at each grid (a grid of N
is (N + 1)^2 vertices and 2 N^2 triangles); the floor is building the undisplaced plane of that grid
and writing a file of the same size. Best of ``--reps`` runs.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from _common import synthetic_inputs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grids", default="256,512,1024")
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()

    from impasto.export import export_gltf
    from impasto.mesh import plane

    n = args.size
    painting, height = synthetic_inputs(n)
    print(f"impasto export benchmark: {n}x{n} painting and heightfield, .glb, {os.cpu_count()} CPU cores")
    print()
    print("| grid | vertices | triangles | floor s | export s | MB |")
    print("|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "p.glb"
        for grid in (int(g) for g in args.grids.split(",")):
            times = []
            for _ in range(args.reps):
                t = time.perf_counter()
                export_gltf(painting, height, out, grid=grid)
                times.append(time.perf_counter() - t)
            size = out.stat().st_size
            floors = []
            for _ in range(args.reps):
                t = time.perf_counter()
                m = plane(1.0, grid)
                (Path(tmp) / "floor.bin").write_bytes(b"\0" * size)
                floors.append(time.perf_counter() - t)
            print(f"| {grid} | {len(m.positions):,} | {len(m.triangles):,} | {min(floors):.2f} | {min(times):.2f} "
                  f"| {size / 1e6:.1f} |", flush=True)


if __name__ == "__main__":
    main()
