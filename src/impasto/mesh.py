"""Meshes the painting is drawn on: the plane grid, parametric primitives and files with UVs.

Every mesh carries, per vertex, what displacement and normal mapping need (all float32):
``positions`` (N, 3), smooth unit ``normals`` (N, 3), ``uvs`` (N, 2) with v up, and the surface
gradients of the texture coordinates ``grad_u``, ``grad_v`` (N, 3): the vectors with
``grad_u . dP/du = 1``, ``grad_u . dP/dv = 0`` and so on, lying in the tangent plane. The normal of
the surface displaced by ``s * h(u, v)`` along the normal is then, to first order,
``normalize(N - s * (dh/du * grad_u + dh/dv * grad_v))``; on the plane of aspect a,
``grad_u = (1/a, 0, 0)`` and ``grad_v = (0, 1, 0)``, which gives docs/DESIGN.md's formula exactly.
Triangles are counter-clockwise seen from outside (from +z on the plane).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["Mesh", "BUILTIN_MESHES", "plane", "sphere", "cylinder", "torus", "load_mesh", "mesh_source", "build_mesh", "surface_gradients",
           "grid_columns", "grid_vertex_count"]

BUILTIN_MESHES = ("plane", "sphere", "cylinder", "torus")

#: Meshes larger than this many vertices are refused before any work (memory, not quality).
MAX_VERTICES = 20_000_000


@dataclass(frozen=True)
class Mesh:
    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    grad_u: np.ndarray
    grad_v: np.ndarray
    triangles: np.ndarray  # (M, 3) uint32
    vertex_step: tuple[float, float]  # spacing of vertices in (u, v): the displaced mesh's normal stencil
    name: str = "mesh"

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box of the positions, ``(min, max)``, each (3,) float64 (read-only): found once, as every
        frame frames its camera on it (the min and max of a 256 grid cost llvmpipe's frame 4.5 ms)."""
        lo, hi = self.positions.min(axis=0).astype(float), self.positions.max(axis=0).astype(float)
        lo.flags.writeable = hi.flags.writeable = False
        return lo, hi

    @property
    def n_triangles(self) -> int:
        return int(self.triangles.shape[0])

    def edges(self) -> np.ndarray:
        """Unique undirected edges of the triangles, (E, 2) uint32, for the wireframe."""
        t = self.triangles.astype(np.int64)
        e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        e.sort(axis=1)
        key = np.unique(e[:, 0] * (int(t.max()) + 1) + e[:, 1])
        n = int(t.max()) + 1
        return np.stack([key // n, key % n], axis=1).astype(np.uint32)

    def interleaved(self) -> np.ndarray:
        """Vertex data as one float32 array (N, 14): position, normal, uv, grad_u, grad_v."""
        return np.ascontiguousarray(
            np.concatenate([self.positions, self.normals, self.uvs, self.grad_u, self.grad_v], axis=1), dtype=np.float32
        )


def surface_gradients(tu: np.ndarray, tv: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dual basis of the tangents ``tu = dP/du``, ``tv = dP/dv`` (N, 3) in the plane normal to ``normals``.

    Where the tangents are degenerate (a sphere's poles) the gradients are zero, so normal mapping
    falls back to the mesh normal there.
    """
    n = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-20)
    tu = tu - (tu * n).sum(1, keepdims=True) * n
    tv = tv - (tv * n).sum(1, keepdims=True) * n
    a, b, c = (tu * tu).sum(1), (tu * tv).sum(1), (tv * tv).sum(1)
    det = a * c - b * b
    scale = np.maximum(a * c, 1e-30)
    ok = det > 1e-10 * scale
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    gu = (c * inv)[:, None] * tu - (b * inv)[:, None] * tv
    gv = (a * inv)[:, None] * tv - (b * inv)[:, None] * tu
    return gu, gv


def _grid_triangles(rows: int, cols: int) -> np.ndarray:
    idx = np.arange((rows + 1) * (cols + 1), dtype=np.uint32).reshape(rows + 1, cols + 1)
    a, b = idx[:-1, :-1], idx[:-1, 1:]
    c, d = idx[1:, 1:], idx[1:, :-1]
    return np.stack([a, b, c, a, c, d], axis=-1).reshape(-1, 3)


def _parametric(name: str, rows: int, cols: int, f) -> Mesh:
    """A (rows x cols)-segment grid over (u, v) in [0, 1]^2 mapped by ``f(u, v) -> (P, N)``."""
    if (rows + 1) * (cols + 1) > MAX_VERTICES:
        raise InputError(f"grid {rows}x{cols} has more than {MAX_VERTICES:,} vertices; choose a smaller --grid")
    grid_v, grid_u = np.meshgrid(np.linspace(0.0, 1.0, rows + 1), np.linspace(0.0, 1.0, cols + 1), indexing="ij")
    u, v = grid_u.reshape(-1), grid_v.reshape(-1)
    p, n = f(u, v)
    eps = 1e-5
    tu = (f(u + eps, v)[0] - f(u - eps, v)[0]) / (2 * eps)
    tv = (f(u, v + eps)[0] - f(u, v - eps)[0]) / (2 * eps)
    gu, gv = surface_gradients(tu, tv, n)
    f32 = lambda x: np.ascontiguousarray(x, dtype=np.float32)  # noqa: E731
    return Mesh(f32(p), f32(n), f32(np.stack([u, v], 1)), f32(gu), f32(gv), _grid_triangles(rows, cols), (1.0 / cols, 1.0 / rows), name)


def grid_columns(mesh: str, rows: int, aspect: float) -> int:
    """Segments round (along u) the built-in ``mesh`` at ``rows`` segments along v: square cells on the
    plane and the cylinder (at least 3 round the cylinder), twice the rows round the sphere and the torus."""
    if mesh == "plane":
        return max(1, int(round(rows * aspect)))
    if mesh == "cylinder":
        return max(3, int(round(rows * aspect)))
    return 2 * rows


def grid_vertex_count(mesh: str, rows: int, aspect: float) -> int:
    """The vertices the built-in ``mesh`` has at ``rows``, known before it is built."""
    return (rows + 1) * (grid_columns(mesh, rows, aspect) + 1)


def plane(aspect: float, rows: int) -> Mesh:
    """The painting's plane: x in [-a/2, a/2], y in [-1/2, 1/2], z = 0; ``rows`` segments tall and
    ``round(rows * aspect)`` wide (square cells)."""
    cols = grid_columns("plane", rows, aspect)

    def f(u, v):
        p = np.stack([(u - 0.5) * aspect, v - 0.5, np.zeros_like(u)], 1)
        return p, np.tile([0.0, 0.0, 1.0], (u.size, 1))

    return _parametric("plane", rows, cols, f)


def sphere(rows: int, radius: float = 0.5) -> Mesh:
    """A UV sphere about the y axis; u runs around it (u = 1/2 faces +z), v from the south pole up."""

    def f(u, v):
        lam, phi = 2 * math.pi * (u - 0.5), math.pi * (v - 0.5)
        n = np.stack([np.cos(phi) * np.sin(lam), np.sin(phi), np.cos(phi) * np.cos(lam)], 1)
        return radius * n, n

    return _parametric("sphere", rows, grid_columns("sphere", rows, 1.0), f)


def cylinder(rows: int, aspect: float) -> Mesh:
    """An open cylinder about the y axis, 1 unit tall, whose circumference is the painting's width."""
    radius = aspect / (2 * math.pi)
    cols = grid_columns("cylinder", rows, aspect)

    def f(u, v):
        lam = 2 * math.pi * (u - 0.5)
        n = np.stack([np.sin(lam), np.zeros_like(u), np.cos(lam)], 1)
        return np.stack([radius * np.sin(lam), v - 0.5, radius * np.cos(lam)], 1), n

    return _parametric("cylinder", rows, cols, f)


def torus(rows: int, major: float = 0.35, minor: float = 0.15) -> Mesh:
    """A torus about the z axis (its hole faces the top camera); u runs around the axis, v around the tube."""

    def f(u, v):
        lam, beta = 2 * math.pi * u, 2 * math.pi * v
        n = np.stack([np.cos(beta) * np.cos(lam), np.cos(beta) * np.sin(lam), np.sin(beta)], 1)
        centre = np.stack([major * np.cos(lam), major * np.sin(lam), np.zeros_like(u)], 1)
        return centre + minor * n, n

    return _parametric("torus", rows, grid_columns("torus", rows, 1.0), f)


def load_mesh(path) -> Mesh:
    """Load an OBJ / PLY / glTF mesh with texture coordinates through trimesh.

    The mesh is centred and scaled so the largest side of its box is 1 unit (the painting's height),
    so that a height scale means the same on every mesh. Normals are smooth and shared across UV
    seams (vertices at the same position get the same normal), so displacement opens no cracks there.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(
            f"mesh {str(path)!r} is neither a built-in mesh ({', '.join(BUILTIN_MESHES)}) nor an existing file"
        )
    if not path.is_file():  # a folder, or a pipe that trimesh would wait on forever
        raise InputError(f"mesh {str(path)!r} is not a regular file (a folder, pipe or device); give an OBJ, PLY or glTF file")
    try:
        import trimesh
    except ImportError:
        raise InputError("loading mesh files needs trimesh: pip install 'impasto[mesh]'") from None
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for unreadable files
        raise InputError(f"mesh file {str(path)!r} could not be read: {exc}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise InputError(f"mesh file {str(path)!r} holds no triangles")
    uv = getattr(loaded.visual, "uv", None)
    if uv is None or len(uv) != len(loaded.vertices):
        raise InputError(f"mesh file {str(path)!r} has no texture coordinates (UVs); impasto maps the painting by UVs")
    p = np.asarray(loaded.vertices, dtype=np.float64)
    t = np.asarray(loaded.faces, dtype=np.int64)
    uv = np.asarray(uv, dtype=np.float64)[:, :2]
    if len(p) > MAX_VERTICES:
        raise InputError(f"mesh file {str(path)!r} has {len(p):,} vertices; the limit is {MAX_VERTICES:,}")
    lo, hi = p.min(0), p.max(0)
    extent = float((hi - lo).max())
    if not np.isfinite(p).all() or extent <= 0:
        raise InputError(f"mesh file {str(path)!r} has degenerate or non-finite vertex positions")
    p = (p - (lo + hi) / 2) / extent

    # smooth normals, area-weighted, shared by vertices at the same position
    e1, e2 = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    fn = np.cross(e1, e2)  # length = 2 * area
    _, group = np.unique(np.round(p, 6), axis=0, return_inverse=True)
    group = group.reshape(-1)
    acc = np.zeros((group.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, group[t[:, k]], fn)
    n = acc[group]
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-20)

    # per-triangle dP/du, dP/dv from the UV deltas, area-weighted onto vertices
    d1, d2 = uv[t[:, 1]] - uv[t[:, 0]], uv[t[:, 2]] - uv[t[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    tu_f = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv
    tv_f = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv
    w = np.linalg.norm(fn, axis=1, keepdims=True)
    tu, tv, total = np.zeros_like(p), np.zeros_like(p), np.zeros((len(p), 1))
    for k in range(3):
        np.add.at(tu, t[:, k], tu_f * w)
        np.add.at(tv, t[:, k], tv_f * w)
        np.add.at(total, t[:, k], w * ok[:, None])
    # the area-weighted mean of the faces' tangents (a sum would scale them with the faces' areas and count)
    tu, tv = tu / np.maximum(total, 1e-30), tv / np.maximum(total, 1e-30)
    gu, gv = surface_gradients(tu, tv, n)
    edge_uv = np.linalg.norm(d1, axis=1)
    step = float(np.median(edge_uv[edge_uv > 0])) if (edge_uv > 0).any() else 1.0 / 64
    f32 = lambda x: np.ascontiguousarray(x, dtype=np.float32)  # noqa: E731
    return Mesh(f32(p), f32(n), f32(uv), f32(gu), f32(gv), t.astype(np.uint32), (step, step), path.name)


def mesh_source(value, name: str = "mesh") -> "str | Path":
    """What a ``mesh`` setting names: a built-in (its name, a str of :data:`BUILTIN_MESHES`) or a mesh file
    (a :class:`~pathlib.Path`). A path object is always a file; a string is a built-in only when it is
    one's exact name, so a file called ``plane`` is given as ``./plane``."""
    if isinstance(value, os.PathLike):
        return Path(value)
    if not isinstance(value, str) or not value:
        raise InputError(f"{name} must be one of {', '.join(BUILTIN_MESHES)} or a mesh file; got {value!r}")
    return value if value in BUILTIN_MESHES else Path(value)


def build_mesh(mesh: "str | Path", grid: int, aspect: float) -> Mesh:
    """The mesh :func:`mesh_source` names: a built-in at ``grid`` segments, or a file (``grid`` ignored)."""
    if isinstance(mesh, Path):
        return load_mesh(mesh)
    if mesh == "plane":
        return plane(aspect, grid)
    if mesh == "sphere":
        return sphere(grid)
    if mesh == "cylinder":
        return cylinder(grid, aspect)
    if mesh == "torus":
        return torus(grid)
    raise InputError(f"mesh must be one of {', '.join(BUILTIN_MESHES)} or a mesh file; got {mesh!r}")
