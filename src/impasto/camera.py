"""Camera matrices in NumPy (no OpenGL): framing a flat painting or mesh for a preset view.

Matrices are float64 ``(4, 4)`` acting on column vectors (``clip = proj @ view @ [x, y, z, 1]``);
upload their transpose to OpenGL, which reads column-major.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scene import Camera, CameraPose, direction_from_angles

__all__ = ["View", "frame_camera", "look_at", "orthographic", "perspective"]

#: Fraction of the viewport the framed painting fills in the perspective presets.
PERSPECTIVE_FILL = 0.92


@dataclass(frozen=True)
class View:
    """What a camera shows at one output size: matrices, eye, the direction it looks along, and the
    scale of the image at the point it is centred on.

    ``target`` is the point of the framed box's centre plane that the image is centred on (panned with
    the view); ``units_per_px`` is how many object units one output pixel spans at ``target``'s depth,
    so a drag of N pixels pans the view by ``N * units_per_px`` and moves what lies there by N pixels.
    ``framed_distance`` is the eye distance the preset frames at (perspective; None for orthographic).
    """

    view: np.ndarray
    proj: np.ndarray
    eye: np.ndarray  # (3,) eye position in object space (for an orthographic camera: far along -forward)
    forward: np.ndarray  # (3,) unit vector the camera looks along
    orthographic: bool
    target: np.ndarray  # (3,)
    units_per_px: float
    framed_distance: float | None

    @property
    def view_proj(self) -> np.ndarray:
        return self.proj @ self.view


def look_at(eye, forward, up) -> np.ndarray:
    f = np.asarray(forward, float)
    f = f / np.linalg.norm(f)
    u0 = np.asarray(up, float)
    r = np.cross(f, u0)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = r, u, -f
    m[:3, 3] = -m[:3, :3] @ np.asarray(eye, float)
    return m


def orthographic(left, right, bottom, top, near, far) -> np.ndarray:
    m = np.eye(4)
    m[0, 0] = 2.0 / (right - left)
    m[1, 1] = 2.0 / (top - bottom)
    m[2, 2] = -2.0 / (far - near)
    m[0, 3] = -(right + left) / (right - left)
    m[1, 3] = -(top + bottom) / (top - bottom)
    m[2, 3] = -(far + near) / (far - near)
    return m


def perspective(fov_y_deg, aspect, near, far) -> np.ndarray:
    t = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = t / aspect
    m[1, 1] = t
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def _basis(azimuth: float, elevation: float):
    """Unit vectors: to_eye (from target to camera), right, up. Right stays in the painting's plane."""
    to_eye = np.array(direction_from_angles(azimuth, elevation))
    az = math.radians(azimuth)
    right = np.array([-math.sin(az), math.cos(az), 0.0])
    forward = -to_eye
    up = np.cross(right, forward)
    return to_eye, right, up / np.linalg.norm(up)


def frame_camera(camera: Camera, bounds_min, bounds_max, size: tuple[int, int], depth_margin: float = 0.0) -> View:
    """Resolve ``camera`` to the :class:`View` that frames the box ``[bounds_min, bounds_max]``.

    Parameters
    ----------
    camera : Camera
    bounds_min, bounds_max : (3,) array_like
        The undisplaced geometry's box, in object units: framing ignores the height scale.
    size : (width, height)
        Output size in pixels; pixels are square.
    depth_margin : float
        How far displaced geometry may leave the box (object units); widens only the depth range.

    Notes
    -----
    The orthographic ``top`` view of the plane frames x in [-a/2, a/2] and y in [-1/2, 1/2] exactly
    when the output has the painting's aspect, so output pixel (row, col) shows painting pixel
    (row, col) at the painting's own size; otherwise the frame grows along one axis to keep pixels
    square. ``zoom`` divides the visible extent. A perspective preset puts the eye at the distance where
    the box fills :data:`PERSPECTIVE_FILL` of the tighter axis, then centres the box's image with a 2-D
    scale and shift in clip space (an off-axis frustum). A ``distance`` keeps that scale and shift and
    moves the eye along its line of sight (nearer is larger; the point it looks at stays in place);
    ``zoom`` multiplies the scale about the image's centre. So every view changes
    continuously with ``distance`` and ``zoom``, from the framed one.
    """
    c = camera.resolved()
    lo, hi = np.asarray(bounds_min, float), np.asarray(bounds_max, float)
    center = (lo + hi) / 2.0
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-6) + abs(depth_margin)
    frame = _Frame(c, center, corners, radius, size[0] / size[1], *_basis(c.azimuth, c.elevation))
    return _orthographic_view(frame, size) if c.orthographic else _perspective_view(frame, size)


