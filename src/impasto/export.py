"""Assets for game engines and 3D tools: glTF 2.0 (binary .glb or .gltf with separate files) and the
texture set engines expect (``impasto maps``).

The exported surface is impasto's ``both`` mode: the mesh displaced by the heightfield at the chosen
grid, with the *undisplaced* surface's normals and tangents, and a tangent-space normal map of the whole
heightfield. That is how the renderer shades it (per-pixel normal = the mesh's normal bent by the
heightfield's slope), so a glTF viewer shows the same relief and counts it once: the geometry moves the
silhouette, the normal map alone lights the detail. ``flat=True`` exports the undisplaced plane with the
same normal map (impasto's ``normal`` mode), for low-polygon use.

Conventions: glTF is in metres with +Y up, and impasto's object space has the painting in the x-y plane
facing +z, so the painting stands upright facing a glTF viewer's default camera (1 unit = 1 m unless
``size_cm`` says otherwise); texture coordinates are flipped to glTF's top-left origin; the normal map is OpenGL /
glTF style (green = up); base colour is sRGB, the normal
map linear. The Blinn-Phong shininess n becomes a roughness ``(2 / (n + 2)) ** 0.25`` (Beckmann
alpha = sqrt(2 / (n + 2)), roughness = sqrt(alpha)), metallic 0.
"""

from __future__ import annotations

import concurrent.futures
import json
import struct
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .errors import InputError
from .folder import choose_height_scale, input_paths, resolve_inputs
from .heightfield import DEFAULT_NORMAL_FILTER, SLOPE_FILTERS, _bilinear_clamped, ambient_occlusion, encode_normal_map, normals
from .io import height_png_bytes, png_bytes
from .mesh import BUILTIN_MESHES, MAX_VERTICES, Mesh, build_mesh, grid_vertex_count, mesh_source, surface_gradients
from .outputs import Outputs
from .scene import Material
from .validate import check_choice, check_number, check_range, check_vector

__all__ = ["export_gltf", "ExportSettings", "GltfAsset", "build_gltf", "glb_bytes", "gltf_files", "export_maps",
           "gltf_side_files", "MAPS_FILES", "roughness_from_shininess", "displaced_mesh", "ambient_occlusion", "GLTF_SUFFIXES"]

GLTF_SUFFIXES = (".glb", ".gltf")
_FLOAT, _UINT = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_LINEAR, _LINEAR_MIPMAP_LINEAR, _CLAMP = 9729, 9987, 33071


def roughness_from_shininess(shininess: float) -> float:
    """glTF roughness for a Blinn-Phong exponent: ``(2 / (n + 2)) ** 0.25`` (n = 32: 0.49)."""
    n = check_range("shininess", shininess)
    return float((2.0 / (n + 2.0)) ** 0.25)


def displaced_mesh(mesh: Mesh, height: np.ndarray, height_scale: float, midlevel: float = 0.0) -> np.ndarray:
    """Positions (N, 3) float32 of ``mesh`` moved along its normals by ``height_scale (h - midlevel)``.

    ``h`` is sampled at the vertices' UVs as the vertex shader samples it (bilinear between texel
    centres, edges clamped; v = 0 is the bottom row).
    """
    rows, cols = height.shape
    u, v = mesh.uvs[:, 0].astype(np.float64), mesh.uvs[:, 1].astype(np.float64)
    h = _bilinear_clamped(height.astype(np.float64), u * cols - 0.5, (1.0 - v) * rows - 0.5)
    offset = height_scale * (h - midlevel)
    return (mesh.positions + mesh.normals * offset[:, None]).astype(np.float32)


