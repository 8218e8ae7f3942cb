"""The capture's lights: directions from an ``.lp`` file or from the highlight on a shiny sphere in the
photos (given or found), checked as a capture needs them; and which photos and lights file go together."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .photos import linear_luminance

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
    big = np.asarray(~(np.abs(L) <= 1e100).all(axis=1))  # (its square would overflow: said as not finite, with no warning)
    n = np.linalg.norm(np.where(big[:, None], 0.0, L), axis=1)
    bad = np.nonzero(big | (n < 1e-9))[0]
    if len(bad):
        raise InputError(f"{where}: the direction of image {bad[0] + 1} is zero, not finite or too large ({L[bad[0]].tolist()})")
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


def read_lp(path, positions: bool = False) -> tuple[list[Path], np.ndarray]:
    """An ``.lp`` file: the count, then ``name x y z`` per image (names relative to the file's folder).
    Returns the image paths and the (N, 3) unit directions towards the lights; with ``positions``, the
    file gives the lights' positions (painting units) and they are returned as they are, finite."""
    path = Path(path)
    from ..io import _check_readable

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
    if positions:
        if not np.isfinite(L).all():
            raise InputError(f"lights file {str(path)!r} gives a position that is not a number")
        return names, L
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


#: The largest coordinate or radius of a ``--sphere`` circle, in pixels (a photo impasto reads is smaller).
MAX_SPHERE = 1e6


def sphere_lights(images, sphere, names=None) -> np.ndarray:
    """Light directions from the highlight on a shiny sphere seen in each image (orthographic camera;
    images as photos, or as linear luminance (H, W) float):
    ``sphere`` = (x, y, r), its circle in pixels (x right, y down from the top-left). The highlight is the
    centroid of the brightest pixels inside the circle; there the sphere's normal ``n`` is halfway
    between the light and the camera (0, 0, 1), so the light is ``2 (n.v) n - v``. (N, 3) unit."""
    cx, cy, r = (float(v) for v in sphere)
    if not all(math.isfinite(v) and abs(v) <= MAX_SPHERE for v in (cx, cy, r)) or r <= 0:
        raise InputError(f"--sphere X,Y,R must be the sphere's centre and its radius in pixels, R more than 0 and each "
                         f"within +-{MAX_SPHERE:g}; got {cx:g},{cy:g},{r:g}")
    out = []
    for k, img in enumerate(images):
        h, w = np.shape(img)[:2]
        # the circle's bounding box only: the rest of the photo is not looked at
        x0, x1 = int(np.clip(math.floor(cx - r), 0, w)), int(np.clip(math.ceil(cx + r) + 1, 0, w))
        y0, y1 = int(np.clip(math.floor(cy - r), 0, h)), int(np.clip(math.ceil(cy + r) + 1, 0, h))
        grey = linear_luminance(np.asarray(img)[y0:y1, x0:x1])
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
    gy, gx = (np.asarray(g) for g in np.gradient(sm))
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

def capture_lights(lum, lights, sphere, names):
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


@dataclass(frozen=True)
class CaptureInputs:
    """The photos of a capture and the lights that go with them (:func:`capture_inputs`)."""

    photos: list[Path]
    #: (N, 3) towards the lights, in the photos' order, from the lights file; None: from a shiny sphere.
    lights: np.ndarray | None = None
    #: The ``.lp`` file the lights come from, if any.
    lights_file: Path | None = None
    #: Whether that file was found beside the photos rather than given.
    found_beside: bool = False

    def lights_from(self, sphere=None, found=None) -> str:
        """Where the lights come from, in words (``capture.json`` records it): the lights file, the
        ``sphere`` given (x, y, r), the sphere ``found`` in the photos, or a sphere still to look for."""
        if self.lights_file is not None:
            return f"lights from {self.lights_file}" + (" (found beside the photos)" if self.found_beside else "")
        if found is not None:
            return "lights from the shiny sphere found at " + ",".join(f"{v:.1f}" for v in found)
        if sphere is not None:
            return "lights from the sphere at " + ",".join(f"{v:g}" for v in sphere)
        return "lights from a shiny sphere in the photos (none given: looking for one)"


def capture_inputs(items=(), lights_file=None, *, sphere=None, positions: bool = False) -> CaptureInputs:
    """The photos ``items`` (files, or folders of images, in name order) paired with their light directions.

    ``lights_file`` (``.lp``) gives a direction per photo it names (with ``positions``, a position); without ``items`` its photos are the
    ones it names. With neither ``lights_file`` nor ``sphere``, the one ``.lp`` file beside the photos is
    used if there is one (several: an :class:`InputError`, the user must choose); else the lights are to
    come from a shiny sphere in the photos (``lights`` None)."""
    from ..io import IMAGE_SUFFIXES

    photos: list[Path] = []
    for item in items:
        p = Path(item)
        photos += sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES) if p.is_dir() else [p]
    found_beside = False
    if lights_file is None and sphere is None and photos:
        lights_file = _lights_beside([Path(i) for i in items], photos)
        found_beside = lights_file is not None
    lights = None
    if lights_file is not None:
        lights_file = Path(lights_file)
        named, lp_lights = read_lp(lights_file, positions)
        if not photos:
            photos, lights = named, lp_lights
        else:
            by_name = {n.name: d for n, d in zip(named, lp_lights)}
            missing = [p.name for p in photos if p.name not in by_name]
            if missing:
                where = "found beside the photos" if found_beside else "given"
                raise InputError(f"the lights file {str(lights_file)!r} ({where}) gives no direction for {missing[0]!r}")
            lights = np.array([by_name[p.name] for p in photos])
    if not photos:
        raise InputError("no photos: give the photos (files or a folder) or a lights file that names them")
    return CaptureInputs(photos, lights, lights_file, found_beside)


def _lights_beside(given: list[Path], photos: list[Path]) -> Path | None:
    """The one ``.lp`` file in the folder the photos were given as, or that holds them all; None if there
    is none (an :class:`InputError` if there are several: which one is meant is the user's to say)."""
    folders = {g for g in given if g.is_dir()} or {p.parent for p in photos}
    if len(folders) != 1:
        return None
    folder = folders.pop()
    found = sorted(q for q in folder.iterdir() if q.suffix.lower() == ".lp" and q.is_file())
    if len(found) > 1:
        raise InputError(f"{len(found)} lights files beside the photos in {str(folder)!r} ({', '.join(q.name for q in found)}): "
                         "choose one with --lights")
    return found[0] if found else None
