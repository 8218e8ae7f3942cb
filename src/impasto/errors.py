"""The exceptions impasto raises.

Every message names the input (file or parameter), what was expected and what came, so that the
command line can print it as it is and exit non-zero.
"""

__all__ = ["ImpastoError", "InputError", "OutputError", "GLUnavailableError", "GLLimitError", "ShaderError"]


class ImpastoError(Exception):
    """Base class of every error impasto raises on purpose."""


class InputError(ImpastoError, ValueError):
    """A file, array or parameter given by the user is missing, unreadable or out of range."""


class OutputError(ImpastoError, OSError):
    """An output cannot be written (read-only or full disk, a name too long, no permission); the message
    is ``cannot write 'PATH': <reason>``."""


class GLUnavailableError(ImpastoError, RuntimeError):
    """No OpenGL 3.3 context could be created (no GPU driver, no EGL, no Mesa)."""


class ShaderError(ImpastoError, RuntimeError):
    """A shader failed to compile or link; the message gives the file, the line and its source."""


class GLLimitError(ImpastoError, ValueError):
    """A texture or image is larger than this OpenGL context allows; the message says what fits."""
