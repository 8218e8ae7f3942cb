"""A window's framebuffer: showing a render in it, reading it back, and writing bytes as they are.

The renderer's targets hold sRGB bytes (``GL_SRGB8_ALPHA8``, encoded on write). A window framebuffer is
shown byte for byte, so what goes into it is copied or drawn with ``GL_FRAMEBUFFER_SRGB`` off
(:func:`raw_bytes`): a straight copy when the render fills the window, else a bilinear scaled draw
(``present.frag``) that decodes, filters in linear light and encodes again.
"""

from __future__ import annotations

import contextlib

import numpy as np

from .context import GL_FRAMEBUFFER_SRGB
from .programs import FullscreenPass

__all__ = ["raw_bytes", "Presenter", "read_rgb"]


@contextlib.contextmanager
def raw_bytes(ctx):
    """Within: writes store the bytes as they are (``GL_FRAMEBUFFER_SRGB`` off); after, encoding is back on
    (as the renderer and the GUI expect it)."""
    ctx.disable_direct(GL_FRAMEBUFFER_SRGB)
    try:
        yield
    finally:
        ctx.enable_direct(GL_FRAMEBUFFER_SRGB)


class Presenter:
    """Shows a render target in part of a window framebuffer."""

    def __init__(self, ctx):
        self.ctx = ctx
        self._pass: FullscreenPass | None = None

    def show(self, target, screen, x0: int, size: tuple[int, int], background) -> None:
        """``target``'s colour in ``screen`` at ``size`` pixels from column ``x0`` on (bottom-aligned); the
        rest of ``screen`` is cleared to ``background`` (sRGB in [0, 1])."""
        with raw_bytes(self.ctx):
            if target.size == screen.size and x0 == 0:
                self.ctx.copy_framebuffer(screen, target)  # a raw copy: the target's bytes are sRGB already
                return
            if self._pass is None:
                self._pass = FullscreenPass(self.ctx, "present.frag")
            screen.use()
            screen.clear(*background, 1.0)  # behind the panel: the background (sRGB bytes as they are)
            image = target.color_attachments[0]
            image.filter = (self.ctx.LINEAR, self.ctx.LINEAR)
            full = screen.viewport
            screen.viewport = (x0, 0, size[0], size[1])
            try:
                self._pass.draw({"u_image": image}, u_origin=(float(x0), 0.0), u_window=tuple(float(x) for x in size))
            finally:
                screen.viewport = full

    def release(self) -> None:
        if self._pass is not None:
            self._pass.release()
            self._pass = None


def read_rgb(ctx, screen) -> np.ndarray:
    """The bytes of a window framebuffer ``screen``: uint8 (H, W, 3), top row first.

    Copied out to a renderbuffer first: moderngl reads a default framebuffer through
    ``GL_COLOR_ATTACHMENT0``, which it lacks."""
    w, h = screen.size
    rb = ctx.renderbuffer((w, h), 4)
    copy = ctx.framebuffer([rb])
    try:
        with raw_bytes(ctx):
            ctx.copy_framebuffer(copy, screen)
        data = copy.read(components=3, alignment=1)
    finally:
        screen.use()
        copy.release()
        rb.release()
    return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1].copy()
