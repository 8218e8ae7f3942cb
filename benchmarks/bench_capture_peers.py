"""Photometric stereo against its classic peers on photos with known normals: plain least squares, robust
PCA (Wu et al., ACCV 2010) and impasto's capture, from 16-bit PNGs and from JPEGs as cameras save them.

    python benchmarks/bench_capture_peers.py [--lights 50] [--size 256] [--roughness 0.3]

The photos are not impasto's: a glossy, coloured object (a sphere with bumps, on black) is rendered here in
NumPy with a physically based BSDF (Lambertian diffuse plus a GGX specular lobe with Schlick's Fresnel,
F0 = 0.04, as varnish and oil paint have), under ``--lights`` directional lights spread over the upper
hemisphere up to 45 degrees from the camera (as the DiLiGenT benchmark's dome), with attached shadows and
a little noise, exposed for the diffuse light so that highlights clip; each photo is kept as 16-bit linear
(written as sRGB PNG) and as a JPEG of quality 90 with 4:2:0 chroma. Mean angular error over the object.
"""

from __future__ import annotations

import argparse
import io
import time

import numpy as np


def render(size: int, n_lights: int, roughness: float, seed: int = 0):
    """(photos (N, H, W, 3) linear float, lights (N, 3), normals (H, W, 3), mask (H, W))."""
    rng = np.random.default_rng(seed)
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size * 2 - 1
    y = -y
    r2 = x * x + y * y
    mask = r2 < 0.8 ** 2  # (the rim, seen edge-on, is left out)
    # a sphere of radius 0.9 with bumps on it: z(x, y) and its normals from the gradient
    z0 = np.sqrt(np.clip(0.81 - r2, 1e-9, None))
    bumps = 0.03 * np.sin(9 * x) * np.cos(7 * y) + 0.02 * np.sin(17 * (x + y))
    z = z0 + bumps
    dzdx = np.gradient(z, axis=1) * size / 2
    dzdy = -np.gradient(z, axis=0) * size / 2
    n = np.stack([-dzdx, -dzdy, np.ones_like(z)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    hue = np.arctan2(y, x)
    albedo = np.stack([0.45 + 0.25 * np.cos(hue), 0.4 + 0.25 * np.cos(hue - 2.1), 0.35 + 0.25 * np.cos(hue + 2.1)], -1)
    # lights: up to 65 degrees from the camera, spread by a Fibonacci spiral
    k = np.arange(n_lights) + 0.5
    cos_t = 1 - (1 - np.cos(np.radians(45))) * k / n_lights
    phi = k * np.pi * (3 - np.sqrt(5))
    sin_t = np.sqrt(1 - cos_t ** 2)
    lights = np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], 1)
    alpha = roughness ** 2
    v = np.array([0.0, 0.0, 1.0])
    photos = []
    for L in lights:
        nl = np.clip(n @ L, 0, None)
        h = (L + v) / np.linalg.norm(L + v)
        nh = np.clip(n @ h, 0, 1)
        d = alpha ** 2 / (np.pi * ((nh * nh) * (alpha ** 2 - 1) + 1) ** 2)
        fresnel = 0.04 + 0.96 * (1 - float(L @ h)) ** 5
        k_g = alpha / 2
        g = (nl / (nl * (1 - k_g) + k_g)) * (n[..., 2] / (n[..., 2] * (1 - k_g) + k_g))
        spec = d * fresnel * g / (4 * np.maximum(n[..., 2], 1e-3))  # times n.l below: radiance
        radiance = (albedo / np.pi * (1 - fresnel) + spec[..., None]) * nl[..., None] * np.pi  # exposure: white diffuse = 1
        radiance = radiance * 0.8 + rng.normal(0, 0.003, radiance.shape)
        photos.append(np.where(mask[..., None], np.clip(radiance, 0, 1), 0.0))
    return np.array(photos), lights, n, mask


def as_png16(photos):
    from impasto.color import linear_to_srgb

    return [np.rint(linear_to_srgb(p) * 65535).astype(np.uint16) for p in photos]


def as_jpeg(photos):
    from PIL import Image

    from impasto.color import linear_to_srgb

    out = []
    for p in photos:
        buf = io.BytesIO()
        Image.fromarray(np.rint(linear_to_srgb(p) * 255).astype(np.uint8)).save(buf, "JPEG", quality=90, subsampling=2)
        buf.seek(0)
        out.append(np.asarray(Image.open(buf).convert("RGB")))
    return out


def _luminance(photos):
    from impasto.capture import linear_luminance

    return np.stack([linear_luminance(p) for p in photos])


def least_squares(Y, lights):
    """Plain least squares over every sample: ``Y`` (N, P)."""
    g, *_ = np.linalg.lstsq(lights, Y, rcond=None)
    return g.T


def robust_pca(Y, lights, iterations: int = 200):
    """Wu et al. 2010: the observations as a rank-3 matrix plus sparse errors (shadows, highlights), split by
    robust PCA (inexact augmented Lagrange multipliers, Lin et al. 2010), then least squares on the low-rank
    part."""
    D = Y.astype(np.float64)
    m, n = D.shape
    lam = 1.0 / np.sqrt(max(m, n))
    norm2 = np.linalg.norm(D, 2)
    mu, rho = 1.25 / norm2, 1.5
    Yl = D / max(norm2, np.abs(D).max() / lam)
    A, E = np.zeros_like(D), np.zeros_like(D)
    for _ in range(iterations):
        u, s, vt = np.linalg.svd(D - E + Yl / mu, full_matrices=False)
        s = np.maximum(s - 1 / mu, 0)
        A = (u * s) @ vt
        T = D - A + Yl / mu
        E = np.sign(T) * np.maximum(np.abs(T) - lam / mu, 0)
        Z = D - A - E
        Yl += mu * Z
        mu = min(mu * rho, 1e7)
        if np.linalg.norm(Z) / np.linalg.norm(D) < 1e-7:
            break
    return least_squares(A, lights)


def _angle(g, normals, mask):
    n = g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-12)
    return float(np.degrees(np.arccos(np.clip((n * normals).sum(-1), -1, 1)))[mask].mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lights", type=int, default=50)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--roughness", type=float, default=0.3)
    args = ap.parse_args()

    from impasto.capture import capture

    photos, lights, normals, mask = render(args.size, args.lights, args.roughness)
    clipped = float((photos.max(axis=3) >= 1.0)[:, mask].mean())
    print(f"{args.lights} lights, {args.size}x{args.size}, GGX roughness {args.roughness:g}, F0 0.04; {clipped:.2%} of the "
          "object's samples clipped")
    print()
    print("| photos | least squares | robust PCA | impasto capture | capture seconds |")
    print("|:---|---:|---:|---:|---:|")
    for name, saved, resolution in (("16-bit PNG", as_png16(photos), "full"), ("JPEG q90 4:2:0", as_jpeg(photos), "half")):
        Y = _luminance(saved).reshape(len(saved), -1)
        m = mask.ravel()
        ls = np.zeros((m.size, 3))
        ls[m] = least_squares(Y[:, m], lights)
        rp = np.zeros((m.size, 3))
        rp[m] = robust_pca(Y[:, m], lights)
        t = time.perf_counter()
        c = capture(saved, lights, colour_resolution=resolution)
        seconds = time.perf_counter() - t
        shape = normals.shape
        print(f"| {name} | {_angle(ls.reshape(shape), normals, mask):.2f} deg | {_angle(rp.reshape(shape), normals, mask):.2f} deg | "
              f"{_angle(c.normals, normals, mask):.2f} deg | {seconds:.2f} |")


if __name__ == "__main__":
    main()
