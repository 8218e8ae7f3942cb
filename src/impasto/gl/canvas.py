"""The painter's canvas on the GPU: brush strokes composited into a colour image and a height field.

Each stroke comes tessellated by the painter (:func:`impasto.painter.ribbons.ribbon_chunks`, handed in)
into a ribbon along its B-spline centre line, one pixel wider than its radius, with a square extension
at both ends for the round caps; the fragment shader turns
the distance to the centre line into anti-aliased coverage and samples the brush texture. Two float
attachments (colour with coverage, and height) are blended "over" by the same opacity ``a`` of the
fragment, ``x <- (1 - a) x + a value``: the painter's rule, :data:`impasto.painter.params.COMPOSITING`.

Depth keeps a stroke from blending over itself where its ribbon folds: strokes are drawn nearer and
nearer (each at its own depth, test LESS), so a pixel takes each stroke once, and later strokes over
earlier ones. llvmpipe (and a GPU) composite primitives in submission order, so the result is
deterministic: the same strokes give the same bits.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from .context import bind_default_framebuffer, check_texture_size, clear_errors, get_context
from .programs import build_program, set_uniform

__all__ = ["StrokeCanvas"]

_ROW = 4096  # texels per row of the per-stroke data texture (matches stroke.vert)
_CHUNK = 1 << 14  # strokes tessellated and drawn at a time, to bound memory on large photos
#: Canvases larger than this many pixels draw fewer strokes a chunk (brushes grow with the photo), and
#: wait for each chunk, so that progress is said every few seconds while a layer paints.
_CHUNK_PIXELS = 1_000_000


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
        set_uniform(self.program, "canvas_size", (float(self.width), float(self.height)))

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

    def draw(self, layer, ribbons, *, alpha, depth: np.ndarray, base: np.ndarray,
             thickness, variant: np.ndarray, mirror=None, phase=None, frequency=None, pressure: float = 0.0,
             progress=None) -> None:
        """Composite ``layer``'s strokes in order: a :class:`~impasto.painter.strokes.StrokeLayer` (its
        ``color`` (S, 3) sRGB 0..255 and ``radius``), whose triangles ``ribbons(layer, chunk)`` gives
        ``chunk`` strokes at a time as ``(strokes so far, vertices, triangles)``
        (:func:`impasto.painter.ribbons.ribbon_chunks`).

        ``alpha`` (scalar or (S,)) is each stroke's opacity and ``depth`` (S,) its depth in [0, 1), each
        stroke nearer than every one before it (depth test LESS: a stroke blends once over itself).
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
        # three texels per stroke (stroke.vert): (r, g, b, alpha), (radius, mirror, base, thickness),
        # (depth, variant, pressure phase, pressure frequency)
        data = np.zeros((s, 3, 4), np.float32)
        data[:, 0, :3] = layer.color / 255.0
        data[:, 0, 3] = alpha
        data[:, 1, 0] = layer.radius  # (the stroke's length comes with its vertices)
        data[:, 1, 1] = 1.0 if mirror is None else mirror
        data[:, 1, 2] = base
        data[:, 1, 3] = thickness
        data[:, 2, 0] = depth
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
            for name, unit in (("strokes", 0), ("brush", 1), ("below", 2)):
                set_uniform(self.program, name, unit)
            set_uniform(self.program, "pressure", float(pressure))
            self.brush.use(1)
            self.below.use(2)
            table.use(0)
            # tessellate and draw in chunks of whole strokes, in order, to bound memory on large photos
            pixels = self.width * self.height
            chunk = _CHUNK if pixels <= _CHUNK_PIXELS else max(256, int(_CHUNK * _CHUNK_PIXELS / pixels))
            for hi, vertices, triangles in ribbons(layer, chunk):
                vbo = ctx.buffer(vertices.tobytes())
                ibo = ctx.buffer(triangles.tobytes())
                vao = ctx.vertex_array(self.program, [(vbo, "2f 3f 1f", "in_position", "in_sv", "in_stroke")],
                                       index_buffer=ibo, index_element_size=4)
                vao.render(mgl.TRIANGLES, vertices=triangles.size)
                vao.release()
                vbo.release()
                ibo.release()
                if chunk < _CHUNK:
                    ctx.finish()  # the same draws in the same order: only the wait moves here, from the read-back
                if progress is not None:
                    progress(hi)
        finally:
            ctx.disable(mgl.BLEND | mgl.DEPTH_TEST)
            table.release()

    def _read(self, attachment: int, components: int) -> np.ndarray:
        raw = self.fbo.read(components=components, attachment=attachment, dtype="f4")
        return np.frombuffer(raw, np.float32).reshape(self.height, self.width, components)[::-1]

    def read_color(self) -> np.ndarray:
        """(H, W, 4) float32, top row first: sRGB colour 0..1 over the background, and coverage."""
        return self._read(0, 4)

    def read_height(self) -> np.ndarray:
        """(H, W) float32, top row first: the composited height in pixels (the relief target's first channel)."""
        return np.ascontiguousarray(self._read(1, 1)[..., 0])

    def release(self):
        for obj in (self.fbo, self.color, self.relief, self.depth, self.brush, self.below, self.program):
            obj.release()
        bind_default_framebuffer(self.ctx)