def _tangents(mesh: Mesh) -> np.ndarray:
    """glTF tangents (N, 4): dP/du in the tangent plane, w = +1 where (N x T) points along dP/dv."""
    n = mesh.normals  # float32
    # dP/du and dP/dv are the dual basis of the gradients, as the gradients are of them
    t, tv = (x.astype(np.float32) for x in surface_gradients(mesh.grad_u, mesh.grad_v, n))
    length = np.sqrt((t * t).sum(1))
    bad = ~(length > 1e-6)
    if bad.any():  # degenerate points (a sphere's poles): any unit vector normal to N
        nb = n[bad]
        axis = np.where(np.abs(nb[:, :1]) < 0.9, np.array([[1, 0, 0]], np.float32), np.array([[0, 1, 0]], np.float32))
        t[bad] = np.cross(nb, axis)
        length[bad] = np.sqrt((t[bad] * t[bad]).sum(1))
    t /= length[:, None]
    bitangent = np.stack([n[:, 1] * t[:, 2] - n[:, 2] * t[:, 1], n[:, 2] * t[:, 0] - n[:, 0] * t[:, 2],
                          n[:, 0] * t[:, 1] - n[:, 1] * t[:, 0]], axis=1)
    w = np.where((bitangent * tv).sum(1) < 0, np.float32(-1), np.float32(1))
    return np.ascontiguousarray(np.concatenate([t, w[:, None]], axis=1), dtype=np.float32)