@dataclass(frozen=True)
class _Frame:
    """What framing a box needs: the resolved camera, the box (centre, corners, bounding radius), the
    output's aspect, and the camera's basis (towards the eye, right, up)."""

    c: CameraPose
    center: np.ndarray
    corners: np.ndarray
    radius: float
    aspect: float
    to_eye: np.ndarray
    right: np.ndarray
    up: np.ndarray

    @property
    def pan(self) -> np.ndarray:
        return self.right * self.c.pan[0] + self.up * self.c.pan[1]


def _orthographic_view(f: _Frame, size) -> View:
    """The box's extent across the view, grown along one axis to the output's aspect, divided by the zoom."""
    c, forward, target = f.c, -f.to_eye, f.center + f.pan
    rel = f.corners - f.center
    half_w = max(float(np.abs(rel @ f.right).max()), 1e-6)
    half_h = max(float(np.abs(rel @ f.up).max()), 1e-6)
    if half_w / half_h < f.aspect:
        half_w = half_h * f.aspect
    else:
        half_h = half_w / f.aspect
    half_w, half_h = half_w / c.zoom, half_h / c.zoom
    dist = 2.0 * f.radius + 1.0
    eye = target + f.to_eye * dist
    proj = orthographic(-half_w, half_w, -half_h, half_h, dist - f.radius * 1.05 - 1e-3, dist + f.radius * 1.05 + 1e-3)
    return View(look_at(eye, forward, f.up), proj, eye, forward, True, target, 2.0 * half_h / size[1], None)


def _framing_distance(f: _Frame, tan_x: float, tan_y: float) -> float:
    """The nearest eye distance at which the box fills at most :data:`PERSPECTIVE_FILL` of the view (bisected)."""
    forward = -f.to_eye

    def fits(d: float) -> bool:
        p = f.corners - (f.center + f.to_eye * d)
        z = p @ forward
        if (z <= 1e-6).any():
            return False
        x, y = p @ f.right, p @ f.up
        return bool((np.abs(x) / z <= PERSPECTIVE_FILL * tan_x).all() and (np.abs(y) / z <= PERSPECTIVE_FILL * tan_y).all())

    lo_d, hi_d = 1e-3, 1e4 * f.radius
    for _ in range(80):
        mid_d = math.sqrt(lo_d * hi_d)
        if fits(mid_d):
            hi_d = mid_d
        else:
            lo_d = mid_d
    return hi_d


def _perspective_view(f: _Frame, size) -> View:
    """The framed distance, its image's centre and scale kept in clip space at every distance and zoom."""
    c, forward, target = f.c, -f.to_eye, f.center + f.pan
    tan_y = math.tan(math.radians(c.fov) / 2.0)
    framed = _framing_distance(f, tan_y * f.aspect, tan_y)

    def projected(d: float):
        """The box's image at eye distance ``d``: the projection, and the centre and half-extent in NDC."""
        eye = f.center + f.to_eye * d
        near = max(d - f.radius * 1.05, d * 1e-3, 1e-4)
        proj = perspective(c.fov, f.aspect, near, d + f.radius * 1.05)
        clip = (proj @ look_at(eye, forward, f.up) @ np.c_[f.corners, np.ones(len(f.corners))].T).T
        w = np.maximum(clip[:, 3:4], 1e-9)  # corners behind the eye (very near cameras) do not flip
        ndc = clip[:, :2] / w
        return eye, proj, (ndc.min(0) + ndc.max(0)) / 2.0, float(((ndc.max(0) - ndc.min(0)) / 2.0).max())

    _, _, mid, half = projected(framed)
    k = PERSPECTIVE_FILL / max(half, 1e-9)  # the framing's scale and shift, kept at every distance: the point
    dist = c.distance if c.distance is not None else framed  # looked at stays where framing put it
    eye, proj, _, _ = projected(dist)
    scale = k * c.zoom
    fit = np.eye(4)
    fit[0, 0] = fit[1, 1] = scale
    fit[0, 3], fit[1, 3] = -scale * mid[0], -scale * mid[1]
    units_per_px = 2.0 * dist * tan_y / scale / size[1]
    pan = f.pan
    return View(look_at(eye + pan, forward, f.up), fit @ proj, eye + pan, forward, False, target, units_per_px, framed)
