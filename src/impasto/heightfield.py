"""Normals from heights, and normal-map files: the NumPy reference the shaders are tested against.

Conventions (docs/DESIGN.md):

- ``height`` is ``(H, W)`` with row 0 at the top of the painting; texture ``v`` grows upwards.
- ``gradient_uv`` gives ``dh/du`` and ``dh/dv`` *per texture-coordinate unit* (u to the right, v up).
  On the plane of aspect ``a`` (x = (u - 1/2) a, y = v - 1/2) this is ``dh/dx = (dh/du) / a`` and
  ``dh/dy = dh/dv`` per object unit.
- The normal of the displaced surface ``z = s h`` is ``normalize(-s dh/dx, -s dh/dy, 1)``.
- Edges clamp: the heightfield is extended by repeating its border texels (a painting does not tile).
- Normal-map files follow OpenGL / glTF (green = +v) unless ``convention="directx"``.

These are exactly the computations of ``shaders/gradient.frag``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError
from .validate import as_height, check_choice, check_number

__all__ = [
    "NORMAL_FILTERS",
    "SLOPE_FILTERS",
    "DEFAULT_NORMAL_FILTER",
    "PAPER_OFFSET",
    "gradient_uv",
    "texel_centres",
    "occlusion_offset_table",
    "paper_normals",
    "normals",
    "encode_normal_map",
    "normal_map",
    "slopes_from_normals",
    "decode_normal_map",
]

#: The normal filters a user can name. ``paper`` is the paper's listing, flaws included.
NORMAL_FILTERS = ("central", "sobel", "scharr", "paper")
#: The filters that measure slopes (``paper`` is the paper's whole normal formula, with its flaws).
SLOPE_FILTERS = NORMAL_FILTERS[:3]
#: The normal filter every part uses unless told otherwise.
DEFAULT_NORMAL_FILTER = "central"

#: The paper's fixed offset ``d`` in texture coordinates.
PAPER_OFFSET = 0.01

# Derivative kernels along columns (x); rows of the kernel run top to bottom of the image.
_KERNELS = {
    "central": np.array([[0, 0, 0], [-1, 0, 1], [0, 0, 0]], dtype=np.float64) / 2.0,
    "sobel": np.array([[-1, 0, 1], [-2, 0, 2], [-1, 0, 1]], dtype=np.float64) / 8.0,
    "scharr": np.array([[-3, 0, 3], [-10, 0, 10], [-3, 0, 3]], dtype=np.float64) / 32.0,
}


#: Relief of a heightfield that brings none of its own, object units per unit of height (the painting is
#: 1 unit tall); a painting folder's params.json gives its own (:func:`impasto.folder.choose_height_scale`).
DEFAULT_HEIGHT_SCALE = 0.05


def _correlate3(h: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """3x3 correlation with edge clamping; ``kernel[r, c]`` weighs ``h[row + r - 1, col + c - 1]``."""
    p = np.pad(h, 1, mode="edge")
    rows, cols = h.shape
    out = np.zeros_like(h)
    for r in range(3):
        for c in range(3):
            k = kernel[r, c]
            if k:
                out += k * p[r : r + rows, c : c + cols]
    return out


def gradient_uv(height, normal_filter: str = DEFAULT_NORMAL_FILTER) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives of a heightfield per texture-coordinate unit.

    Parameters
    ----------
    height : ndarray of shape (H, W)
        Heights; row 0 is the top of the painting.
    normal_filter : {"central", "sobel", "scharr"}
        Central differences, or the Sobel / Scharr 3x3 kernels (normalised so that a linear ramp gives
        its exact slope). ``paper`` has no gradient: see :func:`paper_normals`.

    Returns
    -------
    dh_du, dh_dv : ndarray of shape (H, W), float64
        ``dh/du`` (u to the right) and ``dh/dv`` (v upwards), per unit of texture coordinate: one
        texel is ``1/W`` in u and ``1/H`` in v.
    """
    h = as_height(height).astype(np.float64)
    check_choice("normal_filter", normal_filter, _KERNELS)
    kx = _KERNELS[normal_filter]
    rows, cols = h.shape
    d_col = _correlate3(h, kx)  # per texel, towards larger column
    d_row = _correlate3(h, kx.T)  # per texel, towards larger row (down the image)
    return d_col * cols, -d_row * rows