class _Buffer:
    """The binary buffer being written: bufferViews 4-byte aligned, accessors with the validator's min/max."""

    def __init__(self):
        self.parts: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, data: bytes, target: int | None = None) -> int:
        pad = (-self.size) % 4
        if pad:
            self.parts.append(b"\0" * pad)
            self.size += pad
        view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.parts.append(data)
        self.size += len(data)
        self.views.append(view)
        return len(self.views) - 1

    def accessor(self, array: np.ndarray, kind: str, target: int, minmax: bool = False) -> int:
        comp = _UINT if array.dtype == np.uint32 else _FLOAT
        acc = {"bufferView": self.view(np.ascontiguousarray(array).tobytes(), target), "componentType": comp,
               "count": int(array.shape[0]), "type": kind}
        if minmax:
            acc["min"] = [float(x) for x in array.min(axis=0)]
            acc["max"] = [float(x) for x in array.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def blob(self) -> bytes:
        data = b"".join(self.parts)
        return data + b"\0" * ((-len(data)) % 4)

    def copy(self) -> "_Buffer":
        other = _Buffer()
        other.parts, other.size = list(self.parts), self.size
        other.views, other.accessors = [dict(v) for v in self.views], [dict(a) for a in self.accessors]
        return other


def real_size_cm(size_cm, aspect: float, shape) -> tuple[float, float]:
    """``size_cm`` as (width, height) in cm for a painting of ``aspect`` (width / height) and ``shape``
    (rows, cols): a width alone gives the height that keeps the painting's shape; a width and height of
    another shape are refused, for they would stretch it."""
    if len(size_cm) == 1:
        return float(size_cm[0]), float(size_cm[0]) / aspect
    wcm, hcm = (float(v) for v in size_cm)
    if abs(wcm / hcm / aspect - 1.0) > 0.01:
        raise InputError(f"size_cm {wcm:g},{hcm:g} is {wcm / hcm:.3g}:1 but the painting ({shape[1]}x{shape[0]}) is "
                         f"{aspect:.3g}:1, and would be stretched: give its width alone ({wcm:g}) or a size of its shape "
                         f"({wcm:g},{wcm / aspect:.4g})")
    return wcm, hcm


@dataclass(frozen=True)
class ExportSettings:
    """What decides a glTF export besides the painting and heightfield, validated once.

    ``grid``: mesh segments along the painting's height (None: the heightfield's rows, at most 256; a
    flat plane: 1). ``height_scale``: object units per unit of height (None: the painting folder's, else
    the default; :func:`impasto.folder.choose_height_scale`). ``size_cm``: (width, height) of the
    painting in centimetres (glTF is in metres; None: 1 unit = 1 m). ``flat``: the undisplaced surface,
    lit by the normal map alone. ``mesh``: a built-in's name or a mesh file (:func:`~impasto.mesh.mesh_source`).
    """

    grid: int | None = None
    height_scale: float | None = None
    midlevel: float = 0.0
    size_cm: tuple[float, float] | None = None
    flat: bool = False
    mesh: str | Path = "plane"
    normal_filter: str = DEFAULT_NORMAL_FILTER
    shininess: float = Material().shininess

    def __post_init__(self):
        if self.grid is not None:
            object.__setattr__(self, "grid", check_range("grid", self.grid, "export_grid"))
        if self.height_scale is not None:
            object.__setattr__(self, "height_scale", check_range("height_scale", self.height_scale))
        object.__setattr__(self, "midlevel", check_range("midlevel", self.midlevel))
        if self.size_cm is not None:
            given = (self.size_cm,) if isinstance(self.size_cm, (int, float)) else tuple(self.size_cm)
            object.__setattr__(self, "size_cm", tuple(
                check_number("size_cm", v, minimum=0, exclusive_minimum=True, maximum=1e7)
                for v in (check_vector("size_cm", given, 1) if len(given) == 1 else check_vector("size_cm", given, 2))))
        if not isinstance(self.flat, (bool, np.bool_)):
            raise InputError(f"flat must be True or False; got {self.flat!r}")
        object.__setattr__(self, "flat", bool(self.flat))
        object.__setattr__(self, "mesh", mesh_source(self.mesh))
        check_choice("normal_filter", self.normal_filter, SLOPE_FILTERS)
        object.__setattr__(self, "shininess", check_range("shininess", self.shininess))

    def replace(self, **changes) -> "ExportSettings":
        return replace(self, **changes)


@dataclass
class GltfAsset:
    """A glTF document and its data, before it is serialised: ``document`` lacks ``buffers`` and its
    images' locations; ``buffer`` holds the geometry's views and accessors; ``images`` the PNGs by role
    (``basecolor``, ``normal``), in the document's image order."""

    document: dict
    buffer: "_Buffer"
    images: dict[str, bytes]


def build_gltf(painting: np.ndarray, height: np.ndarray, settings: ExportSettings, progress=None) -> GltfAsset:
    """The glTF asset of ``painting`` (H, W, 3) uint8 sRGB and ``height`` (h, w) in [0, 1] under
    ``settings`` (its ``height_scale`` resolved, not None). Pure: reads and writes no file."""
    if settings.height_scale is None:
        raise InputError("build_gltf needs settings with a height_scale; export_gltf fills in the folder's or the default")
    s, mid, mesh, flat, size_cm = settings.height_scale, settings.midlevel, settings.mesh, settings.flat, settings.size_cm
    ph, pw = painting.shape[:2]
    aspect = pw / ph
    size_cm = None if size_cm is None else real_size_cm(size_cm, aspect, painting.shape[:2])
    rows = settings.grid
    if rows is None:  # a flat plane needs no grid: two triangles carry the normal map
        rows = 1 if flat and mesh == "plane" else max(1, min(height.shape[0], 256))
    count = grid_vertex_count(mesh, rows, aspect) if mesh in BUILTIN_MESHES else 0  # a file has its own size
    if count > MAX_VERTICES:
        raise InputError(f"grid {rows} makes {count:,} vertices, over the export limit of {MAX_VERTICES:,}; choose a smaller grid")

    t0 = time.perf_counter()
    # the slopes as on the plane of the real size (its shape, within 1 %)
    normal_aspect = size_cm[0] / size_cm[1] if size_cm is not None and mesh == "plane" else aspect
    nmap = encode_normal_map(normals(height, s, settings.normal_filter, aspect=normal_aspect), "opengl", 8)
    # the two PNGs encode on worker threads (Pillow releases the GIL) while the mesh is built
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=2)
    pngs = {"basecolor": pool.submit(png_bytes, painting, compress_level=4),
            "normal": pool.submit(png_bytes, nmap, compress_level=4)}
    pool.shutdown(wait=False)
    m = build_mesh(mesh, rows, aspect)
    positions = m.positions if flat else displaced_mesh(m, height, s, mid)
    scale = np.ones(3, np.float32)
    if size_cm is not None:
        wcm, hcm = size_cm
        if mesh == "plane":
            scale[:] = (wcm / 100.0 / aspect, hcm / 100.0, hcm / 100.0)
        else:
            scale[:] = hcm / 100.0
    positions = positions * scale
    tangents = _tangents(m)
    uv = np.stack([m.uvs[:, 0], 1.0 - m.uvs[:, 1]], axis=1).astype(np.float32)  # glTF: v down from the top
    if progress:
        progress(f"mesh {len(positions):,} vertices, {len(m.triangles):,} triangles ({time.perf_counter() - t0:.2f} s)")

    buf = _Buffer()
    attributes = {
        "POSITION": buf.accessor(positions.astype(np.float32), "VEC3", _ARRAY_BUFFER, minmax=True),
        "NORMAL": buf.accessor(m.normals.astype(np.float32), "VEC3", _ARRAY_BUFFER),
        "TANGENT": buf.accessor(tangents, "VEC4", _ARRAY_BUFFER),
        "TEXCOORD_0": buf.accessor(uv, "VEC2", _ARRAY_BUFFER),
    }
    indices = buf.accessor(np.ascontiguousarray(m.triangles, np.uint32).reshape(-1, 1)[:, 0], "SCALAR", _ELEMENT_ARRAY_BUFFER)
    document = {
        "asset": {"version": "2.0", "generator": "impasto"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "painting"}],
        "meshes": [{"name": m.name, "primitives": [{"attributes": attributes, "indices": indices, "material": 0, "mode": 4}]}],
        "materials": [{
            "name": "painting",
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0,
                                     "roughnessFactor": roughness_from_shininess(settings.shininess)},
            "normalTexture": {"index": 1, "scale": 1.0},
        }],
        "samplers": [{"magFilter": _LINEAR, "minFilter": _LINEAR_MIPMAP_LINEAR, "wrapS": _CLAMP, "wrapT": _CLAMP}],
        "textures": [{"sampler": 0, "source": 0}, {"sampler": 0, "source": 1}],
        "extras": {"impasto": {"height_scale": s, "midlevel": mid, "grid": rows, "flat": flat, "mesh": str(mesh),
                               "size_cm": list(size_cm) if size_cm is not None else None}},
    }
    return GltfAsset(document, buf, {name: job.result() for name, job in pngs.items()})


