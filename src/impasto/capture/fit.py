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
from ..heightfield import texel_centres
from ..validate import RANGES, check_choice, check_range
from .lights import capture_lights
from .photos import LUMA, colour_subsampled, linear_light, read_photo

#: Samples (images x pixels) fitted at a time.
TILE_VALUES = 24_000_000
#: The share of each pixel's samples left out as shadows (darkest) and as highlights (brightest) by the
#: first fit, before the residuals decide which samples fit.
DARK_SHARE, BRIGHT_SHARE = 0.25, 0.3
#: A sample fits where its residual is within this many robust standard deviations of the pixel's (the
#: median absolute residual, scaled, plus :data:`NOISE_FLOOR` and a share of the albedo).
OUTLIER_SIGMAS = 3.5
#: The noise floor of a sample (linear), and the share of a pixel's albedo added to its residuals' scale.
NOISE_FLOOR, ALBEDO_NOISE = 0.003, 0.01
#: Samples lit at less than this share of their pixel's albedo (n.l below it: grazing or in attached
#: shadow) are left out: there the Lambertian model is least true and the signal is the noise's size.
MIN_SHADING = 0.1
#: Fits: the first on the middle ranks, then reweighted by the residuals (Cauchy) this many times.
REFITS = 3
#: A pixel whose colour (its distance from grey, summed over the photos) is at least this share of its
#: luminance is fitted on that colour, which white highlights do not change (the dichromatic model);
#: greyer pixels are fitted on their luminance. (Photos whose colour is kept at full resolution.)
CHROMA_SHARE = 0.1
#: Photos whose colour is stored at half resolution (JPEG 4:2:0 and 4:2:2, as cameras write): the fit is on
#: luminance, at full resolution, and the colour only tells which samples carry a white highlight: one
#: whose colour, as a share of its luminance, is this much less than the pixel's diffuse share (the
#: :data:`DIFFUSE_QUANTILE` of its samples' shares) is left out.
HIGHLIGHT_DESATURATION = 0.3
DIFFUSE_QUANTILE = 0.9
#: Pixels whose diffuse colour share is below this are grey: colour cannot tell their highlights.
GREY_SHARE = 0.05
#: Photos' gains (exposure, a dimming light): each photo against a fit of the others, over a sample of
#: :data:`GAIN_PIXELS` pixels, at most this many times, until no gain moves by more than
#: :data:`GAIN_SETTLED` (:func:`_gains`).
GAIN_ROUNDS, GAIN_PIXELS, GAIN_SETTLED = 3, 20_000, 0.01
#: Gains within this of 1 are taken for equal exposures and left alone.
GAIN_TOLERANCE = 0.05
#: Gains are kept only if they lower the fit's median residual by this share, and with this many photos.
GAIN_BETTER, GAIN_PHOTOS = 0.05, 8
#: Heights: relief wider than this share of the painting's shorter side is taken for the canvas's shape and
#: left out (a screened Poisson solve): a painting is a flat canvas with paint on it, and the fit's small
#: systematic errors would otherwise integrate into a tilt or a bowl. ``keep_low_frequencies`` keeps it.
CANVAS_WAVELENGTH = 1.0
#: Linear values at and above this are saturated: a sample with a channel this bright is left out.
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
    ``height_scale * (height - midlevel)``), ``confidence`` (H, W) in [0, 1] (the samples the fit kept,
    as a share of the first fit's middle ranks, at most 1; 0 where the fit failed), ``lights`` (N, 3)
    and per-image ``residuals`` (the RMS misfit of the samples kept, linear), ``excluded`` (per image,
    the share of pixels whose sample was left out); ``sphere`` and ``lights_from`` say where the lights
    came from."""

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
    #: Whether the colour was used against highlights (:func:`capture`'s ``dichromatic``).
    dichromatic: bool = True
    #: How the normals were fitted: "colour" (coloured pixels on their distance from grey), "highlights by
    #: colour" (luminance, highlights told by colour: photos with half-resolution colour) or "luminance".
    fit: str = "colour"
    #: Per photo: its gain relative to the others' (median 1), taken out of its samples.
    gains: np.ndarray = field(default_factory=lambda: np.ones(0))
    #: Per photo: the share of pixels whose sample does not fit, below the fit or barely lit (shadows) and
    #: above it, clipped or marked by its colour (highlights); ``excluded`` counts every sample the fit left
    #: out, the middle ranks' trim included.
    shadowed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    highlighted: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: Whether the relief's low frequencies were kept (:func:`integrate_normals`).
    keep_low_frequencies: bool = False
    #: Near lights' positions (N, 3), painting units; None: far lights (``lights`` their directions).
    light_positions: np.ndarray | None = None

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


def _masked_quantile(values: np.ndarray, mask: np.ndarray, q: float) -> np.ndarray:
    """Per column of ``values`` (N, P), the ``q`` quantile (the lower one) of the entries where ``mask``; 0
    where there are none."""
    v = np.where(mask, values, np.float32(np.inf)).astype(np.float32)
    v.sort(axis=0)  # (for N of a few dozen, several times faster than np.partition on axis 0)
    count = mask.sum(axis=0)
    pick = np.floor(q * np.maximum(count - 1, 0)).astype(np.int64)
    return np.where(count > 0, np.take_along_axis(v, pick[None, :], axis=0)[0], np.float32(0.0))


def photometric_stereo(samples: np.ndarray, lights: np.ndarray, exclude: np.ndarray | None = None, *,
                       adaptive: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Robust Lambertian photometric stereo of ``samples`` (N, P) linear intensities under ``lights``
    (N, 3) unit, leaving out the samples ``exclude`` (N, P) marks (highlights told by their colour) and
    saturated ones.

    The first fit takes each pixel's samples between its darkest :data:`DARK_SHARE` and brightest
    :data:`BRIGHT_SHARE`. ``adaptive``: then the samples that fit (residual within :data:`OUTLIER_SIGMAS`
    robust standard deviations, lit at :data:`MIN_SHADING` or more) are fitted again, weighted by their
    residuals, :data:`REFITS` times: cast shadows fall below the fit and highlights above it, and drop
    out. Otherwise the middle ranks stay and are reweighted by their residuals once (what suits samples
    without highlights, such as a colour's distance from grey: there the residuals are mostly noise).
    Returns ``g`` (P, 3) = albedo x normal, ``keep`` (N, P) bool (the samples fitted), ``confidence``
    (P,) and the residuals (N, P) of all samples to the fit."""
    samples = np.asarray(samples, np.float32)
    lights32 = np.asarray(lights, np.float32)  # (N, 3), or (N, P, 3) per pixel (near lights)
    n, p = samples.shape
    valid = (samples < SATURATED) & (samples > 1e-4)
    if exclude is not None:
        valid &= ~exclude
    keep = (valid & (samples >= _masked_quantile(samples, valid, DARK_SHARE))
            & (samples <= _masked_quantile(samples, valid, 1.0 - BRIGHT_SHARE)))
    lx, ly, lz = lights32[..., 0], lights32[..., 1], lights32[..., 2]
    outer = np.stack([lx * lx, lx * ly, lx * lz, ly * ly, ly * lz, lz * lz], axis=-1)
    w = keep.astype(np.float32)
    for _ in range(REFITS + 1 if adaptive else 2):
        if lights32.ndim == 2:  # (P, 6), a matrix product instead of a per-pixel sum
            A = (w.T @ outer).astype(np.float64)
            b = ((w * samples).T @ lights32).astype(np.float64)
        else:
            A = np.einsum("kp,kpc->pc", w, outer).astype(np.float64)
            b = np.einsum("kp,kpi->pi", w * samples, lights32).astype(np.float64)
        g, det = _solve3(A, b)
        trace = A[:, 0] + A[:, 3] + A[:, 5]
        ok = (keep.sum(axis=0) >= 3) & (det > 1e-6 * np.maximum(trace, 1e-12) ** 3)
        g[~ok] = 0.0
        shade = _shade(lights32, g)
        resid = samples - np.maximum(shade, 0.0)
        albedo = np.linalg.norm(g, axis=1).astype(np.float32)
        if adaptive:
            scale = _residual_scale(resid, keep, albedo)
            keep = valid & (shade > MIN_SHADING * albedo) & (np.abs(resid) < OUTLIER_SIGMAS * scale)
        else:  # (Cauchy weights at 2.5 times the RMS residual)
            kept = np.where(keep, resid, np.float32(0.0))
            scale = 2.5 * np.sqrt(np.einsum("kp,kp->p", kept, kept) / np.maximum(keep.sum(axis=0), 1)) + np.float32(1e-6)
        w = keep / (1.0 + (resid / scale) ** 2)
    # confidence 1 where the fit kept as many samples as the first fit's middle ranks hold
    middle = max(3.0, (1.0 - DARK_SHARE - BRIGHT_SHARE) * n)
    confidence = np.where(ok, np.clip(keep.sum(axis=0) / middle, 0.0, 1.0), 0.0)
    return g, keep, confidence, resid


def _residual_scale(resid: np.ndarray, keep: np.ndarray, albedo: np.ndarray) -> np.ndarray:
    """Each pixel's robust standard deviation (P,) of its residuals (N, P) where ``keep``: the median
    absolute residual, scaled to a Gaussian's deviation, plus :data:`NOISE_FLOOR` and a share of the albedo."""
    return 1.4826 * _masked_quantile(np.abs(resid), keep, 0.5) + NOISE_FLOOR + ALBEDO_NOISE * albedo


def _shade(lights: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``l_k . g_p`` (N, P) for lights (N, 3), or (N, P, 3) per pixel, and ``g`` (P, 3)."""
    g32 = g.astype(np.float32)
    return lights @ g32.T if lights.ndim == 2 else np.einsum("kpi,pi->kp", lights, g32)


@dataclass
class Lighting:
    """The lights of a capture as the fit sees them: ``directions`` (N, 3) unit, towards the lights from the
    painting's centre, and for near lights their ``positions`` (N, 3) in painting units (the painting 1 unit
    tall, origin at its centre, x right, y up, z towards the camera), for an image ``size`` (W, H)."""

    directions: np.ndarray
    positions: np.ndarray | None
    size: tuple[int, int]

    def rows(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The lights of the pixels of image ``rows`` (all columns, row by row): (N, 3) far lights, or per
        pixel (N, P, 3) unit directions and (N, P) irradiance relative to the painting's centre (inverse
        square of the distance)."""
        if self.positions is None:
            return self.directions.astype(np.float32), None
        w, h = self.size
        x, y = texel_centres((h, w), rows=rows)
        points = np.stack([x, y, np.zeros_like(x)], axis=-1).reshape(-1, 3)
        towards = self.positions[:, None, :] - points[None, :, :]
        distance = np.linalg.norm(towards, axis=2)
        falloff = (np.linalg.norm(self.positions, axis=1)[:, None] / distance) ** 2
        return (towards / distance[..., None]).astype(np.float32), falloff.astype(np.float32)


def highlights_by_colour(luminance: np.ndarray, share: np.ndarray) -> np.ndarray:
    """(N, P) bool: the samples that carry a white highlight, told by their colour: ``share`` (N, P) is each
    sample's distance from grey over its luminance, which a white highlight lowers. A coloured pixel's
    diffuse share is the :data:`DIFFUSE_QUANTILE` of its well-lit samples' shares; a sample whose share is
    :data:`HIGHLIGHT_DESATURATION` below that carries a highlight. Grey pixels get none (colour cannot tell)."""
    lit = luminance > 0.1 * luminance.max(axis=0)
    diffuse = _masked_quantile(share, lit & (luminance < SATURATED), DIFFUSE_QUANTILE)
    return (diffuse > GREY_SHARE) & (share < (1.0 - HIGHLIGHT_DESATURATION) * diffuse)


#: The share of each pixel's ratios Y / (n.l) below its luminance albedo: shadows lower some ratios,
#: highlights raise others (dichromatic albedo).
ALBEDO_SHARE = 0.3


def _luminance_albedo(lum: np.ndarray, clipped: np.ndarray, normals: np.ndarray, lighting: Lighting, gains: np.ndarray,
                      rows: int) -> np.ndarray:
    """Each pixel's luminance albedo (H, W): the :data:`ALBEDO_SHARE` quantile of its samples' ``Y / (n.l)``
    (``lum`` (N, H, W) uint16) among those lit at more than 0.2 and not saturated, in tiles of ``rows``."""
    n_img, h, w = lum.shape
    out = np.zeros((h, w), np.float32)
    for r0 in range(0, h, rows):
        r1 = min(h, r0 + rows)
        y = lum[:, r0:r1].reshape(n_img, -1)
        lights, falloff = lighting.rows(np.arange(r0, r1))
        shade = _shade(lights, normals[r0:r1].reshape(-1, 3))  # (N, P)
        ok = shade > 0.2
        ok &= ~clipped[:, r0:r1].reshape(n_img, -1)
        if falloff is not None:
            shade *= falloff
        ratio = y.astype(np.float32)
        ratio *= (1.0 / (65535.0 * gains)).astype(np.float32)[:, None]
        ratio /= np.maximum(shade, np.float32(0.2), out=shade)
        out[r0:r1] = _masked_quantile(ratio, ok, ALBEDO_SHARE).reshape(r1 - r0, w)
    return out


def integrate_normals(normals: np.ndarray, confidence: np.ndarray | None = None, *,
                      keep_low_frequencies: bool = False) -> np.ndarray:
    """Heights z (H, W), object units (the image 1 unit tall), whose slopes best match the normals'
    ``dz/dx = -nx / nz``, ``dz/dy = -ny / nz`` in least squares: Frankot-Chellappa on the mirrored (even)
    extension of the slope field, which is the Poisson solve with Neumann boundaries. Rows run down
    the image and y up, so ``dz/drow = -dz/dy``. Pixels whose normal is further than
    :data:`MAX_SLOPE_ANGLE` from the camera, or whose ``confidence`` is 0, pull no slope in. The mean
    height is 0.

    A painting is a flat canvas: relief wider than :data:`CANVAS_WAVELENGTH` of the shorter side is left
    out, by the screened Poisson solve ``min |grad z - g|^2 + lambda z^2`` with ``lambda = (2 pi /
    wavelength)^2`` (in pixels), so that the fit's small systematic errors do not come back as a tilt or a
    bowl. ``keep_low_frequencies`` keeps every wavelength (a curved object)."""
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
    screen = 0.0 if keep_low_frequencies else (2 * np.pi / (CANVAS_WAVELENGTH * min(h, w))) ** 2
    denom = np.abs(du) ** 2 + np.abs(dv) ** 2 + screen
    denom[0, 0] = 1.0
    Z = (np.conj(du) * np.fft.rfft2(ex) + np.conj(dv) * np.fft.rfft2(er)) / denom
    Z[0, 0] = 0.0
    z = np.fft.irfft2(Z, s=(H, W))[:h, :w]
    return (z - z.mean()).astype(np.float64)


def without_bowl(z: np.ndarray) -> np.ndarray:
    """Heights ``z`` (H, W) less their least-squares quadric surface (a tilt and a bowl): near lights light
    each part of a painting from other angles, so the fit's small systematic errors (a paint not quite
    Lambertian) change across it and integrate into a bowl wider than the screened solve removes."""
    h, w = z.shape
    y, x = np.mgrid[0:h, 0:w]
    x, y = (x - 0.5 * w) / h, (y - 0.5 * h) / h
    a = np.stack([np.ones(z.size), x.ravel(), y.ravel(), (x * x).ravel(), (x * y).ravel(), (y * y).ravel()], axis=1)
    coef, *_ = np.linalg.lstsq(a, z.ravel(), rcond=None)
    return z - (a @ coef).reshape(h, w)


def capture(images, lights=None, *, sphere=None, dichromatic=True, names=None, progress=None,
            colour_resolution: str = "auto", keep_low_frequencies: bool = False, light_positions=None,
            light_distance: float | None = None) -> Capture:
    """Photometric stereo of ``images`` (paths or arrays, one camera, one size) under ``lights`` ((N, 3)
    towards the lights) or, with ``sphere`` = (x, y, r), the lights its highlight shows; with neither,
    the lights of a shiny sphere :func:`find_sphere` finds in the photos (an :class:`InputError` if none).

    ``dichromatic``: use the colour against white highlights (highlights on dielectric paint and varnish
    have the light's colour: the photos must be white-balanced). Where the photos keep their colour at
    full resolution (PNG, TIFF, camera-converted images), each coloured pixel is fitted on its colour's
    distance from grey, which a white highlight does not change, and grey pixels on their luminance.
    Where they keep it at half resolution (``colour_resolution="half"``; ``"auto"``: JPEGs written with
    4:2:0 or 4:2:2 chroma, as cameras write them), every pixel is fitted on its luminance, at full
    resolution, and the colour tells which of its samples carry a highlight (:func:`highlights_by_colour`).
    False fits every pixel on its luminance alone.

    Each photo's gain (exposure, a light that dims) is estimated and taken out (:attr:`Capture.gains`).
    ``keep_low_frequencies``: see :func:`integrate_normals` (default: a flat canvas).

    Near lights (a hand-held lamp, a dome) light each pixel from its own direction and more brightly
    nearer: ``light_positions`` (N, 3) in painting units (the painting 1 unit tall, origin at its centre,
    x right, y up, z towards the camera) instead of ``lights``, or ``light_distance`` D: the lights
    (given or from a sphere) are D painting heights from the centre along their directions. Each
    pixel is then fitted with its own directions and the inverse-square falloff taken out, and (a flat
    canvas) the heights' best quadric is taken out too (:func:`without_bowl`).

    The passes: the photos decoded (:func:`_decode`), the lights (:func:`~impasto.capture.lights.capture_lights`),
    the gains (:func:`_gains`), the normals fitted (:func:`_fit_normals`), the albedo with the normals fixed
    (:func:`_fit_albedo`), and the heights integrated from the normals (:func:`integrate_normals`)."""
    check_choice("colour_resolution", colour_resolution, COLOUR_RESOLUTIONS)
    positions = _given_positions(light_positions, lights, light_distance)  # (before the photos are read)
    paths = [Path(i) for i in images] if all(isinstance(i, (str, os.PathLike)) for i in images) else None
    if len(images) < 3:
        raise InputError(f"photometric stereo needs at least 3 photos under different lights; got {len(images)}")
    names = names or ([p.name for p in paths] if paths else [f"image {k + 1}" for k in range(len(images))])
    if colour_resolution == "auto":
        half = paths is not None and any(colour_subsampled(q) for q in paths)
    else:
        half = colour_resolution == "half"
    mode = "luminance" if not dichromatic else "highlights by colour" if half else "colour"
    lum, chroma, clipped, kept_photos = _decode(images, paths, names, mode, progress)
    towards = None if positions is None else positions / np.linalg.norm(positions, axis=1, keepdims=True)
    L, sphere, lights_from, warnings = capture_lights(lum, lights if towards is None else towards, sphere, names)
    if positions is None and light_distance is not None:
        positions = float(light_distance) * L
    lighting = Lighting(L, positions, (lum.shape[2], lum.shape[1]))
    gains = _gains(lum, chroma, clipped, lighting, mode)
    fitted = _fit_normals(lum, chroma, clipped, lighting, gains, mode, progress)
    albedo = _fit_albedo(images, paths, kept_photos, lum, clipped, fitted.normals, lighting, gains, mode != "luminance", progress)
    z = integrate_normals(fitted.normals, fitted.confidence, keep_low_frequencies=keep_low_frequencies)
    if positions is not None and not keep_low_frequencies:
        z = without_bowl(z)
    zmin, zmax = float(z.min()), float(z.max())
    scale = max(zmax - zmin, 0.0)
    height = ((z - zmin) / scale if scale > 0 else np.zeros_like(z)).astype(np.float32)
    midlevel = -zmin / scale if scale > 0 else 0.0  # z = scale (height - midlevel): the mean surface at 0
    h, w = fitted.normals.shape[:2]
    pixels = float(h * w)
    return Capture(albedo=np.clip(albedo, 0, 1).astype(np.float32), normals=fitted.normals, height=height, height_scale=scale,
                   midlevel=float(midlevel), confidence=fitted.confidence, lights=L,
                   residuals=np.sqrt(fitted.squared / np.maximum(fitted.kept, 1)), excluded=1.0 - fitted.kept / pixels,
                   names=list(names), sphere=None if sphere is None else tuple(float(v) for v in sphere),
                   lights_from=lights_from, colour_fitted=fitted.colour_pixels / pixels, warnings=warnings,
                   dichromatic=bool(dichromatic), gains=gains, shadowed=fitted.below / pixels,
                   highlighted=fitted.above / pixels, fit=mode, keep_low_frequencies=bool(keep_low_frequencies),
                   light_positions=positions)


def _given_positions(light_positions, lights, light_distance) -> np.ndarray | None:
    """The near lights' positions given (checked), or None."""
    if light_positions is not None and (lights is not None or light_distance is not None):
        raise InputError("give the lights as directions (with light_distance for near lights) or as light_positions, not both")
    if light_distance is not None:
        check_range("light_distance", light_distance)
    if light_positions is None:
        return None
    P = np.asarray(light_positions, np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or not np.isfinite(P).all():
        raise InputError(f"light positions must be one finite x,y,z per photo; got an array of shape {P.shape}")
    far = np.linalg.norm(P, axis=1)
    if far.min() < MIN_LIGHT_DISTANCE:
        k = int(np.argmin(far))
        raise InputError(f"light position {k + 1} ({', '.join(f'{v:g}' for v in P[k])}) is {far[k]:.3g} painting heights from "
                         f"the painting's centre; a light must be at least {MIN_LIGHT_DISTANCE:g} away (positions are in "
                         "painting units: the painting 1 unit tall)")
    return P


#: The nearest a light may be to the painting's centre, in painting heights.
MIN_LIGHT_DISTANCE = RANGES["light_distance"]["minimum"]


#: How :func:`capture` learns where the photos' colour is stored at half resolution.
COLOUR_RESOLUTIONS = ("auto", "full", "half")


def _decode(images, paths, names, mode: str, progress):
    """Each photo decoded once into 16-bit linear luminance and, for ``mode`` "colour", its distance from
    grey, for "highlights by colour" that distance over the luminance, both blurred over 3x3 pixels (the
    colour's half resolution) (memory: N x H x W x 5 bytes): ``(lum, chroma or None, clipped, kept_photos)``
    (``clipped``: the samples with a channel at :data:`SATURATED` or above), the
    decoded photos kept for the albedo pass while they are small (else read again there)."""
    kept_photos: list = []
    kept_bytes = 0
    shape = None
    lum: np.ndarray | None = None  # (N, H, W), made at the first photo
    chroma: np.ndarray | None = None
    clipped: np.ndarray | None = None
    for k, item in enumerate(images):
        arr = read_photo(item) if paths else np.asarray(item)
        kept_bytes += arr.nbytes
        if paths and kept_bytes <= KEEP_DECODED:
            kept_photos.append(arr)
        if shape is None:
            shape = arr.shape[:2]
            lum = np.empty((len(images),) + shape, np.uint16)
            clipped = np.empty(lum.shape, bool)
            chroma = np.empty_like(lum) if mode != "luminance" else None
        elif arr.shape[:2] != shape:
            raise InputError(f"photos must all be the size of the first ({shape[1]}x{shape[0]}); {names[k]} is "
                             f"{arr.shape[1]}x{arr.shape[0]}")
        assert lum is not None and clipped is not None
        lin = linear_light(arr)
        clipped[k] = lin.max(axis=2) >= SATURATED
        y = lin @ LUMA
        if float(y.max()) <= 0.0:
            raise InputError(f"photo {names[k]} is all black: it shows no light")
        lum[k] = np.clip(np.rint(y * 65535), 0, 65535).astype(np.uint16)
        if chroma is not None:  # the distance from grey: |c - mean(c)|^2 = |c|^2 - (sum c)^2 / 3
            total = lin.sum(axis=2)
            away = np.sqrt(np.clip(np.einsum("hwc,hwc->hw", lin, lin) - total * total * np.float32(1 / 3), 0, 1))
            if mode == "colour":
                chroma[k] = np.rint(away * 65535).astype(np.uint16)
            else:
                share = _blur3(away) / np.maximum(_blur3(y), np.float32(1e-6))
                chroma[k] = np.rint(np.clip(share, 0, SHARE_RANGE) * (65535 / SHARE_RANGE)).astype(np.uint16)
        if progress:
            progress("read", k + 1, len(images))
    assert clipped is not None
    return lum, chroma, clipped, kept_photos


#: The largest colour share (distance from grey over luminance) the decoder keeps: a saturated blue's is about 11.
SHARE_RANGE = 16.0


def _blur3(a: np.ndarray) -> np.ndarray:
    """``a`` (H, W) blurred by [1 2 1] / 4 along both axes, edges repeated."""
    p = np.pad(a.astype(np.float32), 1, mode="edge")
    p = (p[:-2] + 2 * p[1:-1] + p[2:]) * np.float32(0.25)
    return (p[:, :-2] + 2 * p[:, 1:-1] + p[:, 2:]) * np.float32(0.25)


def _tile_samples(lum, chroma, clipped, gains, r0: int, r1: int, mode: str, falloff=None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``r0:r1`` of the photos as (N, P) float32 samples, the gains and near lights' ``falloff`` (N, P)
    taken out: what is fitted (the luminance, or for "colour" the distance from grey), the luminance, and
    the samples a highlight marks."""
    n_img = lum.shape[0]
    inverse = (1.0 / (65535.0 * gains)).astype(np.float32)[:, None]
    if falloff is not None:
        inverse = inverse / falloff
    y = lum[:, r0:r1].reshape(n_img, -1) * inverse
    saturated = clipped[:, r0:r1].reshape(n_img, -1)
    if mode == "highlights by colour":
        share = chroma[:, r0:r1].reshape(n_img, -1) * np.float32(SHARE_RANGE / 65535)
        return y, y, highlights_by_colour(y, share) | saturated
    if mode == "colour":
        return chroma[:, r0:r1].reshape(n_img, -1) * inverse, y, saturated
    return y, y, saturated


def _gains(lum, chroma, clipped, lighting: Lighting, mode: str) -> np.ndarray:
    """Each photo's gain relative to the others' (median 1): each photo judged by a fit to the others alone
    (so that its own samples do not pull the prediction towards them), over a sample of pixels, those the
    model fits best: the median ratio of its samples to that prediction, refitted until the gains settle.
    Gains are kept only where they fit the photos better: the median residual of a fit of them all, as a
    share of the albedo, :data:`GAIN_BETTER` lower with the gains than without. Fewer than
    :data:`GAIN_PHOTOS` photos leave too few samples to tell a gain from a normal: all 1."""
    n_img, h, w = lum.shape
    gains = np.ones(n_img)
    if n_img < GAIN_PHOTOS:
        return gains
    rows = np.linspace(0, h - 1, min(h, max(1, GAIN_PIXELS // max(1, w)))).astype(np.int64)
    sub_lum = lum[:, rows]
    sub_chroma = chroma[:, rows] if chroma is not None else None
    sub_clipped = clipped[:, rows]
    L, falloff = lighting.rows(rows)
    for _ in range(GAIN_ROUNDS):
        before = gains
        fitted, y, exclude = _tile_samples(sub_lum, sub_chroma, sub_clipped, gains, 0, len(rows), mode, falloff)
        step = np.ones(n_img)
        for k in range(n_img):
            others = exclude.copy()
            others[k] = True
            # (every sample that fits counts: a brighter photo's samples rank among each pixel's brightest)
            signal, g, keep, _, resid, _ = _fit_tile(fitted, y, others, L, mode, adaptive=True)
            albedo = np.linalg.norm(g, axis=1)
            pred = np.maximum(_shade(L[k:k + 1], g)[0], 0.0)
            # the pixels the Lambertian model fits (not a shiny sphere, nor a panel the same in every photo):
            # relative residuals within the median's
            kept = np.where(keep, resid, 0.0)
            misfit = np.sqrt(np.einsum("kp,kp->p", kept, kept) / np.maximum(keep.sum(axis=0), 1)) / np.maximum(albedo, 1e-9)
            fits = albedo > 0
            if fits.any():
                fits &= misfit <= np.median(misfit[fits])
            good = fits & ~exclude[k] & (pred > 0.2 * albedo)
            if good.any():
                step[k] = _central_ratio(signal[k, good] / pred[good])
        gains = gains * step
        gains /= np.median(gains)
        # a fit's model error alone (a diffuse that is not quite Lambertian) gives gains a few percent off:
        # only photos clearly brighter or darker than the rest are corrected, and in every round, since the
        # others' small errors would move the next round's estimate of a photo whose light no other shares
        gains = np.where(np.abs(gains - 1.0) > GAIN_TOLERANCE, gains, 1.0)
        if np.allclose(gains, before, rtol=GAIN_SETTLED, atol=0.0):
            break
    if np.all(gains == 1.0):
        return gains

    def median_misfit(trial):
        fitted, y, exclude = _tile_samples(sub_lum, sub_chroma, sub_clipped, trial, 0, len(rows), mode, falloff)
        signal, g, keep, _, resid, _ = _fit_tile(fitted, y, exclude, L, mode, adaptive=True)
        albedo = np.linalg.norm(g, axis=1)
        counted = ~exclude & (albedo > 0)[None, :] & (_shade(L, g) > MIN_SHADING * albedo[None, :])
        return float(np.median((np.abs(resid) / np.maximum(albedo, 1e-9)[None, :])[counted])) if counted.any() else 0.0

    return gains if median_misfit(gains) <= (1.0 - GAIN_BETTER) * median_misfit(np.ones(n_img)) else np.ones(n_img)


def _central_ratio(ratios: np.ndarray) -> float:
    """The middle of the main cluster of ``ratios``: the median, then the median of those within 25 % of it,
    three times (cast shadows pull a low light's ratios down, whatever the photo's gain)."""
    middle = float(np.median(ratios))
    for _ in range(3):
        near = ratios[np.abs(ratios - middle) <= 0.25 * middle]
        if near.size == 0:
            break
        middle = float(np.median(near))
    return middle


def _fit_tile(fitted, y, exclude, L, mode: str, adaptive: bool = False):
    """:func:`photometric_stereo` of a tile's samples (:func:`_tile_samples`): for "colour", coloured pixels
    on their distance from grey (its middle ranks, unless ``adaptive``) and grey ones on their luminance.
    Returns ``(signal, g, keep, confidence, residuals, coloured pixels)``, ``signal`` (N, P) what each
    pixel was fitted on."""
    if mode != "colour":
        return (fitted, *photometric_stereo(fitted, L, exclude), 0)
    grey = fitted.sum(axis=0) < CHROMA_SHARE * y.sum(axis=0)
    g, keep, conf, resid = photometric_stereo(fitted, L, exclude, adaptive=adaptive)
    signal = fitted
    if grey.any():
        part = photometric_stereo(y[:, grey], L if L.ndim == 2 else L[:, grey], exclude[:, grey])
        g[grey], keep[:, grey], conf[grey], resid[:, grey] = part
        signal = np.where(grey[None, :], y, fitted)
    return signal, g, keep, conf, resid, int((~grey).sum())


@dataclass
class _Fitted:
    normals: np.ndarray
    confidence: np.ndarray
    squared: np.ndarray  # per photo: the squared residuals of the samples kept, summed
    kept: np.ndarray  # per photo: samples kept
    below: np.ndarray  # per photo: samples left out below the fit (shadows)
    above: np.ndarray  # per photo: samples left out above it (highlights, saturation)
    colour_pixels: int


def _fit_normals(lum, chroma, clipped, lighting: Lighting, gains, mode: str, progress) -> _Fitted:
    """Unit normals and confidence per pixel, in tiles of rows: for ``mode`` "colour", coloured pixels on
    their distance from grey (``chroma``, free of white highlights) and grey ones on their luminance; else
    every pixel on its luminance, leaving out the samples a highlight marks."""
    n_img, h, w = lum.shape
    normals = np.zeros((h, w, 3), np.float32)
    confidence = np.zeros((h, w), np.float32)
    out = _Fitted(normals, confidence, np.zeros(n_img), np.zeros(n_img), np.zeros(n_img), np.zeros(n_img), 0)
    rows = _tile_rows(n_img, w, lighting)
    for r0 in range(0, h, rows):
        r1 = min(h, r0 + rows)
        L, falloff = lighting.rows(np.arange(r0, r1))
        fitted, y, exclude = _tile_samples(lum, chroma, clipped, gains, r0, r1, mode, falloff)
        signal, g, keep, conf, resid, coloured = _fit_tile(fitted, y, exclude, L, mode)
        out.colour_pixels += coloured
        length = np.linalg.norm(g, axis=1)
        nrm = np.where(length[:, None] > 1e-9, g / np.maximum(length, 1e-12)[:, None], [0.0, 0.0, 1.0])
        nrm[nrm[:, 2] < 0] *= -1  # facing the camera
        normals[r0:r1] = nrm.reshape(r1 - r0, w, 3)
        confidence[r0:r1] = conf.reshape(r1 - r0, w)
        out.squared += (np.where(keep, resid, 0.0) ** 2).sum(axis=1)
        out.kept += keep.sum(axis=1)
        # the samples that do not fit: above the fit by more than OUTLIER_SIGMAS deviations (a highlight),
        # saturated or marked by their colour; below it by as much, or barely lit (a shadow)
        albedo = np.linalg.norm(g, axis=1).astype(np.float32)
        lit = _shade(L, g) >= MIN_SHADING * albedo[None, :]
        scale = _residual_scale(resid, keep, albedo)
        fitted_pixel = (conf > 0)[None, :]
        out.above += (fitted_pixel & (exclude | (lit & (resid > OUTLIER_SIGMAS * scale)))).sum(axis=1)
        out.below += (fitted_pixel & ~exclude & (~lit | (resid < -OUTLIER_SIGMAS * scale))).sum(axis=1)
        if progress:
            progress("fit", r1, h)
    return out


def _tile_rows(n_img: int, w: int, lighting: Lighting | None = None) -> int:
    """Rows of the photos a tile of the fit takes (:data:`TILE_VALUES` samples at most; a quarter of that
    for near lights, whose directions are per sample)."""
    values = TILE_VALUES // (4 if lighting is not None and lighting.positions is not None else 1)
    return max(1, values // max(1, n_img * w))


def _fit_albedo(images, paths, kept_photos, lum, clipped, normals, lighting: Lighting, gains, dichromatic: bool, progress):
    """The colour albedo per channel, the normals fixed: rho_c = sum(w I_c (n.l)) / sum(w (n.l)^2); with
    ``dichromatic``, only the colour's difference from luminance so (white highlights cancel in it) and
    the luminance albedo from the ratios Y / (n.l), of which highlights raise some and shadows lower some."""
    n_img, h, w = lum.shape
    rho_y = _luminance_albedo(lum, clipped, normals, lighting, gains, _tile_rows(n_img, w, lighting)) if dichromatic else None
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
        c = linear_light(arr) * np.float32(1.0 / gains[k])
        near = np.float32(1.0)  # the near light's falloff at each pixel, taken out
        if lighting.positions is None:
            shade = np.clip(normals @ lighting.directions[k].astype(np.float32), 0, None)
        else:  # this photo's light from every pixel
            one = Lighting(lighting.directions[k:k + 1], lighting.positions[k:k + 1], lighting.size)
            towards, falloff = one.rows(np.arange(h))
            assert falloff is not None
            shade = np.clip(np.einsum("pi,pi->p", towards[0], normals.reshape(-1, 3)), 0, None).reshape(h, w)
            near = falloff[0].reshape(h, w, 1)
        c /= near
        if rho_y is None:
            shade *= ~clipped[k] & (lum[k] <= upper) & (shade > 0.2)
        else:
            shade *= ~clipped[k] & (shade > 0.2)
            c -= (lum[k] * np.float32(1 / (65535 * gains[k])))[..., None] / near
        num += c * shade[..., None]
        den += shade * shade
        if progress:
            progress("albedo", k + 1, n_img)
    albedo = np.where(den[..., None] > 1e-9, num / np.maximum(den, 1e-12)[..., None], 0.0)
    if rho_y is not None:
        albedo += rho_y[..., None]
    return albedo


def fit_method(fit: str, keep_low_frequencies: bool = False) -> str:
    """How the capture was fitted (``fit``: :attr:`Capture.fit`), for ``params.json``: from the constants it
    was fitted with."""
    on = {"colour": ", coloured pixels on their distance from grey (dichromatic: free of white highlights)",
          "highlights by colour": f" on luminance, samples whose colour share is {HIGHLIGHT_DESATURATION:.0%} below the "
                                  "pixel's diffuse one left out as highlights (colour at half resolution)",
          "luminance": " on luminance"}[fit]
    return (f"robust Lambertian photometric stereo{on} (first on the middle ranks, darkest {DARK_SHARE:.0%} and brightest "
            f"{BRIGHT_SHARE:.0%} left out, then {REFITS} times on the samples within {OUTLIER_SIGMAS:g} robust deviations, "
            f"reweighted), each photo's gain taken out, "
            + ("Frankot-Chellappa" if keep_low_frequencies else
               f"screened Poisson (relief wider than {CANVAS_WAVELENGTH:g} of the shorter side left out)")
            + f" integration with mirrored boundaries (normals over {MAX_SLOPE_ANGLE:g} degrees from the camera left out)")
