"""The capture's fit: normals and albedo per pixel from the photos (photometric stereo) and heights from
the normals, in tiles of rows; :func:`capture` runs the passes."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..color import linear_to_srgb
from ..errors import InputError
from .lights import capture_lights
from .photos import LUMA, linear_light, read_photo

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

    The passes: the photos decoded (:func:`_decode`), the lights (:func:`~impasto.capture.lights.capture_lights`), the normals
    fitted (:func:`_fit_normals`), the albedo with the normals fixed (:func:`_fit_albedo`), and the
    heights integrated from the normals (:func:`integrate_normals`)."""
    paths = [Path(i) for i in images] if all(isinstance(i, (str, os.PathLike)) for i in images) else None
    if len(images) < 3:
        raise InputError(f"photometric stereo needs at least 3 photos under different lights; got {len(images)}")
    names = names or ([p.name for p in paths] if paths else [f"image {k + 1}" for k in range(len(images))])
    lum, chroma, kept_photos = _decode(images, paths, names, dichromatic, progress)
    L, sphere, lights_from, warnings = capture_lights(lum, lights, sphere, names)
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
    lum: np.ndarray | None = None  # (N, H, W), made at the first photo
    chroma: np.ndarray | None = None
    for k, item in enumerate(images):
        arr = read_photo(item) if paths else np.asarray(item)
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
        assert lum is not None
        lin = linear_light(arr)
        y = lin @ LUMA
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
            arr = kept_photos[k] if k < len(kept_photos) else read_photo(item)
        c = linear_light(arr)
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


def fit_method(dichromatic: bool) -> str:
    """How the capture was fitted, for ``params.json``: from the constants it was fitted with."""
    return (f"robust Lambertian photometric stereo (darkest {DARK_SHARE:.0%} and brightest {BRIGHT_SHARE:.0%} of each "
            "pixel's samples and saturated ones left out, once reweighted)"
            + (", coloured pixels on their distance from grey (dichromatic: free of white highlights)" if dichromatic else "")
            + f", Frankot-Chellappa integration with mirrored boundaries (normals over {MAX_SLOPE_ANGLE:g} degrees from "
              "the camera left out)")