def _finished(asset: GltfAsset, images: list[dict], buffer: dict) -> dict:
    doc = dict(asset.document)
    doc["images"] = images
    doc["accessors"] = asset.buffer.accessors
    doc["bufferViews"] = asset.buffer.views
    doc["buffers"] = [buffer]
    return doc


def glb_bytes(asset: GltfAsset) -> bytes:
    """``asset`` as one binary glTF: the PNGs become buffer views after the geometry."""
    buf = asset.buffer.copy()
    images = [{"bufferView": buf.view(data), "mimeType": "image/png", "name": name} for name, data in asset.images.items()]
    blob = buf.blob()
    doc = _finished(GltfAsset(asset.document, buf, asset.images), images, {"byteLength": len(blob)})
    js = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8")
    js += b" " * ((-len(js)) % 4)
    total = 12 + 8 + len(js) + 8 + len(blob)
    return b"".join([struct.pack("<4sII", b"glTF", 2, total), struct.pack("<I4s", len(js), b"JSON"), js,
                     struct.pack("<I4s", len(blob), b"BIN\0"), blob])


def gltf_files(asset: GltfAsset, out) -> dict[str, bytes | str]:
    """``asset`` as a ``.gltf`` named ``out`` and the files beside it (:func:`gltf_side_files`), by name."""
    bin_name, basecolor, normal = gltf_side_files(out)
    uris = {"basecolor": basecolor, "normal": normal}
    blob = asset.buffer.blob()
    doc = _finished(asset, [{"uri": uris[name], "name": name} for name in asset.images], {"byteLength": len(blob), "uri": bin_name})
    files: dict[str, bytes | str] = {Path(out).name: json.dumps(doc, indent=1, allow_nan=False)}
    files.update((uris[name], data) for name, data in asset.images.items())
    files[bin_name] = blob
    return files