def _bilinear_clamped(h: np.ndarray, col: np.ndarray, row: np.ndarray) -> np.ndarray:
    """Sample ``h`` at fractional texel centres (col, row), clamped to the edge (GL_LINEAR, CLAMP)."""
    rows, cols = h.shape
    col = np.clip(col, 0.0, cols - 1.0)
    row = np.clip(row, 0.0, rows - 1.0)
    c0 = np.floor(col).astype(int)
    r0 = np.floor(row).astype(int)
    c1 = np.minimum(c0 + 1, cols - 1)
    r1 = np.minimum(r0 + 1, rows - 1)
    fc = col - c0
    fr = row - r0
    top = h[r0, c0] * (1 - fc) + h[r0, c1] * fc
    bottom = h[r1, c0] * (1 - fc) + h[r1, c1] * fc
    return top * (1 - fr) + bottom * fr


def paper_normals(height) -> np.ndarray:
    """The paper's pixel normal (Table 4), flaws included, for side-by-side comparison.

    ``N = normalize(3 (H(u+d, v) - H(u, v)), 3 (H(u, v+d) - H(u, v)), 1)`` with ``d = 0.01`` in
    texture coordinates and the grey height read as three equal channels whose differences are summed.
    The signs are wrong (bumps look like dents), the height scale is ignored and ``d`` does not follow
    the resolution. Returned as tangent-space unit vectors of shape (H, W, 3).
    """
    h = as_height(height).astype(np.float64)
    rows, cols = h.shape
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    here = h
    right = _bilinear_clamped(h, c + PAPER_OFFSET * cols, r)
    up = _bilinear_clamped(h, c, r - PAPER_OFFSET * rows)
    n = np.stack([3.0 * (right - here), 3.0 * (up - here), np.ones_like(h)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def normals(height, height_scale: float = DEFAULT_HEIGHT_SCALE, normal_filter: str = DEFAULT_NORMAL_FILTER,
            aspect: float | None = None) -> np.ndarray:
    """Unit normals of the displaced plane ``z = height_scale * h``, in tangent (= object) space.

    Parameters
    ----------
    height : ndarray of shape (H, W)
    height_scale : float
        ``s``, in object units; the painting is 1 unit tall.
    normal_filter : {"central", "sobel", "scharr", "paper"}
    aspect : float, optional
        Width / height of the plane in object units; default ``W / H`` of the heightfield (square
        texels). Give the painting's aspect when the heightfield is stretched over a painting of
        another shape.

    Returns
    -------
    ndarray of shape (H, W, 3), float64
        ``normalize(-s dh/dx, -s dh/dy, 1)``: x to the right, y up, z out of the painting.
    """
    s = check_number("height_scale", height_scale)
    check_choice("normal_filter", normal_filter, NORMAL_FILTERS)
    if normal_filter == "paper":
        return paper_normals(height)
    h = as_height(height)
    a = h.shape[1] / h.shape[0] if aspect is None else check_number("aspect", aspect, minimum=0, exclusive_minimum=True)
    du, dv = gradient_uv(h, normal_filter)
    n = np.stack([-s * du / a, -s * dv, np.ones(du.shape)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def slopes_from_normals(n: np.ndarray, height_scale: float, aspect: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The slopes ``dh/du, dh/dv`` that :func:`normals` turns into ``n`` (H, W, 3): its inverse.

    ``n = normalize(-s dh/du / a, -s dh/dv, 1)`` gives ``dh/du = -a n_x / (s n_z)``, ``dh/dv = -n_y / (s n_z)``.
    """
    n = np.asarray(n, dtype=np.float64)
    s = check_number("height_scale", height_scale)
    if s == 0:
        raise InputError("height_scale must not be 0 to recover slopes from normals")
    a = n.shape[1] / n.shape[0] if aspect is None else check_number("aspect", aspect, minimum=0, exclusive_minimum=True)
    nz = np.maximum(n[..., 2], 1e-6)
    return -a * n[..., 0] / (s * nz), -n[..., 1] / (s * nz)


def encode_normal_map(n: np.ndarray, convention: str = "opengl", bits: int = 8) -> np.ndarray:
    """Encode unit normals ``(H, W, 3)`` as an RGB normal map: ``(n + 1) / 2`` scaled to the bit depth.

    ``convention="opengl"`` (glTF, Blender): green = +v (up). ``"directx"`` (Unreal, 3ds Max): green
    flipped. Returns ``uint8`` or ``uint16`` of shape (H, W, 3). Normal maps are data: no sRGB curve.
    """
    check_choice("convention", convention, ("opengl", "directx"))
    if bits not in (8, 16):
        raise InputError(f"bits must be 8 or 16; got {bits!r}")
    n = np.asarray(n, dtype=np.float64)
    if n.ndim != 3 or n.shape[2] != 3:
        raise InputError(f"normals must be of shape (H, W, 3); got {n.shape}")
    if convention == "directx":
        n = n * np.array([1.0, -1.0, 1.0])
    top = 255 if bits == 8 else 65535
    out = np.rint((n * 0.5 + 0.5) * top)
    return np.clip(out, 0, top).astype(np.uint8 if bits == 8 else np.uint16)


#: Rows of a heightfield :func:`normal_map` takes at a time.
_NORMAL_MAP_ROWS = 512


def normal_map(height, height_scale: float = DEFAULT_HEIGHT_SCALE, normal_filter: str = DEFAULT_NORMAL_FILTER,
               convention: str = "opengl", bits: int = 8) -> np.ndarray:
    """``encode_normal_map(normals(height, height_scale, normal_filter), convention, bits)``, the same
    numbers, made a band of rows at a time so that a phone photo's map needs no float image of it.

    Returns ``uint8`` or ``uint16`` of shape (H, W, 3).
    """
    h = as_height(height)
    check_choice("normal_filter", normal_filter, NORMAL_FILTERS)
    if normal_filter == "paper":
        return encode_normal_map(paper_normals(h), convention, bits)
    s = check_number("height_scale", height_scale)
    rows, cols = h.shape
    out = np.empty((rows, cols, 3), np.uint8 if bits == 8 else np.uint16)
    kx = _KERNELS[normal_filter]
    for r0 in range(0, rows, _NORMAL_MAP_ROWS):
        r1 = min(rows, r0 + _NORMAL_MAP_ROWS)
        lo, hi = max(0, r0 - 1), min(rows, r1 + 1)  # a row either side: the 3x3 stencils see their neighbours
        band = h[lo:hi].astype(np.float64)
        keep = slice(r0 - lo, r0 - lo + r1 - r0)
        du = _correlate3(band, kx)[keep] * cols
        dv = -_correlate3(band, kx.T)[keep] * rows
        n = np.stack([-s * du / (cols / rows), -s * dv, np.ones(du.shape)], axis=-1)
        out[r0:r1] = encode_normal_map(n / np.linalg.norm(n, axis=-1, keepdims=True), convention, bits)
    return out


def decode_normal_map(image: np.ndarray, convention: str = "opengl") -> np.ndarray:
    """Inverse of :func:`encode_normal_map`: unit normals ``(H, W, 3)`` float64 from a uint8/uint16 map."""
    check_choice("convention", convention, ("opengl", "directx"))
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] < 3:
        raise InputError(f"normal map must be of shape (H, W, 3); got {img.shape}")
    top = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(img.dtype)
    if top is None:
        raise InputError(f"normal map must be uint8 or uint16; got {img.dtype}")
    n = img[:, :, :3].astype(np.float64) / top * 2.0 - 1.0
    if convention == "directx":
        n[:, :, 1] *= -1.0
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)


def occlusion_offsets(rows: int, cols: int, aspect: float | None = None, directions: int = 8,
                      radius: float = 0.05, samples: int = 8) -> np.ndarray:
    """The texel offsets :func:`ambient_occlusion` looks at: (directions, steps, 3) float64 of (column
    offset, row offset down the image, distance in object units); an offset that rounds to the texel
    itself has distance 0 and is skipped. Along each direction the distances grow geometrically from one
    texel to ``radius`` in ``samples`` steps (near relief matters most, and the cost stays ``directions x
    samples`` fetches a texel at any size). The renderer's occlusion pass reads the same table."""
    a = cols / rows if aspect is None else aspect
    reach = max(1.0, radius * rows)  # texels (square texels: a / cols = 1 / rows)
    # (sorted and deduplicated in Python: np.unique imports numpy.ma, 11 ms of every render's start)
    distances = sorted(set(np.round(np.geomspace(1.0, reach, num=max(1, min(samples, int(math.ceil(reach)))))).tolist()))
    out = np.zeros((directions, len(distances), 3), np.float64)
    for k in range(directions):
        ang = 2 * math.pi * k / directions
        dx, dy = math.cos(ang), math.sin(ang)
        for j, step in enumerate(distances):
            ox, oy = int(round(dx * step)), int(round(dy * step))
            if ox or oy:
                out[k, j] = (ox, -oy, math.hypot(ox * a / cols, oy / rows))
    return out


def occlusion_offset_table(rows: int, cols: int, aspect: float | None = None) -> np.ndarray:
    """:func:`occlusion_offsets` as the renderer's occlusion_horizons.frag is compiled with it (its
    ``OCCLUSION_OFFSETS``, :func:`impasto.gl.relief.occlusion_offsets_define`): (64, 3), the 8
    directions' steps each padded with zero rows (distance 0: skipped) to 8."""
    table = occlusion_offsets(rows, cols, aspect)
    padded = np.zeros((8, 8, 3))
    padded[:, : table.shape[1]] = table
    return padded.reshape(-1, 3)


def ambient_occlusion(height, height_scale: float, aspect: float | None = None, directions: int = 8,
                      radius: float = 0.05) -> np.ndarray:
    """Ambient occlusion of the displaced plane from its heightfield (horizon-based), (H, W) float32 in [0, 1].

    For each of ``directions`` azimuths the horizon angle is the steepest rise of the surface within
    ``radius`` (object units; the painting is 1 tall) seen from each pixel, sampled at the distances of
    :func:`occlusion_offsets`, and AO is the mean of
    ``1 - sin(horizon)``: 1 where nothing rises around a point, lower in grooves and at the foot of ridges.
    The texels looked at are :func:`occlusion_offsets`' (edges clamp); the renderer's pass does the same.
    """
    h = np.asarray(height, np.float64)
    rows, cols = h.shape
    z = check_number("height_scale", height_scale) * h
    table = occlusion_offsets(rows, cols, aspect, directions, radius)
    steps = int(np.abs(table[..., :2]).max(initial=0))
    ao = np.zeros_like(z)
    pad = np.pad(z, steps, mode="edge")
    for direction in table:
        best = np.zeros_like(z)
        for ox, oy, dist in direction:
            if dist == 0:
                continue
            ox, oy = int(ox), int(oy)
            shifted = pad[steps + oy: steps + oy + rows, steps + ox: steps + ox + cols]
            best = np.maximum(best, (shifted - z) / float(dist))
        ao += 1.0 - np.sin(np.arctan(best))
    return (ao / len(table)).astype(np.float32)


#: The most steps a shadow ray takes over the heightfield (one texel each), in the renderer and here.
SHADOW_MAX_STEPS = 512


#: Azimuths of the horizon map (the renderer's ``horizons.comp`` and ``horizons.frag``): 2 pi k / 32 from the plane's +x towards +y.
HORIZON_SLICES = 32
#: The horizon map's rays where it is sampled along them (``horizons.frag``): a sample at every texel up to
#: this many, then distances this much farther each time (:func:`horizon_reach`).
HORIZON_DENSE, HORIZON_GROWTH = 8, 1.2
#: Where the horizon map is swept along lines (``horizons.comp``), the texels of distance along each ray
#: read as the march reads them, bilinear, at every texel (``horizons_near.frag``); the sweep's hull gives
#: the rest. Fewer miss a stroke's edge seen from its foot.
HORIZON_NEAR = 6


def horizon_reach(rows: int, cols: int) -> float:
    """How far the horizon map's rays go, in texels: as far as the march, :data:`SHADOW_MAX_STEPS` or the
    painting's diagonal. Along a ray ``horizons.frag`` reads every texel up to :data:`HORIZON_DENSE`, then
    each distance :data:`HORIZON_GROWTH` times the last, from the mip level its spacing allows."""
    return min(float(SHADOW_MAX_STEPS), math.hypot(rows, cols))


def horizon_weights(direction) -> tuple[tuple[int, float], tuple[int, float]]:
    """The two azimuths of the horizon map either side of a directional light's (``direction`` towards it,
    object space) and their weights, linear in the azimuth: ``((k0, w0), (k1, w1))``. The renderer binds
    these; :func:`horizon_visibility` reads the same."""
    d = np.asarray(direction, np.float64)
    x = (math.atan2(d[1], d[0]) % (2 * math.pi)) / (2 * math.pi) * HORIZON_SLICES
    k0 = int(math.floor(x)) % HORIZON_SLICES
    f = x - math.floor(x)
    return (k0, 1.0 - f), ((k0 + 1) % HORIZON_SLICES, f)


def horizon_visibility(horizons, height_scale: float, direction, light_size: float = 0.0) -> np.ndarray:
    """How much of a directional light each texel sees, from a horizon map ``horizons`` (H, W,
    :data:`HORIZON_SLICES`: the steepest rise per azimuth, slope of the unscaled height per object unit,
    of ``sign(height_scale) * height``): the horizon ``atan(|s| m)`` between the two azimuths
    (:func:`horizon_weights`), the light's disk over it (:func:`_visible_fraction`). What the renderer's
    ``horizon_visibility.frag`` computes per texel; :func:`light_visibility` is the exact march it stands for."""
    d = np.asarray(direction, np.float64)
    d = d / np.linalg.norm(d)
    m = np.asarray(horizons, np.float64)
    (k0, w0), (k1, w1) = horizon_weights(d)
    lxy = math.hypot(d[0], d[1])
    if lxy < 1e-6:
        return np.ones(m.shape[:2], np.float32)
    horizon = np.arctan(abs(float(height_scale)) * (w0 * m[..., k0] + w1 * m[..., k1]))
    return _visible_fraction(math.atan2(d[2], lxy), horizon, np.radians(float(light_size)) / 2.0)


def _visible_fraction(elevation, horizon, radius):
    """How much of a light disk of angular ``radius`` centred ``elevation`` above the horizontal shows over
    a ``horizon`` (all radians): the area of the disk above a horizontal line, ``(pi - acos x + x sqrt(1 - x^2)) / pi``
    with ``x = (elevation - horizon) / radius``; a point light (radius 0) is seen or not."""
    if radius <= 0:
        return (elevation > horizon).astype(np.float32)
    x = np.clip((elevation - horizon) / radius, -1.0, 1.0)
    return ((np.pi - np.arccos(x) + x * np.sqrt(1.0 - x * x)) / np.pi).astype(np.float32)


def texel_centres(shape: tuple[int, int], aspect: float | None = None, rows=None) -> tuple[np.ndarray, np.ndarray]:
    """Where the texel centres of a (H, W) image lie on the plane (docs/DESIGN.md: ``aspect`` wide, default
    W / H, 1 tall, row 0 at the top): object-space ``(x, y)``, each (R, W), for the image ``rows`` (all
    by default)."""
    n_rows, cols = shape
    a = cols / n_rows if aspect is None else float(aspect)
    r = np.arange(n_rows) if rows is None else np.asarray(rows)
    x = ((np.arange(cols) + 0.5) / cols - 0.5) * a
    y = (1.0 - (r + 0.5) / n_rows) - 0.5
    return np.broadcast_to(x[None, :], (len(r), cols)), np.broadcast_to(y[:, None], (len(r), cols))


def light_visibility(height, height_scale: float, *, direction=None, position=None, light_size: float = 0.0,
                     midlevel: float = 0.0, aspect: float | None = None) -> np.ndarray:
    """How much of the light each point of the displaced plane sees past the relief: (H, W) float32 in
    [0, 1], top row first (1: lit, 0: in shadow). The reference of the renderer's shadow pass.

    The plane is ``aspect`` wide and 1 tall (object units), a texel's height ``z = height_scale * (h -
    midlevel)``. From each texel centre a ray goes towards the light, ``direction`` (towards it, a
    directional light) or ``position`` (a point light), in steps of one texel (``1 / H``) along the
    painting, sampling the heightfield bilinearly, until it leaves the painting, passes the point light,
    rises above the highest paint, or takes :data:`SHADOW_MAX_STEPS` steps. The horizon is the steepest
    rise seen; the light, a disk of angular diameter ``light_size`` degrees (0: a point), shows by the
    part of it above that horizon (:func:`_visible_fraction`). A light overhead is never shadowed.
    """
    h = np.asarray(height, np.float64)
    rows, cols = h.shape
    a = cols / rows if aspect is None else float(aspect)
    s = float(height_scale)
    z = s * (h - midlevel)
    zmax = float(z.max())
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    u, v = (j + 0.5) / cols, 1.0 - (i + 0.5) / rows
    x, y = (u - 0.5) * a, v - 0.5
    if (direction is None) == (position is None):
        raise ValueError("give the light's direction or its position")
    if direction is not None:
        d = np.asarray(direction, np.float64)
        lx, ly, lz = (np.full_like(z, c) for c in d / np.linalg.norm(d))
        reach = np.full_like(z, np.inf)
    else:
        p = np.asarray(position, np.float64)
        lx, ly, lz = p[0] - x, p[1] - y, p[2] - z
        reach = np.hypot(lx, ly)  # the ray stops under the light
        norm = np.sqrt(lx * lx + ly * ly + lz * lz)
        lx, ly, lz = lx / norm, ly / norm, lz / norm
    lxy = np.hypot(lx, ly)
    elevation = np.arctan2(lz, lxy)
    radius = np.radians(float(light_size)) / 2.0
    overhead = lxy < 1e-6
    dx, dy = np.where(overhead, 0.0, lx / np.maximum(lxy, 1e-12)), np.where(overhead, 0.0, ly / np.maximum(lxy, 1e-12))
    step = 1.0 / rows
    # beyond this distance even the disk's lowest edge passes over the highest paint
    low = np.maximum(elevation - radius, 1e-3)
    reach = np.minimum(reach, (zmax - z) / np.tan(low))
    steps = np.minimum(np.ceil(reach / step), SHADOW_MAX_STEPS).astype(int)
    steps[overhead] = 0
    best = np.full_like(z, -np.inf)
    for k in range(1, int(steps.max(initial=0)) + 1):
        t = k * step
        qu, qv = u + dx * t / a, v + dy * t
        live = (k <= steps) & (qu >= 0) & (qu <= 1) & (qv >= 0) & (qv <= 1)
        if not live.any():
            break
        zq = s * (_bilinear_clamped(h, qu * cols - 0.5, (1.0 - qv) * rows - 0.5) - midlevel)
        best = np.where(live, np.maximum(best, (zq - z) / t), best)
    horizon = np.arctan(best)  # -inf (nothing seen) -> -pi/2
    out = _visible_fraction(elevation, horizon, radius)
    out[overhead] = 1.0
    return out
