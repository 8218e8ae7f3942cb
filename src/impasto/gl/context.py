"""OpenGL contexts: headless through EGL (Mesa's llvmpipe where there is no GPU), or the platform's."""

from __future__ import annotations

import threading

from ..errors import GLUnavailableError

__all__ = ["create_context", "get_context", "bind_default_framebuffer", "GL_FRAMEBUFFER_SRGB", "GL_SRGB8_ALPHA8"]

GL_FRAMEBUFFER_SRGB = 0x8DB9
GL_SRGB8_ALPHA8 = 0x8C43

_INSTALL_HINT = (
    "impasto needs OpenGL 3.3 through EGL (a GPU driver, or Mesa's software renderer llvmpipe). "
    "On Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri; on other systems install Mesa or your GPU's driver."
)

_local = threading.local()


def create_context():
    """A new standalone (headless) OpenGL 3.3+ context; EGL first, then the platform's default."""
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a core dependency
        raise GLUnavailableError(f"moderngl could not be imported ({exc}). {_INSTALL_HINT}") from None
    errors = []
    for kwargs in ({"backend": "egl"}, {}):
        try:
            return moderngl.create_standalone_context(require=330, **kwargs)
        except Exception as exc:  # moderngl/glcontext raise plain Exceptions
            errors.append(f"{kwargs.get('backend', 'default')}: {exc}")
    raise GLUnavailableError("no OpenGL context could be created (" + "; ".join(errors) + "). " + _INSTALL_HINT)


def get_context():
    """This thread's shared headless context, created on first use (a GL context belongs to its thread)."""
    ctx = getattr(_local, "ctx", None)
    if ctx is None:
        ctx = create_context()
        _local.ctx = ctx
    return ctx


def bind_default_framebuffer(ctx) -> None:
    """Bind framebuffer 0. moderngl re-binds the framebuffer it last bound whenever it makes a new
    one, so a released framebuffer must never be the one left bound (GL_INVALID_OPERATION)."""
    ctx.detect_framebuffer(0).use()