def export_gltf(painting, height=None, out="painting.glb", *, grid: int | None = None, height_scale: float | None = None,
                midlevel: float = 0.0, size_cm=None, flat: bool = False, mesh: str = "plane",
                normal_filter: str = DEFAULT_NORMAL_FILTER, material: Material | None = None, progress=None) -> list[Path]:
    """Write ``painting`` + ``height`` as a glTF 2.0 asset; returns the files written (the .glb, or the
    .gltf with its .bin and textures): :class:`ExportSettings` checked, :func:`build_gltf` built,
    :func:`glb_bytes` or :func:`gltf_files` serialised, then written all at once (:class:`~impasto.outputs.Outputs`).

    Parameters
    ----------
    painting, height : paths, arrays, or a painting folder (then its height scale is the default)
    out : path ending in .glb or .gltf
    grid, height_scale, midlevel, size_cm, flat, mesh, normal_filter : as :class:`ExportSettings`
    material : its shininess becomes the roughness (:func:`roughness_from_shininess`)
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in GLTF_SUFFIXES:
        raise InputError(f"output {str(out)!r} must end in .glb or .gltf; got {out.suffix or 'no suffix'!r}")
    settings = ExportSettings(grid=grid, height_scale=height_scale, midlevel=midlevel, size_cm=size_cm, flat=flat,
                              mesh=mesh, normal_filter=normal_filter,
                              shininess=(material if material is not None else Material()).shininess)
    outputs = Outputs(inputs=input_paths(painting, height))
    outputs.file(out)
    side = {} if suffix == ".glb" else {name: out.parent / name for name in gltf_side_files(out)}
    for path in side.values():
        outputs.file(path, what="glTF side file")
    with outputs:
        inputs = resolve_inputs(painting, height)
        settings = settings.replace(height_scale=choose_height_scale(settings.height_scale, inputs.height_scale))
        asset = build_gltf(inputs.painting, inputs.height, settings, progress=progress)
        if suffix == ".glb":
            return [outputs.write(out, glb_bytes(asset))]
        return [outputs.write(out.parent / name, data) for name, data in gltf_files(asset, out).items()]


def gltf_side_files(out) -> tuple[str, ...]:
    """The files a ``.gltf`` export writes beside ``out``: its buffer and its two textures."""
    stem = Path(out).stem
    return (f"{stem}.bin", f"{stem}_basecolor.png", f"{stem}_normal.png")


_MAPS_README = """impasto texture set for {name}
=================================

basecolor.png        sRGB colour (the painting)
normal_opengl.png    tangent-space normal map, OpenGL / glTF convention (green = up, "Y+")
normal_directx.png   the same with green flipped (DirectX, "Y-")
height.png           16-bit grey displacement, h in [0, 1]
ao.png               ambient occlusion baked from the heightfield (linear, 1 = open)

Displacement: offset = {scale:g} * (h - {midlevel:g}) along the normal, in units where the painting
is 1 tall ({width_units:g} x 1). Normal maps were made at that scale, so they match the displacement.

Blender: Principled BSDF. basecolor.png -> Base Color (sRGB); normal_opengl.png (Non-Color) -> Normal Map
  node (Tangent Space) -> Normal; height.png (Non-Color) -> Displacement node (Midlevel {midlevel:g},
  Scale {scale:g} x your object's height) -> Material Output Displacement (Cycles: Displacement and Bump).
  True displacement moves vertices: subdivide the plane first (Subdivision Surface modifier, Simple, or
  Edit Mode > Subdivide, to about one vertex per height.png pixel); on a 4-vertex plane the Displacement
  node only lifts it. Set Color Management > View Transform to Standard: Blender's default (AgX; Filmic
  before 4.0) darkens and desaturates the painting's colours. ao.png can multiply Base Color for Eevee.
