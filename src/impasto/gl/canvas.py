"""The painter's canvas on the GPU: brush strokes composited into a colour image and a height field.

Each stroke is tessellated (in NumPy) into a ribbon along its B-spline centre line, one pixel wider
than its radius, with a square extension at both ends for the round caps; the fragment shader turns
the distance to the centre line into anti-aliased coverage and samples the brush texture. Two float
attachments receive the same "over" compositing by the fragment's opacity ``a``::

    colour <- (1 - a) colour + a paint          coverage <- (1 - a) coverage + a
    height <- (1 - a) height + a (base + thickness * brush_height)

Depth keeps a stroke from blending over itself where its ribbon folds: strokes are drawn nearer and
nearer (each at its own depth, test LESS), so a pixel takes each stroke once, and later strokes over
earlier ones. llvmpipe (and a GPU) composite primitives in submission order, so the result is
deterministic: the same strokes give the same bits.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..painter.strokes import StrokeLayer, bspline_samples
from .context import bind_default_framebuffer, get_context, check_texture_size, clear_errors
from .programs import build_program

__all__ = ["StrokeCanvas", "tessellate"]

_ROW = 4096  # texels per row of the per-stroke data texture (matches stroke.vert)
_CHUNK = 1 << 14  # strokes tessellated and drawn at a time, to bound memory on large photos


def _samples_per_span(radius: float) -> int:
    """Centre-line samples between control points (spaced one radius apart): one up to R = 8 px.

    llvmpipe's cost grows with the triangle count (about 1 us each) far more than with the pixels, so
    the ribbon is as coarse as the look of a bend allows: at 1 sample per span the B-spline's knot
    points, side by side with 2 samples per span, looked the same at 250 %."""
    return int(min(8, max(1, np.ceil(radius / 8.0))))


def tessellate(layer: StrokeLayer, first_id: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Ribbons of a layer's strokes.

    Returns ``(vertices, triangles)``: vertices (V, 6) float32 ``x, y, s, across, length, stroke id``
    (pixels: ``s`` the arc length along the centre line, ``length`` the stroke's; ids from ``first_id``)
    and triangles (T, 3) uint32. Stroke ``k`` gets ``2 (n_k + 2)`` vertices: its
    ``n_k`` centre-line samples plus one cap point before and after, each pushed to both sides.
    """
    r = layer.radius
    half = r + 1.0
    per_span = _samples_per_span(r)
    samples, n = bspline_samples(layer, per_span)
    s_count, m = samples.shape[:2]
    if per_span == 1:
        # drop the knots R/6 from each end (the tripled end points' short first and last spans) and, for
        # dots, every sample: a dot is one quad between its two cap points
        j = np.arange(m)[None, :]
        dot = (layer.count == 1)[:, None]
        keep = (j < n[:, None]) & ~dot & (j != 1) & (j != (n - 2)[:, None])
        order = np.argsort(~keep, axis=1, kind="stable")
        samples = np.take_along_axis(samples, order[:, :, None], axis=1)
        n = keep.sum(axis=1).astype(np.int32)
        # rows past n repeat the last kept point (or the dot's centre)
        last = samples[np.arange(s_count), np.maximum(n - 1, 0)]
        samples = np.where((j < n[:, None])[:, :, None], samples, last[:, None, :])
    seg = np.linalg.norm(np.diff(samples, axis=1), axis=2)
    arc = np.concatenate([np.zeros((s_count, 1), np.float32), np.cumsum(seg, axis=1)], axis=1)
    length = arc[:, -1]
    j = np.arange(m)[None, :]
    nxt = np.minimum(j + 1, (n - 1)[:, None])
    prv = np.maximum(j - 1, 0)
    tangent = np.take_along_axis(samples, nxt[:, :, None], 1) - np.take_along_axis(samples, prv[:, :, None], 1)
    tl = np.linalg.norm(tangent, axis=2, keepdims=True)
    tangent = np.where(tl > 1e-6, tangent / np.maximum(tl, 1e-12), np.array([1.0, 0.0], np.float32))
    rows = np.arange(s_count)
    # centre line with a cap point before the first sample and after the last: (S, M + 2)
    centre = np.empty((s_count, m + 2, 2), np.float32)
    tang = np.empty_like(centre)
    along = np.empty((s_count, m + 2), np.float32)
    centre[:, 1:-1], tang[:, 1:-1], along[:, 1:-1] = samples, tangent, arc
    centre[:, 0] = samples[:, 0] - tangent[:, 0] * half
    tang[:, 0] = tangent[:, 0]
    along[:, 0] = -half
    t_end = tangent[rows, n - 1]
    centre[rows, n + 1] = samples[rows, n - 1] + t_end * half
    tang[rows, n + 1] = t_end
    along[rows, n + 1] = length + half
    valid = np.arange(m + 2)[None, :] < (n + 2)[:, None]
    c, t, a = centre[valid], tang[valid], along[valid]
    ids = np.repeat(rows + first_id, n + 2).astype(np.float32)
    normal = np.stack([-t[:, 1], t[:, 0]], axis=1)
    vert = np.empty((c.shape[0], 2, 6), np.float32)
    vert[:, 0, :2] = c + normal * half
    vert[:, 1, :2] = c - normal * half
    vert[:, :, 2] = a[:, None]
    vert[:, 0, 3], vert[:, 1, 3] = half, -half
    vert[:, :, 4] = np.repeat(length, n + 2)[:, None]
    vert[:, :, 5] = ids[:, None]
    # quads between consecutive points of the same stroke
    point = np.arange(c.shape[0])
    last_of_stroke = np.cumsum(n + 2) - 1
    starts = np.setdiff1d(point[:-1], last_of_stroke, assume_unique=True) if point.size else point
    q = 2 * starts.astype(np.uint32)
    tris = np.stack([q, q + 1, q + 2, q + 1, q + 3, q + 2], axis=1).reshape(-1, 3)
    return vert.reshape(-1, 6), tris


