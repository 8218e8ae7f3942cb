"""OpenGL contexts: headless through EGL (Mesa's llvmpipe where there is no GPU), or the platform's."""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any

from ..errors import GLLimitError, GLUnavailableError

__all__ = ["create_context", "get_context", "signals_deferred", "bind_default_framebuffer", "clear_errors", "check_texture_size",
           "check_target_size", "GL_FRAMEBUFFER_SRGB", "GL_SRGB8_ALPHA8", "MAX_TARGET_SAMPLES"]

#: Pixels x samples of one render target at most (2**28: 16384 x 16384 at 1 sample, 8192 x 8192 at 4,
#: about 2 GiB of colour and depth). Beyond it llvmpipe and most GPUs run out of memory mid-draw.
MAX_TARGET_SAMPLES = 2**28

GL_FRAMEBUFFER_SRGB = 0x8DB9
GL_SRGB8_ALPHA8 = 0x8C43

_INSTALL_HINT = (
    "impasto needs OpenGL 3.3 through EGL (a GPU driver, or Mesa's software renderer llvmpipe). "
    "On Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri; on other systems install Mesa or your GPU's driver."
)

_local = threading.local()

#: The signals that stop a command.
_STOPS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


@contextlib.contextmanager
def _stop_signals_blocked():
    """SIGINT, SIGTERM and SIGHUP blocked in this thread while the driver starts its own threads, which
    inherit the mask: a Ctrl-C is then taken by Python's main thread only, never by one of llvmpipe's
    rasteriser threads in the middle of its work (a rare crash on Ctrl-C mid-paint, 1 in about 25)."""
    blockable = hasattr(signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPS) if blockable else None
    try:
        yield
    finally:
        if old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def signals_deferred():
    """Python's handlers for SIGINT, SIGTERM and SIGHUP held back until the block ends, then run.

    moderngl calls Python from C while it builds a program (one helper per attribute and uniform) or a
    context, and does not check what those calls return: a KeyboardInterrupt raised inside one of them
    (Python runs its signal handlers between any two bytecodes) crashes the process with SIGSEGV instead
    of stopping it. Inside this block a stop signal is only noted; at its end the handlers in place before
    are restored and each noted signal is raised again, so it stops the program where that is safe.
    Outside the main thread (where Python never runs handlers) it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    previous = {}
    for sig in _STOPS:
        handler = signal.getsignal(sig)
        if handler is not None:  # None: installed outside Python, left alone
            previous[sig] = signal.signal(sig, lambda signum, frame: noted.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for sig in dict.fromkeys(noted):
            signal.raise_signal(sig)


def create_context():
    """A new standalone (headless) OpenGL 3.3+ context; EGL first, then the platform's default."""
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a core dependency
        raise GLUnavailableError(f"moderngl could not be imported ({exc}). {_INSTALL_HINT}") from None
    errors = []
    backends: tuple[dict[str, Any], ...] = ({"backend": "egl"}, {})
    for kwargs in backends:
        try:
            with signals_deferred(), _stop_signals_blocked():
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


def clear_errors(ctx) -> None:
    """Read every pending GL error, so that a failure before (ours or a caller's) is not reported later."""
    for _ in range(32):
        if ctx.error == "GL_NO_ERROR":
            return


def _limit(ctx, name: str) -> int:
    value = ctx.info.get(name, 16384)
    return int(min(value) if isinstance(value, (tuple, list)) else value)


def check_texture_size(ctx, what: str, width: int, height: int) -> None:
    """Refuse a texture larger than the context's ``GL_MAX_TEXTURE_SIZE``, saying what fits."""
    limit = _limit(ctx, "GL_MAX_TEXTURE_SIZE")
    if width > limit or height > limit:
        f = limit / max(width, height)
        raise GLLimitError(f"{what} is {width}x{height}; this OpenGL ({ctx.info.get('GL_RENDERER', '?')}) takes images "
                           f"up to {limit} pixels a side: scale it to at most {int(width * f)}x{int(height * f)}")


def check_target_size(ctx, size: tuple[int, int], samples: int) -> None:
    """Refuse a render target the context cannot hold: a side over its limits, or more than
    :data:`MAX_TARGET_SAMPLES` pixels x samples; the message says what fits."""
    w, h = size
    limit = min(_limit(ctx, "GL_MAX_RENDERBUFFER_SIZE"), _limit(ctx, "GL_MAX_VIEWPORT_DIMS"), _limit(ctx, "GL_MAX_TEXTURE_SIZE"))
    if w > limit or h > limit:
        raise GLLimitError(f"size {w}x{h} is larger than this OpenGL ({ctx.info.get('GL_RENDERER', '?')}) draws: "
                           f"at most {limit} pixels a side")
    n = max(1, samples)
    if w * h * n > MAX_TARGET_SAMPLES:
        fits = max(1, MAX_TARGET_SAMPLES // (w * h))
        what = "none fits"
        if w * h <= MAX_TARGET_SAMPLES:
            what = f"at most {fits} sample{'s' if fits > 1 else ''} per pixel fit (--samples {fits})"
        side = int((MAX_TARGET_SAMPLES / n * w / h) ** 0.5)
        raise GLLimitError(f"size {w}x{h} at {n} samples is {w * h * n:,} samples, over impasto's limit of "
                           f"{MAX_TARGET_SAMPLES:,} (about 2 GiB of GPU memory): at this size {what}; at {n} samples, "
                           f"at most {side}x{int(side * h / w)}")
