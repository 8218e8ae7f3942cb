"""The passes over a heightfield that the surface shader samples, each a float texture of the
heightfield's size, one fragment per texel, made once for the settings it depends on and kept:

- ``gradient``: its slope ``(dh/du, dh/dv)`` with a normal filter (RG32F, mipmapped), or slopes handed
  in (:meth:`ReliefPasses.use_slopes`);
- ``visibility``: the light's visibility past the relief (R32F), per light, light size, height scale and
  midlevel; the exact march of :func:`impasto.heightfield.light_visibility`;
- ``occlusion``: ambient occlusion (R32F), per height scale; :func:`impasto.heightfield.ambient_occlusion`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import InputError
from ..heightfield import NORMAL_FILTERS, SHADOW_MAX_STEPS, occlusion_offsets
from ..scene import PointLight, RenderSettings
from .context import bind_default_framebuffer
from .programs import FullscreenPass
from .recent import Recent

__all__ = ["ReliefPasses"]


class ReliefPasses:
    """The heightfield ``height`` (H, W float32, row 0 at the top) on the GPU, and its passes.

    ``aspect`` is the plane's width over its height; ``lazy_mipmaps(texture)`` is handed each mipmapped
    texture made, whose mipmaps are built when a view first minifies it (the renderer's rule)."""

    def __init__(self, ctx, height: np.ndarray, aspect: float, lazy_mipmaps: Callable):
        import moderngl

        self._mgl = moderngl
        self.ctx, self.height, self.aspect = ctx, height, float(aspect)
        self._lazy_mipmaps = lazy_mipmaps
        self.height_range = (float(height.min()), float(height.max()))
        hh, hw = height.shape
        self.height_texture = ctx.texture((hw, hh), 1, np.ascontiguousarray(height[::-1]).tobytes(), dtype="f4")
        self.height_texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.height_texture.repeat_x = self.height_texture.repeat_y = False
        self._gradients: dict = {}
        self._visibility = Recent(lambda tex: tex.release())  # light, scale, midlevel, size -> R32F texture
        self._occlusions = Recent(lambda tex: tex.release())  # height scale -> R32F texture

    def z_max(self, settings: RenderSettings) -> float:
        """The highest paint above the surface, object units: ``s (max h - midlevel)`` (min h if s < 0)."""
        lo_h, hi_h = self.height_range
        s = float(settings.height_scale)
        return s * ((hi_h if s >= 0 else lo_h) - float(settings.midlevel))

    def use_slopes(self, du: np.ndarray, dv: np.ndarray) -> None:
        """Shade per-pixel normals from these slopes ``dh/du, dh/dv`` (H, W) instead of the heightfield's,
        for every normal filter: e.g. slopes recovered from a normal map
        (:func:`impasto.heightfield.slopes_from_normals`), to render an exported asset as it ships."""
        du, dv = np.asarray(du, np.float32), np.asarray(dv, np.float32)
        if du.shape != dv.shape or du.ndim != 2:
            raise InputError(f"slopes must be two (H, W) arrays of one shape; got {du.shape} and {dv.shape}")
        data = np.ascontiguousarray(np.stack([du, dv], axis=-1)[::-1])  # texture row 0 is the bottom
        tex = self.ctx.texture((du.shape[1], du.shape[0]), 2, data.tobytes(), dtype="f4")
        tex.build_mipmaps()
        tex.filter = (self._mgl.LINEAR_MIPMAP_LINEAR, self._mgl.LINEAR)
        tex.repeat_x = tex.repeat_y = False
        for old in set(self._gradients.values()):  # an earlier use_slopes' one texture stands for every filter
            old.release()
        self._gradients = {f: tex for f in NORMAL_FILTERS}

    def gradient(self, normal_filter: str):
        """The heightfield's slope texture for ``normal_filter`` (RG32F, heightfield size, mipmapped)."""
        if normal_filter not in self._gradients:
            tex = self._texel_pass("gradient.frag", (f"FILTER_{normal_filter.upper()}",),
                                   {"u_height": self.height_texture}, components=2)
            self._lazy_mipmaps(tex)
            self._gradients[normal_filter] = tex
        return self._gradients[normal_filter]

    def visibility(self, settings: RenderSettings):
        """The light's visibility past the relief per heightfield texel (R32F, visibility.frag), made once
        per light, light size, height scale and midlevel (the last few are kept: a dragged light)."""
        light = settings.light
        point = isinstance(light, PointLight)
        vector = tuple(light.position) if isinstance(light, PointLight) else tuple(light.direction)
        key = (point, vector, float(settings.height_scale), float(settings.midlevel), float(settings.light_size))
        return self._visibility.get(key, lambda: self._texel_pass(
            "visibility.frag", ("POINT_LIGHT",) if point else (), {"u_height": self.height_texture},
            u_light=vector, u_height_scale=float(settings.height_scale), u_midlevel=float(settings.midlevel),
            u_aspect=self.aspect, u_z_max=self.z_max(settings),
            u_light_radius=float(np.radians(settings.light_size) / 2.0), u_max_steps=int(SHADOW_MAX_STEPS)))

    def occlusion(self, settings: RenderSettings):
        """The ambient occlusion per heightfield texel (R32F, occlusion.frag, the NumPy
        :func:`~impasto.heightfield.ambient_occlusion` on the GPU), made once per height scale."""
        key = float(settings.height_scale)

        def make():
            hh, hw = self.height.shape
            table = occlusion_offsets(hh, hw, self.aspect)
            offsets = self.ctx.texture((table.shape[1], table.shape[0]), 3, table.astype(np.float32).tobytes(), dtype="f4")
            offsets.filter = (self._mgl.NEAREST, self._mgl.NEAREST)
            try:
                return self._texel_pass("occlusion.frag", (), {"u_height": self.height_texture, "u_offsets": offsets},
                                        u_height_scale=key)
            finally:
                offsets.release()

        return self._occlusions.get(key, make)

    def _texel_pass(self, fragment: str, defines: tuple[str, ...], textures: dict, components: int = 1, **uniforms):
        """A float texture the heightfield's size (``components`` channels), one fragment per texel of
        ``fragment``, sampled linearly and clamped at the edges."""
        hh, hw = self.height.shape
        tex = self.ctx.texture((hw, hh), components, dtype="f4")
        tex.repeat_x = tex.repeat_y = False
        fbo = self.ctx.framebuffer([tex])
        previous = self.ctx.fbo
        one = FullscreenPass(self.ctx, fragment, defines)
        try:
            fbo.use()
            one.draw(textures, **uniforms)
        finally:
            one.release()
            if previous is not None:
                previous.use()
            else:
                bind_default_framebuffer(self.ctx)
            fbo.release()
        return tex

    def release(self) -> None:
        """Free the textures."""
        self._visibility.clear()
        self._occlusions.clear()
        for tex in set(self._gradients.values()):  # (use_slopes shares one texture among the filters)
            tex.release()
        self._gradients = {}
        self.height_texture.release()