class StrokeCanvas:
    """A ``width x height`` canvas (pixels) on the GPU that strokes are painted onto.

    Parameters
    ----------
    size : (width, height)
    brush : ndarray (variants, along, across, 2) float32
        Opacity and height maps (:func:`impasto.painter.brush.brush_textures`).
    background : (3,) sRGB 0..255
        The bare canvas' colour (seen through translucent strokes).
    """

    def __init__(self, size, brush: np.ndarray, background=(255, 255, 255), ctx=None):
        import moderngl

        self._mgl = moderngl
        self.ctx = ctx if ctx is not None else get_context()
        self.width, self.height = int(size[0]), int(size[1])
        check_texture_size(self.ctx, "the photo (with --max-side, as painted)", self.width, self.height)
        clear_errors(self.ctx)
        ctx = self.ctx
        self.program = build_program(ctx, "stroke.vert", "stroke.frag")
        variants, along, across, _ = brush.shape
        self.brush = ctx.texture_array((across, along, variants), 2, np.ascontiguousarray(brush, np.float32).tobytes(), dtype="f4")
        self.brush.build_mipmaps()
        self.brush.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        self.brush.repeat_x = self.brush.repeat_y = False
        self.variants = variants
        self.below = ctx.texture((self.width, self.height), 1, dtype="f4")  # the dried paint under a layer
        self.below.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.below.write(np.zeros((self.height, self.width), np.float32).tobytes())
        self.color = ctx.texture((self.width, self.height), 4, dtype="f4")
        self.relief = ctx.texture((self.width, self.height), 4, dtype="f4")
        self.depth = ctx.depth_renderbuffer((self.width, self.height))
        self.fbo = ctx.framebuffer(color_attachments=[self.color, self.relief], depth_attachment=self.depth)
        bg = np.empty((self.height, self.width, 4), np.float32)
        bg[..., :3] = np.asarray(background, np.float32) / 255.0
        bg[..., 3] = 0.0
        self.color.write(bg.tobytes())
        self.relief.write(np.zeros((self.height, self.width, 4), np.float32).tobytes())
        self._clear_depth()
        self.program["canvas_size"].value = (float(self.width), float(self.height))

    def _clear_depth(self):
        fbo = self.ctx.framebuffer(depth_attachment=self.depth)  # clears the depth alone
        fbo.clear(depth=1.0)
        self.fbo.use()
        fbo.release()

    def set_below(self, height: np.ndarray) -> None:
        """The paint the next strokes lie on: (H, W) heights in pixels, top row first.

        A stroke's height at a pixel is ``below + base + thickness * pressure * brush_height``, so paint laid
        after :meth:`set_below` sits on top of it (the layers of a painting dry one on the other), while
        strokes between two calls composite "over" each other and a hidden one leaves no relief.
        """
        h = np.ascontiguousarray(np.asarray(height, np.float32)[::-1])
        if h.shape != (self.height, self.width):
            raise InputError(f"below must be of shape ({self.height}, {self.width}); got {h.shape}")
        self.below.write(h.tobytes())

    def draw(self, layer: StrokeLayer, *, alpha: float, depth: tuple[float, float], base: np.ndarray,
             thickness, variant: np.ndarray, mirror=None, phase=None, frequency=None, pressure: float = 0.0,
             progress=None) -> None:
        """Composite ``layer``'s strokes in order.

        ``depth`` = (near, far) is this batch's slice of the depth range: stroke ``k`` of ``S`` lies at
        ``far - (far - near) (k + 1) / (S + 1)``, so each batch must get a slice nearer than the last.
        ``base`` (S,) is each stroke's base height above the paint below (:meth:`set_below`) and
        ``thickness`` (scalar or (S,)) its relief, pixels; ``variant`` (S,) picks the brush texture and
        ``mirror`` (S,) of +-1 flips it across the stroke. The relief is multiplied along the stroke by
        ``1 + pressure sin(phase + 2 pi frequency s)``, ``s`` the arc length (px), ``phase`` (S,) radians
        and ``frequency`` (S,) cycles per pixel (default 0: steady). ``progress(done)`` is called after
        each chunk of strokes is sent.
        """
        ctx, mgl = self.ctx, self._mgl
        s = len(layer)
        if s == 0:
            return
        near, far = depth
        # three texels per stroke (stroke.vert): (r, g, b, alpha), (radius, mirror, base, thickness),
        # (depth, variant, pressure phase, pressure frequency)
        data = np.zeros((s, 3, 4), np.float32)
        data[:, 0, :3] = layer.color / 255.0
        data[:, 0, 3] = alpha
        data[:, 1, 0] = layer.radius  # (the stroke's length comes with its vertices)
        data[:, 1, 1] = 1.0 if mirror is None else mirror
        data[:, 1, 2] = base
        data[:, 1, 3] = thickness
        data[:, 2, 0] = far - (far - near) * (np.arange(s) + 1) / (s + 1)
        data[:, 2, 1] = variant
        data[:, 2, 2] = 0.0 if phase is None else phase
        data[:, 2, 3] = 0.0 if frequency is None else frequency
        flat = data.reshape(-1, 4)
        rows = -(-flat.shape[0] // _ROW)
        tex_data = np.zeros((rows * _ROW, 4), np.float32)
        tex_data[: flat.shape[0]] = flat
        table = ctx.texture((_ROW, rows), 4, tex_data.tobytes(), dtype="f4")
        table.filter = (mgl.NEAREST, mgl.NEAREST)
        try:
            self.fbo.use()
            ctx.viewport = (0, 0, self.width, self.height)
            ctx.enable(mgl.BLEND | mgl.DEPTH_TEST)
            ctx.disable(mgl.CULL_FACE)
            ctx.depth_func = "<"
            ctx.blend_func = (mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA, mgl.ONE, mgl.ONE_MINUS_SRC_ALPHA)
            self.program["strokes"].value = 0
            for name, unit in (("brush", 1), ("below", 2)):
                if name in self.program:
                    self.program[name].value = unit
            if "pressure" in self.program:
                self.program["pressure"].value = float(pressure)
            self.brush.use(1)
            self.below.use(2)
            table.use(0)
            # tessellate and draw in chunks of whole strokes, in order, to bound memory on large photos
            for lo in range(0, s, _CHUNK):
                hi = min(s, lo + _CHUNK)
                vertices, triangles = tessellate(layer.take(slice(lo, hi)), first_id=lo)
                vbo = ctx.buffer(vertices.tobytes())
                ibo = ctx.buffer(triangles.tobytes())
                vao = ctx.vertex_array(self.program, [(vbo, "2f 3f 1f", "in_position", "in_sv", "in_stroke")],
                                       index_buffer=ibo, index_element_size=4)
                vao.render(mgl.TRIANGLES, vertices=triangles.size)
                vao.release()
                vbo.release()
                ibo.release()
                if progress is not None:
                    progress(hi)
        finally:
            ctx.disable(mgl.BLEND | mgl.DEPTH_TEST)
            table.release()

    def _read(self, attachment: int) -> np.ndarray:
        raw = self.fbo.read(components=4, attachment=attachment, dtype="f4")
        return np.frombuffer(raw, np.float32).reshape(self.height, self.width, 4)[::-1]

    def read_color(self) -> np.ndarray:
        """(H, W, 4) float32, top row first: sRGB colour 0..1 over the background, and coverage."""
        return self._read(0)

    def read_height(self) -> np.ndarray:
        """(H, W) float32, top row first: the composited height in pixels."""
        return np.ascontiguousarray(self._read(1)[..., 0])

    def release(self):
        for obj in (self.fbo, self.color, self.relief, self.depth, self.brush, self.below, self.program):
            obj.release()
        bind_default_framebuffer(self.ctx)
