"""The only part of impasto that imports moderngl: contexts, shader programs and the renderer."""

from .context import create_context, get_context
from .renderer import Renderer

__all__ = ["create_context", "get_context", "Renderer"]
