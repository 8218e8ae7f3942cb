"""Real paintings in: normals, albedo and relief from photos taken from one camera under moving light
(photometric stereo), written as a painting folder that every impasto command takes.

Conventions (docs/DESIGN.md): the painting is 1 unit tall, x to the right, y up, z out of it towards the
camera, which looks straight at it (orthographic: the lights are far, the camera is far). A light
direction points towards the light. Photos are decoded from sRGB to linear light (16-bit and float kept).

1. Lights: from an ``.lp`` file (RTI tools' format: the count, then ``name x y z`` per image; directions
   towards the light, y up) or from the highlight on a shiny sphere in the photos (:func:`sphere_lights`),
   whose circle is given or found (:func:`find_sphere`).
2. Normals and albedo per pixel (:func:`photometric_stereo`): the Lambertian model ``I_k = rho max(0, n.l_k)``
   fitted by weighted least squares on each pixel's samples, leaving out the ones real captures spoil:
   dark ones (cast and attached shadows), the brightest (highlights on varnish) and saturated ones; then
   reweighted by the residuals once. A coloured pixel is fitted on its colour's distance from grey,
   which white highlights leave unchanged (the dichromatic model: highlights on paint and varnish have
   the light's colour), a grey one on its luminance. A pixel with fewer than 3 good samples, or whose lights are nearly
   coplanar, gets confidence 0 and the flat normal.
3. Heights (:func:`integrate_normals`): the least-squares surface whose slopes are the normals'
   (Frankot-Chellappa on the even, mirrored extension of the slopes: a Poisson solve with Neumann
   boundaries, by FFT), in object units; normalised to [0, 1] with the height scale and midlevel kept.

Processing runs in tiles of rows (at most :data:`TILE_VALUES` samples at a time), so memory stays about
two 16-bit images per photo (luminance, distance from grey), not the photos in float.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .color import linear_to_srgb, srgb_to_linear
from .errors import InputError
from .folder import HEIGHT_FILE, PAINTING_FILE, PARAMS_FILE

__all__ = ["Capture", "capture", "read_lp", "write_lp", "sphere_lights", "find_sphere", "photometric_stereo", "integrate_normals",
           "capture_folder_contents", "write_capture_folder", "CAPTURE_FILES"]

#: The files of a captured painting folder (``impasto.folder``'s, with capture.json).
#: What ``impasto capture`` writes: a painting folder (:mod:`impasto.folder`) with the capture's own files.
CAPTURE_FILES = (PAINTING_FILE, HEIGHT_FILE, "normal.png", PARAMS_FILE, "capture.json", "confidence.png", "preview.png")
#: Samples (images x pixels) fitted at a time.
TILE_VALUES = 24_000_000
#: The share of each pixel's samples left out as shadows (darkest) and as highlights (brightest).
DARK_SHARE, BRIGHT_SHARE = 0.25, 0.3
#: A pixel whose colour (its distance from grey, summed over the photos) is at least this share of its
#: luminance is fitted on that colour, which white highlights do not change (the dichromatic model);
#: greyer pixels are fitted on their luminance.
CHROMA_SHARE = 0.1
#: Linear values at and above this are saturated, and left out.
SATURATED = 0.98
#: Degrees from the camera's direction beyond which a normal is left out when the heights are integrated:
#: a camera facing the painting sees a surface so steep badly, and a fit there is unsure; 3 spoilt pixels
#: of 240,000 put the relief of the painted demo 100 times too high before.
MAX_SLOPE_ANGLE = 75.0
#: Decoded photos (bytes in all) kept in memory between the two passes; more are read again.
KEEP_DECODED = 512_000_000


@dataclass
class Capture:
    """What :func:`capture` recovers: ``albedo`` (H, W, 3) linear in [0, 1], ``normals`` (H, W, 3) unit,
    ``height`` (H, W) in [0, 1], ``height_scale`` and ``midlevel`` (object units: the surface is
    ``height_scale * (height - midlevel)``), ``confidence`` (H, W) in [0, 1] (the share of the samples
    that rank between the darkest and brightest left out which were also fit to use; 0 where the fit failed),
    ``lights`` (N, 3) and per-image ``residuals`` (the RMS misfit of the samples
    kept, linear), ``excluded`` (per image, the share of pixels whose sample was left out); ``sphere`` and
    ``lights_from`` say where the lights came from."""

    albedo: np.ndarray
    normals: np.ndarray
    height: np.ndarray
    height_scale: float
    midlevel: float
    confidence: np.ndarray
    lights: np.ndarray
    residuals: np.ndarray
    excluded: np.ndarray
    names: list = field(default_factory=list)
    #: The sphere's circle (x, y, r) in pixels the lights came from, or None (lights given).
    sphere: tuple | None = None
    #: Where the lights came from: "given", "sphere given" or "sphere found".
    lights_from: str = "given"
    #: The share of pixels fitted on their colour (the rest on luminance; 0 without ``dichromatic``).
    colour_fitted: float = 0.0
    #: What the caller should be told: a capture that was made but may be poor (lights nearly in a plane).
    warnings: list = field(default_factory=list)
    #: Whether coloured pixels were fitted on their distance from grey (:func:`capture`'s ``dichromatic``).
    dichromatic: bool = True

    @property
    def painting(self) -> np.ndarray:
        """The albedo as an sRGB uint8 painting (H, W, 3)."""
        return np.rint(linear_to_srgb(self.albedo) * 255).astype(np.uint8)


# ---------------------------------------------------------------------- lights


#: The least height of a light above the painting's plane, as the z of its unit direction (sin 2 degrees):
#: lower, it lights nothing but the relief's tops, and a direction below the plane is a mistake.
MIN_LIGHT_Z = 0.035
#: Below this, the smallest singular value of the unit light directions over the largest says they are
#: nearly in one plane: the normals come back noisy along the plane's normal, and a warning says so.
FLAT_LIGHTS = 0.05


def _unit_lights(lights, where: str, names=None) -> np.ndarray:
    """``lights`` (N, 3) as unit directions, or an :class:`InputError` naming the photo whose light cannot be
    a capture's: zero, not unit, below (or in) the painting's plane; all of them in one plane."""
    L = np.asarray(lights, np.float64)
    if L.ndim != 2 or L.shape[1] != 3:
        raise InputError(f"{where} must be one direction x,y,z per image; got an array of shape {L.shape}")
    n = np.linalg.norm(L, axis=1)
    bad = np.nonzero(~np.isfinite(n) | (n < 1e-9))[0]
    if len(bad):
        raise InputError(f"{where}: the direction of image {bad[0] + 1} is zero or not finite ({L[bad[0]].tolist()})")
    if np.any(np.abs(n - 1) > 0.05):
        k = int(np.argmax(np.abs(n - 1)))
        raise InputError(f"{where}: light directions must be unit vectors; image {k + 1}'s has length {n[k]:.3g}")
    L = L / n[:, None]
    low = np.nonzero(L[:, 2] < MIN_LIGHT_Z)[0]
    if len(low):
        k = int(low[0])
        photo = names[k] if names is not None else f"image {k + 1}"
        elevation = math.degrees(math.asin(max(-1.0, min(1.0, L[k, 2]))))
        raise InputError(f"{where}: the light of {photo} is {'below' if L[k, 2] < 0 else 'in'} the painting's plane "
                         f"(direction {', '.join(f'{v:.3f}' for v in L[k])}, {elevation:.1f} degrees high; z is towards the "
                         f"camera): lights must shine on the painting from at least {math.degrees(math.asin(MIN_LIGHT_Z)):.0f} degrees")
    if np.linalg.matrix_rank(L, tol=0.05) < 3:
        raise InputError(f"{where}: the light directions are all the same or in one plane (rank "
                         f"{np.linalg.matrix_rank(L, tol=0.05)}); photometric stereo needs lights from three independent directions")
    return L


def read_lp(path) -> tuple[list[Path], np.ndarray]:
    """An ``.lp`` file: the count, then ``name x y z`` per image (names relative to the file's folder).
    Returns the image paths and the (N, 3) unit directions towards the lights."""
    path = Path(path)
    from .io import _check_readable

    _check_readable(path, "lights file")
    lines = [ln.split() for ln in path.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
    try:
        count = int(lines[0][0])
        rows = lines[1:1 + count]
        if any(len(r) < 4 for r in rows):
            raise ValueError
        names = [path.parent / r[0] for r in rows]
        L = np.array([[float(v) for v in r[1:4]] for r in rows], dtype=np.float64).reshape(-1, 3)
    except (IndexError, ValueError):
        raise InputError(f"lights file {str(path)!r} is not an .lp file: the count, then 'name x y z' per image") from None
    if len(rows) != count:
        raise InputError(f"lights file {str(path)!r} says {count} images but lists {len(rows)}")
    missing = [str(n) for n in names if not n.is_file()]
    if missing:
        raise InputError(f"lights file {str(path)!r} names {len(missing)} missing image(s), e.g. {missing[0]!r}")
    return names, _unit_lights(L, f"lights file {str(path)!r}", [n.name for n in names])


def write_lp(path, names, lights) -> str:
    """The text of an ``.lp`` file for these images and directions (written to ``path`` if given)."""
    text = f"{len(names)}\n" + "".join(f"{Path(n).name} {x:.6f} {y:.6f} {z:.6f}\n" for n, (x, y, z) in zip(names, lights))
    if path is not None:
        Path(path).write_text(text)
    return text


#: A sphere's highlight is a small spot: its brightest pixels (within 95 % of the peak) lie within this
#: share of the radius of their centroid, or the circle is taken for no shiny sphere's.
HIGHLIGHT_SPREAD = 0.3


def sphere_lights(images, sphere, names=None) -> np.ndarray:
    """Light directions from the highlight on a shiny sphere seen in each image (orthographic camera;
    images as photos, or as linear luminance (H, W) float):
    ``sphere`` = (x, y, r), its circle in pixels (x right, y down from the top-left). The highlight is the
    centroid of the brightest pixels inside the circle; there the sphere's normal ``n`` is halfway
    between the light and the camera (0, 0, 1), so the light is ``2 (n.v) n - v``. (N, 3) unit."""
    cx, cy, r = (float(v) for v in sphere)
    out = []
    for k, img in enumerate(images):
        h, w = np.shape(img)[:2]
        # the circle's bounding box only: the rest of the photo is not looked at
        x0, x1 = int(np.clip(math.floor(cx - r), 0, w)), int(np.clip(math.ceil(cx + r) + 1, 0, w))
        y0, y1 = int(np.clip(math.floor(cy - r), 0, h)), int(np.clip(math.ceil(cy + r) + 1, 0, h))
        grey = _luminance(np.asarray(img)[y0:y1, x0:x1])
        yy, xx = np.mgrid[y0:y1, x0:x1]
        inside = (xx + 0.5 - cx) ** 2 + (yy + 0.5 - cy) ** 2 <= (0.95 * r) ** 2
        if not inside.any():
            raise InputError(f"--sphere {cx:g},{cy:g},{r:g} lies outside image {k + 1} ({w}x{h})")
        peak = grey[inside].max()
        if peak <= 0:
            raise InputError(f"image {k + 1} is black inside the sphere: no highlight to find the light by")
        spot = inside & (grey >= 0.95 * peak)
        weights = grey[spot]
        hx = float((xx[spot] + 0.5) @ weights / weights.sum())
        hy = float((yy[spot] + 0.5) @ weights / weights.sum())
        spread = float(np.sqrt((xx[spot] + 0.5 - hx) ** 2 + (yy[spot] + 0.5 - hy) ** 2).max()) / r
        if spread > HIGHLIGHT_SPREAD:
            photo = names[k] if names is not None else f"image {k + 1}"
            raise InputError(f"--sphere {cx:g},{cy:g},{r:g}: {photo} shows no highlight in that circle (its brightest pixels "
                             f"spread over {spread:.2f} of the radius; a shiny sphere's highlight is one small spot): is the "
                             "circle the sphere's? (x,y the centre and r the radius, in pixels from the top-left)")
        nx, ny = (hx - cx) / r, -(hy - cy) / r
        nz = math.sqrt(max(0.0, 1.0 - nx * nx - ny * ny))
        n = np.array([nx, ny, nz])
        out.append(2 * n[2] * n - np.array([0.0, 0.0, 1.0]))
    return _unit_lights(np.array(out), f"the lights from the sphere at {cx:g},{cy:g},{r:g}", names)


#: A photo's pixel is a sphere's highlight candidate where it is this many times its median over the
#: photos (plus a floor); a shiny sphere's highlight is many times its usual value, lit paint is not.
HIGHLIGHT_RATIO = 3.0
#: How far from the centre a highlight can lie, as a share of the radius (light at the horizon: sin 45).
HIGHLIGHT_REACH = 0.75
#: The side, in pixels, that the sphere search works at (larger photos are reduced by an integer factor).
SPHERE_SEARCH_SIDE = 512
#: Edges weaker than this (the gradient of the square root of linear luminance, per pixel) are noise.
EDGE_FLOOR = 0.004
#: The most edge pixels that vote for the sphere's outline (the strongest).
MAX_EDGE_PIXELS = 40_000
#: The most cells (centres x radii) of the Hough accumulator, float32: about 64 MB, a few copies at once.
MAX_HOUGH_CELLS = 16_000_000


def _reduce(a: np.ndarray, f: int, combine) -> np.ndarray:
    """(H, W) reduced over ``f`` x ``f`` blocks (the ragged edge dropped) by the ufunc ``combine``
    (np.maximum: the blocks' largest; np.add: their sums, as float32), as element-wise operations on
    strided slices (reducing a short inner axis is many times slower)."""
    h, w = (a.shape[0] // f) * f, (a.shape[1] // f) * f
    a = a[:h, :w] if combine is np.maximum else a[:h, :w].astype(np.float32)
    rows = combine.reduce([a[i::f] for i in range(f)])
    return combine.reduce([rows[:, j::f] for j in range(f)])


def _edges(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The gradient (gx, gy) of ``img`` (H, W) after a [1 2 1] smoothing, and its magnitude."""
    pad = np.pad(img.astype(np.float32), 1, mode="edge")
    sm = (pad[:-2] + 2 * pad[1:-1] + pad[2:]) / 4
    sm = (sm[:, :-2] + 2 * sm[:, 1:-1] + sm[:, 2:]) / 4
    gy, gx = np.gradient(sm)
    return gx, gy, np.hypot(gx, gy)


def _thin_edges(gx: np.ndarray, gy: np.ndarray, mag: np.ndarray) -> np.ndarray:
    """Where ``mag`` is at least its two neighbours across the edge (along the gradient, in one of
    four directions): the edges one pixel thin, as Canny's non-maximum suppression makes them."""
    pad = np.pad(mag, 1)
    h, w = mag.shape
    octant = np.rint(np.arctan2(gy, gx) / (np.pi / 4)).astype(np.int64) % 4  # 0: x, 1: diagonal, 2: y, 3: anti
    keep = np.zeros(mag.shape, bool)
    for k, (dy, dx) in enumerate(((0, 1), (1, 1), (1, 0), (1, -1))):
        a = pad[1 + dy:h + 1 + dy, 1 + dx:w + 1 + dx]
        b = pad[1 - dy:h + 1 - dy, 1 - dx:w + 1 - dx]
        keep |= (octant == k) & (mag >= a) & (mag >= b)
    return keep


def find_sphere(luminance) -> tuple[float, float, float] | None:
    """The circle ``(x, y, r)`` (pixels, x right and y down from the top-left corner, as ``--sphere``
    takes it) of a shiny sphere seen in every photo, or None where none is found.

    ``luminance``: (N, H, W) linear luminance, float in [0, 1] or uint16 (65535 = 1). A shiny sphere
    shows one small highlight per photo, many times brighter than that pixel is in the other photos
    (:data:`HIGHLIGHT_RATIO`), and the highlights of all photos lie inside its circle, within
    :data:`HIGHLIGHT_REACH` of its radius from the centre. The circle is its outline in the photos' mean:
    found by a gradient Hough transform around the highlights (at most :data:`SPHERE_SEARCH_SIDE` pixels a
    side), kept only if it holds the highlights, then refined at full size by a least-squares circle
    through the outline's edge pixels. Found within a few tenths of a pixel on a dark, grey or light
    ground; where the sphere's rim is about as bright as the ground, the edge its shading makes just
    inside the rim can be taken for the outline (a pixel small: about 3 degrees in the lights at a
    radius of 40 pixels); give the circle then (``--sphere``)."""
    lum = np.asarray(luminance)
    n, H, W = lum.shape
    unit = np.float32(1 / 65535) if lum.dtype == np.uint16 else np.float32(1)
    f = max(1, math.ceil(max(H, W) / SPHERE_SEARCH_SIDE))
    peaks = np.stack([_reduce(lum[k], f, np.maximum) for k in range(n)]).astype(np.float32) * unit
    mean = sum(_reduce(lum[k], f, np.add) for k in range(n)) * (unit / (n * f * f))
    ratio = peaks / (np.median(peaks, axis=0) + 0.1 * peaks.reshape(n, -1).max(axis=1)[:, None, None])
    h, w = ratio.shape[1:]
    flat = ratio.reshape(n, -1)
    best = flat.argmax(axis=1)
    spots = np.stack([best % w + 0.5, best // w + 0.5], axis=1)[flat[np.arange(n), best] >= HIGHLIGHT_RATIO]
    if len(spots) < 3:
        return None
    centre = np.median(spots, axis=0)
    d = np.linalg.norm(spots - centre, axis=1)
    core = spots[d <= np.quantile(d, 0.6) + 1e-9]
    reach = float(np.linalg.norm(core - centre, axis=1).max()) + 1.0
    r_lo, r_hi = max(3, int(reach / (2 * HIGHLIGHT_REACH))), int(min(min(h, w) / 2, 12 * reach + 8))
    if r_hi <= r_lo:
        return None
    gx, gy, mag = _edges(np.sqrt(mean))  # roughly perceptual: a dark sphere's outline on a dark ground counts
    x0, x1 = int(max(0, centre[0] - r_hi - 2)), int(min(w, centre[0] + r_hi + 2))
    y0, y1 = int(max(0, centre[1] - r_hi - 2)), int(min(h, centre[1] + r_hi + 2))
    win = mag[y0:y1, x0:x1]
    strong = _thin_edges(gx[y0:y1, x0:x1], gy[y0:y1, x0:x1], win) & (win > EDGE_FLOOR)
    if strong.sum() > MAX_EDGE_PIXELS:  # the strongest ones
        strong &= win >= np.partition(win[strong], -MAX_EDGE_PIXELS)[-MAX_EDGE_PIXELS]
    ey, ex = np.nonzero(strong)
    ux, uy = gx[y0:y1, x0:x1][strong] / win[strong], gy[y0:y1, x0:x1][strong] / win[strong]
    wy, wx = y1 - y0, x1 - x0
    step = max(1, math.ceil(wy * wx * (r_hi - r_lo + 1) / MAX_HOUGH_CELLS))  # memory: radii this far apart
    radii = np.arange(r_lo, r_hi + 1, step)
    votes = np.zeros(wy * wx * len(radii), np.float32)
    for sign in (1.0, -1.0):  # the centre lies along the gradient, on one side or the other
        cx = np.rint(ex[:, None] + 0.5 + sign * ux[:, None] * radii - 0.5).astype(np.int64)
        cy = np.rint(ey[:, None] + 0.5 + sign * uy[:, None] * radii - 0.5).astype(np.int64)
        ok = (cx >= 0) & (cx < wx) & (cy >= 0) & (cy < wy)
        idx = (cy * wx + cx) * len(radii) + np.arange(len(radii))[None, :]
        votes += np.bincount(idx[ok], minlength=votes.size).astype(np.float32)
    # the votes of one circle spread over neighbouring cells (gradient directions are a degree or so off):
    # each cell counts its 3 x 3 x 3 neighbourhood, per unit of circumference
    acc = np.pad(votes.reshape(wy, wx, len(radii)), 1)
    near = sum(acc[1 + dy:wy + 1 + dy, 1 + dx:wx + 1 + dx, 1 + dr:len(radii) + 1 + dr]
               for dy in (-1, 0, 1) for dx in (-1, 0, 1) for dr in (-1, 0, 1))
    score = near / (2 * np.pi * radii.astype(np.float32))
    found = None
    for i in np.argsort(score, axis=None)[::-1][:200]:
        cy, cx, ri = np.unravel_index(i, score.shape)
        c = np.array([x0 + cx + 0.5, y0 + cy + 0.5])
        inside = np.linalg.norm(core - c, axis=1) <= HIGHLIGHT_REACH * radii[ri] + 1.0
        if inside.all() and score[cy, cx, ri] >= 0.3:  # the outline: edge votes on a third of the circle
            found = (c[0] * f, c[1] * f, float(radii[ri] * f))
            break
    if found is None:
        return None
    return _refine_circle(lum, unit, found, band=2.0 + f * step)  # the band: the search's resolution


def _refine_circle(lum: np.ndarray, unit, circle, band: float) -> tuple[float, float, float]:
    """The circle ``(x, y, r)`` fitted by least squares (Kasa's algebraic fit) to the edge pixels of the
    photos' mean within ``band`` pixels of ``circle``, weighted by their edge strength; again with the
    band narrowed, down to 1.5 pixels."""
    n, H, W = lum.shape
    cx, cy, r = circle
    x0, x1 = int(max(0, cx - r - 2 * band)), int(min(W, cx + r + 2 * band + 1))
    y0, y1 = int(max(0, cy - r - 2 * band)), int(min(H, cy + r + 2 * band + 1))
    mean = sum(lum[k, y0:y1, x0:x1].astype(np.float32) for k in range(n)) * (unit / n)
    _, _, mag = _edges(np.sqrt(mean))
    yy, xx = np.mgrid[y0:y1, x0:x1] + 0.5
    for _ in range(3 + max(0, math.ceil(math.log(1.5 / band, 0.6)))):
        sel = np.abs(np.hypot(xx - cx, yy - cy) - r) <= band
        wgt = mag[sel] ** 2
        if not wgt.sum() > 0:  # no outline left in the band: keep the circle as it is
            break
        px, py = xx[sel], yy[sel]
        A = np.stack([px, py, np.ones_like(px)], axis=1) * np.sqrt(wgt)[:, None]
        b = -(px * px + py * py) * np.sqrt(wgt)
        (D, E, F), *_ = np.linalg.lstsq(A, b, rcond=None)
        cx, cy = -D / 2, -E / 2
        r = math.sqrt(max(cx * cx + cy * cy - F, 1.0))
        band = max(1.5, band * 0.6)
    return float(cx), float(cy), float(r)


# ---------------------------------------------------------------------- images


def _linear(img: np.ndarray) -> np.ndarray:
    """An image as linear light in [0, 1], float32 (H, W, 3): sRGB decoded; 16-bit and float kept."""
    a = np.asarray(img)
    if a.ndim == 2:
        a = np.repeat(a[..., None], 3, axis=2)
    a = a[..., :3]
    if a.dtype == np.uint8:
        return _SRGB_TABLE[8][a]
    if a.dtype == np.uint16:
        return _SRGB_TABLE[16][a]
    return np.clip(a.astype(np.float32), 0, None)  # float: taken as linear already


#: sRGB decoding of every 8- and 16-bit value, looked up instead of computed per pixel.
_SRGB_TABLE = {bits: srgb_to_linear(np.arange(2 ** bits) / (2 ** bits - 1)).astype(np.float32) for bits in (8, 16)}


#: Rec. 709 luminance of linear RGB.
_LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)


def _luminance(img: np.ndarray) -> np.ndarray:
    return _linear(img) @ _LUMA


def _read_photo(path) -> np.ndarray:
    from .io import _image_to_array, _open_image

    img = _open_image(Path(path), "photo")
    try:
        return _image_to_array(img)
    finally:
        img.close()


# ---------------------------------------------------------------------- fitting


def _solve3(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solutions of the symmetric 3x3 systems ``A`` (P, 6: xx, xy, xz, yy, yz, zz) ``g = b`` (P, 3) by
    cofactors, and the determinants (P,)."""
    xx, xy, xz, yy, yz, zz = A.T
    c_xx, c_xy, c_xz = yy * zz - yz * yz, xz * yz - xy * zz, xy * yz - xz * yy
    c_yy, c_yz, c_zz = xx * zz - xz * xz, xy * xz - xx * yz, xx * yy - xy * xy
    det = xx * c_xx + xy * c_xy + xz * c_xz
    inv = 1.0 / np.where(det != 0, det, 1.0)
    bx, by, bz = b.T
    g = np.stack([c_xx * bx + c_xy * by + c_xz * bz, c_xy * bx + c_yy * by + c_yz * bz,
                  c_xz * bx + c_yz * by + c_zz * bz], axis=1) * inv[:, None]
    return g, det


def photometric_stereo(samples: np.ndarray, lights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Robust Lambertian photometric stereo of ``samples`` (N, P) linear intensities under ``lights``
    (N, 3) unit. Returns ``g`` (P, 3) = albedo x normal, ``keep`` (N, P) bool (the samples fitted),
    ``confidence`` (P,) and the residuals (N, P) of the samples kept (0 elsewhere)."""
    samples = np.asarray(samples, np.float32)
    lights32 = np.asarray(lights, np.float32)
    n, p = samples.shape
    lo, hi = int(math.floor(DARK_SHARE * n)), n - int(math.floor(BRIGHT_SHARE * n))
    ordered = np.sort(samples, axis=0)  # for N of a few dozen, several times faster than np.partition on axis 0
    keep = (samples >= ordered[lo]) & (samples <= ordered[hi - 1]) & (samples < SATURATED) & (samples > 1e-4)
    outer = np.stack([lights[:, 0] * lights[:, 0], lights[:, 0] * lights[:, 1], lights[:, 0] * lights[:, 2],
                      lights[:, 1] * lights[:, 1], lights[:, 1] * lights[:, 2], lights[:, 2] * lights[:, 2]], axis=1)
    count = keep.sum(axis=0)
    w = keep.astype(np.float32)
    outer = outer.astype(np.float32)
    for _ in range(2):  # least squares, then once reweighted by the residuals (Cauchy)
        A = (w.T @ outer).astype(np.float64)  # (P, 6), a matrix product instead of a per-pixel sum
        b = ((w * samples).T @ lights32).astype(np.float64)
        g, det = _solve3(A, b)
        trace = A[:, 0] + A[:, 3] + A[:, 5]
        ok = (count >= 3) & (det > 1e-6 * np.maximum(trace, 1e-12) ** 3)
        g[~ok] = 0.0
        pred = lights32 @ g.T.astype(np.float32)
        np.maximum(pred, 0.0, out=pred)
        resid = samples - pred
        resid *= keep
        scale = 2.5 * np.sqrt(np.einsum("kp,kp->p", resid, resid) / np.maximum(count, 1)) + 1e-6
        w = keep / (1.0 + (resid / scale.astype(np.float32)) ** 2)
    confidence = np.where(ok, np.clip(count / max(1, hi - lo), 0.0, 1.0), 0.0)  # 1: nothing else left out
    return g, keep, confidence, resid


#: The share of each pixel's ratios Y / (n.l) below its luminance albedo: shadows lower some ratios,
#: highlights raise others (dichromatic albedo).
ALBEDO_SHARE = 0.3


def _luminance_albedo(lum: np.ndarray, normals: np.ndarray, lights: np.ndarray, rows: int) -> np.ndarray:
    """Each pixel's luminance albedo (H, W): the :data:`ALBEDO_SHARE` quantile of its samples' ``Y / (n.l)``
    (``lum`` (N, H, W) uint16) among those lit at more than 0.2 and not saturated, in tiles of ``rows``."""
    n_img, h, w = lum.shape
    out = np.zeros((h, w), np.float32)
    for r0 in range(0, h, rows):
        r1 = min(h, r0 + rows)
        y = lum[:, r0:r1].reshape(n_img, -1)
        shade = lights.astype(np.float32) @ normals[r0:r1].reshape(-1, 3).T  # (N, P)
        ok = shade > 0.2
        ok &= y < np.uint16(SATURATED * 65535)
        ratio = y.astype(np.float32)
        ratio *= np.float32(1 / 65535)
        ratio /= np.maximum(shade, np.float32(0.2), out=shade)
        ratio[~ok] = np.inf  # the unlit and saturated last
        count = ok.sum(axis=0)
        ratio.sort(axis=0)  # (np.sort along axis 0 beats np.partition there several times over)
        pick = np.floor(ALBEDO_SHARE * np.maximum(count - 1, 0)).astype(np.int64)
        value = np.take_along_axis(ratio, pick[None, :], axis=0)[0]
        out[r0:r1] = np.where(count > 0, value, 0.0).reshape(r1 - r0, w)
    return out


def integrate_normals(normals: np.ndarray, confidence: np.ndarray | None = None) -> np.ndarray:
    """Heights z (H, W), object units (the image 1 unit tall), whose slopes best match the normals'
    ``dz/dx = -nx / nz``, ``dz/dy = -ny / nz`` in least squares: Frankot-Chellappa on the mirrored (even)
    extension of the slope field, which is the Poisson solve with Neumann boundaries. Rows run down
    the image and y up, so ``dz/drow = -dz/dy``. Pixels whose normal is further than
    :data:`MAX_SLOPE_ANGLE` from the camera, or whose ``confidence`` is 0, pull no slope in. The mean
    height is 0."""
    h, w = normals.shape[:2]
    nz = np.maximum(normals[..., 2], 1e-3)
    px = 1.0 / h  # object units per pixel
    zx = -normals[..., 0] / nz * px  # per pixel, along columns
    zr = normals[..., 1] / nz * px  # per pixel, along rows (down)
    # a normal further than MAX_SLOPE_ANGLE from the camera pulls no slope in, as an unsure pixel does:
    # a few such (fits spoilt at a shadow's edge) carry slopes hundreds of times the paint's and tilt the
    # whole surface with them
    steep = normals[..., 2] < math.cos(math.radians(MAX_SLOPE_ANGLE))
    zx, zr = np.where(steep, 0.0, zx), np.where(steep, 0.0, zr)
    if confidence is not None:  # unreliable pixels pull no slope in
        zx, zr = zx * (confidence > 0), zr * (confidence > 0)
    # even extension: z mirrored; its x-slope mirrored with a sign change across the vertical mirror, etc.
    ex = np.concatenate([zx, -zx[:, ::-1]], axis=1)
    ex = np.concatenate([ex, ex[::-1]], axis=0)
    er = np.concatenate([zr, zr[:, ::-1]], axis=1)
    er = np.concatenate([er, -er[::-1]], axis=0)
    H, W = ex.shape
    u = np.fft.rfftfreq(W) * 2 * np.pi  # real data: half the spectrum
    v = np.fft.fftfreq(H) * 2 * np.pi
    # the symbols of central differences (i sin): exact for the discrete slopes of smooth fields
    du, dv = (1j * np.sin(u))[None, :], (1j * np.sin(v))[:, None]
    denom = np.abs(du) ** 2 + np.abs(dv) ** 2
    denom[0, 0] = 1.0
    Z = (np.conj(du) * np.fft.rfft2(ex) + np.conj(dv) * np.fft.rfft2(er)) / denom
    Z[0, 0] = 0.0
    z = np.fft.irfft2(Z, s=(H, W))[:h, :w]
    return (z - z.mean()).astype(np.float64)


def capture(images, lights=None, *, sphere=None, dichromatic=True, names=None, progress=None) -> Capture:
    """Photometric stereo of ``images`` (paths or arrays, one camera, one size) under ``lights`` ((N, 3)
    towards the lights) or, with ``sphere`` = (x, y, r), the lights its highlight shows; with neither,
    the lights of a shiny sphere :func:`find_sphere` finds in the photos (an :class:`InputError` if none).

    ``dichromatic``: fit each coloured pixel on its colour's distance from grey, which a white highlight
    does not change (highlights on dielectric paint and varnish have the light's colour: the photos must be
    white-balanced), and only grey pixels on their luminance; False fits every pixel on its luminance.

    The passes: the photos decoded (:func:`_decode`), the lights (:func:`_capture_lights`), the normals
    fitted (:func:`_fit_normals`), the albedo with the normals fixed (:func:`_fit_albedo`), and the
    heights integrated from the normals (:func:`integrate_normals`)."""
    paths = [Path(i) for i in images] if all(isinstance(i, (str, os.PathLike)) for i in images) else None
    if len(images) < 3:
        raise InputError(f"photometric stereo needs at least 3 photos under different lights; got {len(images)}")
    names = names or ([p.name for p in paths] if paths else [f"image {k + 1}" for k in range(len(images))])
    lum, chroma, kept_photos = _decode(images, paths, names, dichromatic, progress)
    L, sphere, lights_from, warnings = _capture_lights(lum, lights, sphere, names)
    normals, confidence, sq, kept, colour_pixels = _fit_normals(lum, chroma, L, progress)
    albedo = _fit_albedo(images, paths, kept_photos, lum, normals, L, dichromatic, progress)
    z = integrate_normals(normals, confidence)
    zmin, zmax = float(z.min()), float(z.max())
    scale = max(zmax - zmin, 0.0)
    height = ((z - zmin) / scale if scale > 0 else np.zeros_like(z)).astype(np.float32)
    midlevel = -zmin / scale if scale > 0 else 0.0  # z = scale (height - midlevel): the mean surface at 0
    h, w = normals.shape[:2]
    return Capture(albedo=np.clip(albedo, 0, 1).astype(np.float32), normals=normals, height=height, height_scale=scale,
                   midlevel=float(midlevel), confidence=confidence, lights=L,
                   residuals=np.sqrt(sq / np.maximum(kept, 1)), excluded=1.0 - kept / float(h * w), names=list(names),
                   sphere=None if sphere is None else tuple(float(v) for v in sphere), lights_from=lights_from,
                   colour_fitted=colour_pixels / float(h * w), warnings=warnings, dichromatic=bool(dichromatic))


def _decode(images, paths, names, dichromatic: bool, progress):
    """Each photo decoded once into 16-bit linear luminance and, with ``dichromatic``, distance from grey
    (memory: N x H x W x 4 bytes): ``(lum, chroma or None, kept_photos)``, the decoded photos kept for the
    albedo pass while they are small (else read again there)."""
    kept_photos: list = []
    kept_bytes = 0
    shape = None
    lum = chroma = None
    for k, item in enumerate(images):
        arr = _read_photo(item) if paths else np.asarray(item)
        kept_bytes += arr.nbytes
        if paths and kept_bytes <= KEEP_DECODED:
            kept_photos.append(arr)
        if shape is None:
            shape = arr.shape[:2]
            lum = np.empty((len(images),) + shape, np.uint16)
            chroma = np.empty_like(lum) if dichromatic else None
        elif arr.shape[:2] != shape:
            raise InputError(f"photos must all be the size of the first ({shape[1]}x{shape[0]}); {names[k]} is "
                             f"{arr.shape[1]}x{arr.shape[0]}")
        lin = _linear(arr)
        y = lin @ _LUMA
        if float(y.max()) <= 0.0:
            raise InputError(f"photo {names[k]} is all black: it shows no light")
        lum[k] = np.clip(np.rint(y * 65535), 0, 65535).astype(np.uint16)
        if chroma is not None:  # the distance from grey: |c - mean(c)|^2 = |c|^2 - (sum c)^2 / 3
            total = lin.sum(axis=2)
            away = np.einsum("hwc,hwc->hw", lin, lin) - total * total * np.float32(1 / 3)
            chroma[k] = np.rint(np.sqrt(np.clip(away, 0, 1)) * 65535).astype(np.uint16)
        if progress:
            progress("read", k + 1, len(images))
    return lum, chroma, kept_photos


def _capture_lights(lum, lights, sphere, names):
    """The unit light directions, given or from a sphere's highlights (given or found in ``lum``):
    ``(L, sphere, lights_from, warnings)``."""
    n_img = lum.shape[0]
    lights_from = "given"
    if lights is None:
        lights_from = "sphere given" if sphere is not None else "sphere found"
        if sphere is None:
            sphere = find_sphere(lum)
        if sphere is None:
            raise InputError("no light directions were given and no shiny sphere was found in the photos (one small highlight "
                             "per photo inside a round outline): give the directions (an .lp file, --lights) or the "
                             "sphere's circle (--sphere X,Y,R)")
        # from the luminance already decoded: the photos are not read again, nor held all at once
        lights = sphere_lights((lum[k] * np.float32(1 / 65535) for k in range(n_img)), sphere, names)
    else:
        sphere = None
    L = _unit_lights(lights, "the light directions", names)
    if len(L) != n_img:
        raise InputError(f"{len(L)} light directions for {n_img} photos")
    warnings = []
    sv = np.linalg.svd(L, compute_uv=False)
    if sv[-1] < FLAT_LIGHTS * sv[0]:
        warnings.append(f"the lights lie nearly in one plane (smallest spread {sv[-1] / sv[0]:.3f} of the largest, "
                        f"under {FLAT_LIGHTS:g}): the normals will be noisy across it; light the painting from more sides")
    return L, sphere, lights_from, warnings


def _fit_normals(lum, chroma, L, progress):
    """Unit normals and confidence per pixel, in tiles of rows; coloured pixels fitted on their colour
    (``chroma``, free of white highlights), grey ones on their luminance: ``(normals, confidence, squared
    residuals per photo, samples kept per photo, coloured pixels)``."""
    n_img, h, w = lum.shape
    normals = np.zeros((h, w, 3), np.float32)
    confidence = np.zeros((h, w), np.float32)
    sq = np.zeros(n_img)
    kept = np.zeros(n_img)
    colour_pixels = 0
    rows = _tile_rows(n_img, w)
    for r0 in range(0, h, rows):
        r1 = min(h, r0 + rows)
        y = lum[:, r0:r1].reshape(n_img, -1)
        if chroma is None:
            g, keep, conf, resid = photometric_stereo(y * np.float32(1 / 65535.0), L)
        else:
            c = chroma[:, r0:r1].reshape(n_img, -1)
            grey = c.sum(axis=0, dtype=np.uint32) < CHROMA_SHARE * y.sum(axis=0, dtype=np.uint32)
            g, keep, conf, resid = photometric_stereo(c * np.float32(1 / 65535.0), L)
            if grey.any():
                fitted = photometric_stereo(y[:, grey] * np.float32(1 / 65535.0), L)
                for whole, part in zip((g, keep.T, conf, resid.T), (fitted[0], fitted[1].T, fitted[2], fitted[3].T)):
                    whole[grey] = part
            colour_pixels += int((~grey).sum())
        length = np.linalg.norm(g, axis=1)
        nrm = np.where(length[:, None] > 1e-9, g / np.maximum(length, 1e-12)[:, None], [0.0, 0.0, 1.0])
        nrm[nrm[:, 2] < 0] *= -1  # facing the camera
        normals[r0:r1] = nrm.reshape(r1 - r0, w, 3)
        confidence[r0:r1] = conf.reshape(r1 - r0, w)
        sq += (resid ** 2).sum(axis=1)
        kept += keep.sum(axis=1)
        if progress:
            progress("fit", r1, h)
    return normals, confidence, sq, kept, colour_pixels


def _tile_rows(n_img: int, w: int) -> int:
    """Rows of the photos a tile of the fit takes (:data:`TILE_VALUES` samples at most)."""
    return max(1, TILE_VALUES // max(1, n_img * w))


def _fit_albedo(images, paths, kept_photos, lum, normals, L, dichromatic: bool, progress):
    """The colour albedo per channel, the normals fixed: rho_c = sum(w I_c (n.l)) / sum(w (n.l)^2); with
    ``dichromatic``, only the colour's difference from luminance so (white highlights cancel in it) and
    the luminance albedo from the ratios Y / (n.l), of which highlights raise some and shadows lower some."""
    n_img, h, w = lum.shape
    rho_y = _luminance_albedo(lum, normals, L, _tile_rows(n_img, w)) if dichromatic else None
    num = np.zeros((h, w, 3), np.float32)
    den = np.zeros((h, w), np.float32)
    upper = None
    if rho_y is None:  # each pixel's brightest samples (highlights) are left out here too: the largest one kept
        hi = n_img - int(math.floor(BRIGHT_SHARE * n_img))
        upper = np.sort(lum, axis=0)[hi - 1]
    for k, item in enumerate(images):
        if not paths:
            arr = np.asarray(item)
        else:
            arr = kept_photos[k] if k < len(kept_photos) else _read_photo(item)
        c = _linear(arr)
        shade = np.clip(normals @ L[k].astype(np.float32), 0, None)
        if rho_y is None:
            shade *= (lum[k] < np.uint16(SATURATED * 65535)) & (lum[k] <= upper) & (shade > 0.2)
        else:
            shade *= (lum[k] < np.uint16(SATURATED * 65535)) & (shade > 0.2)
            c -= (lum[k] * np.float32(1 / 65535))[..., None]
        num += c * shade[..., None]
        den += shade * shade
        if progress:
            progress("albedo", k + 1, n_img)
    albedo = np.where(den[..., None] > 1e-9, num / np.maximum(den, 1e-12)[..., None], 0.0)
    if rho_y is not None:
        albedo += rho_y[..., None]
    return albedo


# ---------------------------------------------------------------------- the folder


def _method(dichromatic: bool) -> str:
    """How the capture was fitted, for ``params.json``: from the constants it was fitted with."""
    return (f"robust Lambertian photometric stereo (darkest {DARK_SHARE:.0%} and brightest {BRIGHT_SHARE:.0%} of each "
            "pixel's samples and saturated ones left out, once reweighted)"
            + (", coloured pixels on their distance from grey (dichromatic: free of white highlights)" if dichromatic else "")
            + f", Frankot-Chellappa integration with mirrored boundaries (normals over {MAX_SLOPE_ANGLE:g} degrees from "
              "the camera left out)")


def capture_folder_contents(c: Capture, photos, *, height_scale: float | None = None,
                            lights_from: str | None = None) -> dict[str, bytes | str]:
    """The files of the painting folder of capture ``c`` (:data:`CAPTURE_FILES`, by name), encoded:
    ``painting.png`` (the albedo), ``height.png``, ``normal.png``, ``params.json`` (its height scale:
    ``height_scale`` if given, else the recovered one), ``capture.json`` (the photos, lights, their
    source ``lights_from`` (default: ``c.lights_from``), residuals, warnings), ``confidence.png`` and
    ``preview.png``; every other command takes the folder."""
    import json

    from ._version import __version__
    from .heightfield import encode_normal_map
    from .io import height_png_bytes, png_bytes
    from .render import preview_image

    scale = height_scale if height_scale is not None else c.height_scale
    painting = c.painting
    params = {"impasto": __version__, "source": "capture", "size": [painting.shape[1], painting.shape[0]],
              "height_scale": scale, "midlevel": c.midlevel, "recovered_height_scale": c.height_scale,
              "method": _method(c.dichromatic)}
    record = {"photos": [str(p) for p in photos], "lights": c.lights.tolist(), "lights_from": lights_from or c.lights_from,
              "sphere": None if c.sphere is None else [round(v, 3) for v in c.sphere],
              "residuals": [round(float(r), 6) for r in c.residuals], "excluded": [round(float(e), 4) for e in c.excluded],
              "low_confidence_pixels": low_confidence_pixels(c), "colour_fitted": round(float(c.colour_fitted), 4),
              "warnings": c.warnings}
    return {PAINTING_FILE: png_bytes(painting), HEIGHT_FILE: height_png_bytes(c.height),
            "normal.png": png_bytes(encode_normal_map(c.normals, "opengl", 8)),
            PARAMS_FILE: json.dumps(params, indent=2), "capture.json": json.dumps(record, indent=2),
            "confidence.png": png_bytes(np.clip(np.rint(c.confidence * 255), 0, 255).astype(np.uint8)),
            "preview.png": png_bytes(preview_image(painting, c.height, scale))}


def low_confidence_pixels(c: Capture) -> int:
    """How many pixels of capture ``c`` have a confidence under 0.3 (``capture.json`` says it)."""
    return int((c.confidence < 0.3).sum())


def write_capture_folder(c: Capture, out_dir, photos, **options) -> list[Path]:
    """Write the painting folder of capture ``c`` into ``out_dir`` (made if missing; other files in it are
    kept), as a whole or not at all; returns the files. ``options``: :func:`capture_folder_contents`'s."""
    from .outputs import Outputs

    with Outputs(inputs={"photo": [Path(p) for p in photos if isinstance(p, (str, os.PathLike))]}) as out:
        folder = out.folder(out_dir, owned=CAPTURE_FILES)
        return [out.write(folder / name, data) for name, data in capture_folder_contents(c, photos, **options).items()]