three.js: MeshStandardMaterial({{ map (colorSpace = SRGBColorSpace), normalMap: normal_opengl.png,
  displacementMap: height.png, displacementScale: {scale:g}, displacementBias: {bias:g}, aoMap: ao.png }})
  (aoMap reads the second uv set unless the material's aoMap channel is set to 0).
Unity (URP/HDRP Lit): Base Map = basecolor.png (sRGB); Normal Map = normal_opengl.png imported as
  "Normal map" (Unity uses the OpenGL convention); Height Map = height.png (HDRP: Pixel/Vertex
  displacement, amplitude {scale:g}); Occlusion = ao.png.
Unreal: Base Color = basecolor.png (sRGB); Normal = normal_directx.png (Unreal uses DirectX), texture
  group Normal map; World Position Offset or Nanite displacement from height.png x {scale:g};
  Ambient Occlusion = ao.png.
"""


#: The files :func:`export_maps` writes.
MAPS_FILES = ("basecolor.png", "normal_opengl.png", "normal_directx.png", "height.png", "ao.png", "maps.json", "README.txt")


def export_maps(painting, height=None, out_dir="maps", *, height_scale: float | None = None, midlevel: float = 0.0,
                normal_filter: str = DEFAULT_NORMAL_FILTER) -> list[Path]:
    """Write the texture set :data:`MAPS_FILES` (:data:`_MAPS_README` says what each is) into the folder
    ``out_dir``, made if missing; returns the files. The folder is checked before any work and written
    as a whole or not at all; other files in it are kept."""
    check_choice("normal_filter", normal_filter, SLOPE_FILTERS)
    with Outputs(inputs=input_paths(painting, height)) as outputs:
        out = outputs.folder(out_dir, owned=MAPS_FILES)
        inputs = resolve_inputs(painting, height)
        s = check_range("height_scale", choose_height_scale(height_scale, inputs.height_scale))
        mid = check_range("midlevel", midlevel)
        hmin, hmax = float(inputs.height.min()), float(inputs.height.max())
        if hmin < 0 or hmax > 1:
            raise InputError(f"heightfield {inputs.height_name} has values in [{hmin:g}, {hmax:g}]; the 16-bit map needs [0, 1]")
        ph, pw = inputs.painting.shape[:2]
        aspect = pw / ph
        n = normals(inputs.height, s, normal_filter, aspect=aspect)
        ao = ambient_occlusion(inputs.height, s, aspect=aspect)
        info = {"height_scale": s, "midlevel": mid, "aspect": aspect, "normal_filter": normal_filter,
                "normal_conventions": {"normal_opengl.png": "green = +v (up)", "normal_directx.png": "green = -v"},
                "height": "16-bit, h = value / 65535; offset = height_scale * (h - midlevel), painting 1 unit tall"}
        text = _MAPS_README.format(name=Path(inputs.painting_name).name, scale=s, midlevel=mid, bias=-s * mid, width_units=aspect)
        contents: dict[str, bytes | str] = {
            "basecolor.png": png_bytes(inputs.painting),
            "normal_opengl.png": png_bytes(encode_normal_map(n, "opengl", 8)),
            "normal_directx.png": png_bytes(encode_normal_map(n, "directx", 8)),
            "height.png": height_png_bytes(inputs.height),
            "ao.png": png_bytes(np.clip(np.rint(ao * 255), 0, 255).astype(np.uint8)),
            "maps.json": json.dumps(info, indent=2, allow_nan=False),
            "README.txt": text,
        }
        files = [outputs.write(out / name, data) for name, data in contents.items()]
    return files
