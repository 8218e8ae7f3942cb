"""The passes over a heightfield that the surface shader samples, each a float texture of the
heightfield's size, one fragment per texel, made once for the settings it depends on and kept:

- ``gradient``: its slope ``(dh/du, dh/dv)`` with a normal filter (RG32F, mipmapped), or slopes handed
  in (:meth:`ReliefPasses.use_slopes`);
- ``visibility``: the light's visibility past the relief (R32F), per light, light size, height scale and
  midlevel; the exact march of :func:`impasto.heightfield.light_visibility`;
- ``occlusion``: ambient occlusion (R32F), per height scale (:func:`impasto.heightfield.ambient_occlusion`),
  from the occlusion horizons (``occlusion_horizons``: 8 directions, within its radius), once per relief;
- the visibility and the occlusion side by side (RG32F), for a surface shaded with both (one read a
  fragment instead of two), made as the visibility is by the same passes;
- ``horizons``: the horizon map (eight RGBA16F textures, 32 azimuths), once per heightfield (and sign of
  the height scale), swept along lines by a compute shader (horizons.comp, with the first texels of each
  ray read in horizons_near.frag) or, without one, sampled along each texel's rays (horizons.frag): the
  visibility of any directional light at any height scale from it in a pass of one or two reads a texel
  (horizon_visibility.frag) instead of a march.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Callable

import numpy as np

from ..errors import InputError
from ..heightfield import (
    HORIZON_DENSE,
    HORIZON_GROWTH,
    HORIZON_NEAR,
    HORIZON_SLICES,
    NORMAL_FILTERS,
    SHADOW_MAX_STEPS,
    horizon_reach,
    horizon_weights,
    occlusion_offset_table,
)
from ..scene import DirectionalLight, PointLight, RenderSettings
from .context import bind_default_framebuffer
from .programs import ComputePass, FullscreenPass
from .recent import Recent

__all__ = ["ReliefPasses", "HORIZON_COST", "HORIZON_MAX_TEXELS", "occlusion_offsets_define", "horizon_near_define"]

#: Heightfields of more texels than this are always marched: the horizon map takes 64 bytes a texel
#: (512 MB here, a 2896x2896 heightfield), and 80 while it is made (its near part and the swept layers).
HORIZON_MAX_TEXELS = 8 * 1024 * 1024
#: What making the horizon map costs, in steps of the march from every texel, by
#: :attr:`ReliefPasses.horizon_method` (measured on llvmpipe at 1024x1024 against a march of 122 steps,
#: 0.14-0.18 s): "sweep" walks each texel once per azimuth and reads the texels within 6 of it along the rays
#: (0.53-0.60 s); "rays" reads 32 azimuths of about 35 samples each (3.9 s).
HORIZON_COST = {"sweep": 400, "rays": 3000}
#: ``horizons.comp``'s workgroup: its ``local_size_x``.
_SWEEP_GROUP = 64


def occlusion_offsets_define(rows: int, cols: int, aspect: float) -> str:
    """The define ``OCCLUSION_OFFSETS`` occlusion_horizons.frag is compiled with for a ``rows`` x ``cols``
    heightfield: :func:`~impasto.heightfield.occlusion_offset_table` as a GLSL ``vec3[64]``, its rows turned
    to run up as texture rows do (the web page compiles the same)."""
    table = occlusion_offset_table(rows, cols, aspect) * (1.0, -1.0, 1.0)
    return "OCCLUSION_OFFSETS vec3[64](" + ", ".join(f"vec3({x!r}, {y!r}, {d!r})" for x, y, d in table.astype(np.float32).tolist()) + ")"


def horizon_near_define(cols_per_row: float) -> str:
    """The define ``HORIZON_NEAR_READS`` horizons_near.frag is compiled with, for a heightfield of
    ``cols_per_row`` columns per row of the same object distance: statements that read each texel within
    :data:`~impasto.heightfield.HORIZON_NEAR` of the texel along the 32 azimuths' rays once
    (``float tN = height_at(offset)``, offsets in texels, rows up as texture rows run) and set
    ``rises[k]`` to the steepest rise along azimuth ``k``'s ray at distances 1 .. HORIZON_NEAR texels
    that lie on the heightfield (``reach``), each position the bilinear blend of its four texels."""
    texels: dict[tuple[int, int], int] = {}
    rises = []
    for k in range(HORIZON_SLICES):
        a = 2.0 * np.pi * k / HORIZON_SLICES
        step = (float(np.cos(a)) * cols_per_row, float(np.sin(a)))  # texels per texel of distance along the ray
        samples = []
        for t in range(1, HORIZON_NEAR + 1):
            x, y = t * step[0], t * step[1]
            ix, iy = int(np.floor(x)), int(np.floor(y))
            fx, fy = x - ix, y - iy
            blend = [f"{w!r} * t{texels.setdefault((ox, oy), len(texels))}"
                     for ox, oy, w in ((ix, iy, (1 - fx) * (1 - fy)), (ix + 1, iy, fx * (1 - fy)),
                                       (ix, iy + 1, (1 - fx) * fy), (ix + 1, iy + 1, fx * fy)) if w > 1e-9]
            samples.append(f"({' + '.join(blend)} - z) * {1.0 / t!r}")
        # how far the ray stays on the heightfield: the room before the edge it heads for, over its step
        room = [f"{'room_up' if v > 0 else 'room_down'}.{axis} * {1.0 / abs(v)!r}" for axis, v in zip("xy", step) if abs(v) > 1e-9]
        reach = room[0] if len(room) == 1 else f"min({room[0]}, {room[1]})"
        rise = "0.0"
        for t, sample in enumerate(samples, start=1):
            rise = f"max({rise}, {sample} * step({t}.0, reach))"
        rises.append(f"reach = {reach}; rises[{k}] = {rise};")
    reads = [f"float t{i} = height_at(vec2({float(ox)!r}, {float(oy)!r}));" for (ox, oy), i in texels.items()]
    return "HORIZON_NEAR_READS " + " ".join(reads + ["float reach;"] + rises)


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
        # a texture that falls out (a light's visibility, the passes of a heightfield replaced) is kept for
        # the next pass of its format: a moving light makes one a frame, a growing painting all of them,
        # and fresh memory costs llvmpipe more than the pass that fills it
        self._spare: dict[tuple[int, str], list] = {}  # (components, dtype) -> textures the heightfield's size
        self._visibility = Recent(self._keep)  # light, scale, midlevel, size -> R32F texture
        self._occlusions = Recent(self._keep)  # height scale -> R32F texture
        self._shadings = Recent(self._keep)  # as _visibility, RG32F: (visibility, occlusion)
        self._horizons: dict[float, list] = {}  # sign of the height scale -> eight RGBA16F textures
        self._occlusion_rises: dict[float, list] = {}  # sign of the height scale -> two RGBA32F textures
        self._occlusion_offsets = ""  # occlusion_horizons.frag's OCCLUSION_OFFSETS define, made once
        self._near_reads = ""  # horizons_near.frag's HORIZON_NEAR_READS define, made once
        self._passes: dict[tuple, FullscreenPass] = {}  # (fragment, defines) -> its program, built once
        self._sweep: ComputePass | None = None  # horizons.comp, built once
        self._marched_steps = 0  # the steps of the directional lights marched so far (horizons_pay)
        self._height_mipmaps = False  # built for the horizon map's rays
        #: How the horizon map is made: ``"sweep"``, exact, by walking lines (``horizons.comp``, where the
        #: context has compute shaders: OpenGL 4.3), else ``"rays"``, sampling each texel's rays
        #: (``horizons.frag``: what OpenGL 3.3 and WebGL2 can run).
        self.horizon_method = "sweep" if ctx.version_code >= 430 else "rays"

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

    def _visibility_key(self, settings: RenderSettings) -> tuple:
        light = settings.light
        point = isinstance(light, PointLight)
        vector = tuple(light.position) if isinstance(light, PointLight) else tuple(light.direction)
        return (point, vector, float(settings.height_scale), float(settings.midlevel), float(settings.light_size))

    def march_steps(self, settings: RenderSettings) -> int:
        """About how many steps the march of this directional light takes from each texel: as far as the
        light's lowest edge can pass under the highest paint from the lowest, at most :data:`SHADOW_MAX_STEPS`."""
        lo_h, hi_h = self.height_range
        light = settings.light
        if isinstance(light, PointLight):  # (marched always; its rays stop under the light)
            return int(SHADOW_MAX_STEPS)
        d = np.asarray(light.direction, np.float64)
        low = max(float(np.arctan2(d[2], np.hypot(d[0], d[1]))) - float(np.radians(settings.light_size) / 2.0), 1e-3)
        reach = abs(float(settings.height_scale)) * (hi_h - lo_h) / np.tan(low) * self.height.shape[0]
        return int(min(np.ceil(reach), SHADOW_MAX_STEPS))

    def horizons_pay(self, settings: RenderSettings) -> bool:
        """Whether a renderer with ``horizons="auto"`` looks this light up in the horizon map: it is made,
        or the lights marched so far and this one would cost more than making it (:data:`HORIZON_COST`),
        and it fits (:meth:`horizons_fit`):
        a few lights, or lights high above a low relief, are marched; a light that keeps moving is not.
        A light marched already is kept either way."""
        key = self._visibility_key(settings)
        if key in self._visibility or key in self._shadings or not self.horizons_fit():
            return False
        cost = HORIZON_COST[self.horizon_method]
        return self.has_horizons(settings.height_scale) or self._marched_steps + self.march_steps(settings) > cost

    def horizons_pay_for(self, frames) -> bool:
        """Whether marching the lights of these frames (the directional ones with shadows, each once)
        would cost more than making the horizon map (:data:`HORIZON_COST`), and it fits: for frames known
        in advance, such as a film's, which then take one method throughout."""
        lights = {self._visibility_key(s): s for s in frames if s.shadows and not isinstance(s.light, PointLight)}
        return self.horizons_fit() and sum(self.march_steps(s) for s in lights.values()) > HORIZON_COST[self.horizon_method]

    def horizons_fit(self) -> bool:
        """Whether the horizon map is made at all: the heightfield has at most :data:`HORIZON_MAX_TEXELS`."""
        return self.height.size <= HORIZON_MAX_TEXELS

    def has_horizons(self, height_scale: float) -> bool:
        """Whether the horizon map for this height scale's sign is made."""
        return (1.0 if height_scale >= 0 else -1.0) in self._horizons

    def visibility(self, settings: RenderSettings, horizons: bool = False, occlusion: bool = False):
        """The light's visibility past the relief per heightfield texel (R32F), made once per light, light
        size, height scale and midlevel (the last few are kept: a dragged light): marched
        (visibility.frag), or with ``horizons`` for a directional light looked up in the horizon map
        (horizon_visibility.frag; :meth:`horizons`, made once per relief), a pass of one or two reads a texel.
        With ``occlusion``, RG32F: the visibility and the ambient occlusion (:meth:`occlusion`) side by
        side, the same numbers, for a surface shaded with both (one read a fragment instead of two)."""
        light = settings.light
        key = self._visibility_key(settings)
        made = self._shadings if occlusion else self._visibility
        if horizons and isinstance(light, DirectionalLight):
            return made.get(key, lambda: self._looked_up(settings, light, occlusion))
        point = isinstance(light, PointLight)
        vector = tuple(light.position) if isinstance(light, PointLight) else tuple(light.direction)
        if key not in made and not point:
            self._marched_steps += self.march_steps(settings)
        return made.get(key, lambda: self._visibility_pass(
            settings, occlusion, "visibility.frag", ("POINT_LIGHT",) if point else (), {"u_height": self.height_texture},
            u_light=vector, u_height_scale=float(settings.height_scale), u_midlevel=float(settings.midlevel),
            u_aspect=self.aspect, u_z_max=self.z_max(settings),
            u_light_radius=float(np.radians(settings.light_size) / 2.0), u_max_steps=int(SHADOW_MAX_STEPS)))

    def _looked_up(self, settings: RenderSettings, light: DirectionalLight, occlusion: bool):
        """The visibility of a directional light from the horizon map, texel by texel (horizon_visibility.frag,
        impasto.glsl's ``impasto_horizon_visibility``): the two azimuths either side of the light's
        (:func:`~impasto.heightfield.horizon_weights`), one texture read, or two where they lie in two of
        the map's textures."""
        d = np.asarray(light.direction, np.float64)
        lxy = float(np.hypot(d[0], d[1]))
        if lxy < 1e-6:  # overhead: never shadowed
            return self._visibility_pass(settings, occlusion, "constant.frag", (), {}, u_value=1.0)
        maps = self.horizons(settings.height_scale)
        (k0, w0), (k1, w1) = horizon_weights(d)
        two = k0 // 4 != k1 // 4
        weights = [[0.0] * 4, [0.0] * 4]
        weights[0][k0 % 4] = w0
        weights[two][k1 % 4] += w1  # one texture read when it holds both
        textures = {"u_horizon_a": maps[k0 // 4], **({"u_horizon_b": maps[k1 // 4]} if two else {})}
        elevation, radius = float(np.arctan2(d[2], lxy)), float(np.radians(settings.light_size) / 2.0)
        uniforms: dict[str, Any] = {"u_horizon_weight_a": tuple(weights[0]), **({"u_horizon_weight_b": tuple(weights[1])} if two else {}),
                                    "u_height_scale": float(settings.height_scale), "u_light_elevation": elevation,
                                    "u_light_radius": radius, "u_tan_elevation": float(np.tan(elevation))}
        defines = ("TWO_TEXTURES",) * two + ("HARD_SHADOWS",) * (radius <= 0.0)
        return self._visibility_pass(settings, occlusion, "horizon_visibility.frag", defines, textures, **uniforms)

    def _visibility_pass(self, settings: RenderSettings, occlusion: bool, fragment: str, defines: tuple[str, ...],
                         textures: dict, **uniforms):
        """One of the passes that make the visibility (visibility_out.glsl); with ``occlusion``, the
        occlusion beside it (WITH_OCCLUSION: RG32F), read through a nearest-texel sampler."""
        if not occlusion:
            return self._texel_pass(fragment, defines, textures, **uniforms)
        with self._sampler(self.occlusion(settings)) as occlusion_texels:
            return self._texel_pass(fragment, defines + ("WITH_OCCLUSION",), {**textures, "u_occlusion": occlusion_texels},
                                    components=2, **uniforms)

    def occlusion(self, settings: RenderSettings):
        """The ambient occlusion per heightfield texel (R32F, occlusion.frag, the NumPy
        :func:`~impasto.heightfield.ambient_occlusion` on the GPU), made once per height scale from the
        occlusion horizons (:meth:`occlusion_horizons`, once per relief): a new height scale is one cheap pass."""
        key = float(settings.height_scale)
        rises = self.occlusion_horizons(key)
        return self._occlusions.get(key, lambda: self._texel_pass(
            "occlusion.frag", (), {"u_rises0": rises[0], "u_rises1": rises[1]}, u_height_scale=key))

    def occlusion_horizons(self, height_scale: float) -> list:
        """For each of the occlusion's 8 directions, the steepest rise of ``sign(height_scale) * height``
        within its radius (occlusion_horizons.frag): two RGBA32F textures, made once per sign and kept."""
        sign = 1.0 if height_scale >= 0 else -1.0
        if sign not in self._occlusion_rises:
            if not self._occlusion_offsets:  # (the heightfield's shape alone decides them: a growing painting keeps them)
                hh, hw = self.height.shape
                self._occlusion_offsets = occlusion_offsets_define(hh, hw, self.aspect)
            with self._sampler(self.height_texture) as nearest:
                self._occlusion_rises[sign] = self._texel_pass(
                    "occlusion_horizons.frag", (self._occlusion_offsets,), {"u_height": nearest}, components=4, targets=2, u_sign=sign)
        return self._occlusion_rises[sign]

    def horizons(self, sign: float = 1.0) -> list:
        """The horizon map of ``sign * height``: eight RGBA16F textures the heightfield's size, azimuth ``k``
        of :data:`~impasto.heightfield.HORIZON_SLICES` in channel ``k % 4`` of texture ``k // 4``; each the
        steepest rise seen, as a slope per object unit of the unscaled height. Made once per sign (a
        negative height scale looks at ``-height``) and kept, by :attr:`horizon_method`."""
        sign = 1.0 if sign >= 0 else -1.0
        if sign not in self._horizons:
            self._horizons[sign] = self._swept(sign) if self.horizon_method == "sweep" else self._sampled(sign)
        return self._horizons[sign]

    def _swept(self, sign: float) -> list:
        """The horizon map by sweeping lines: the near part of every azimuth in one pass
        (``horizons_near.frag``), the far part four azimuths a dispatch into a scratch array (``horizons.comp``),
        each four packed into one of the map's textures with the near part's (``horizons_pack.frag``)."""
        hh, hw = self.height.shape
        cols_per_row = hw / (self.aspect * hh)
        if self._sweep is None:
            self._sweep = ComputePass(self.ctx, "horizons.comp", (f"NEAR {HORIZON_NEAR}",))
        if not self._near_reads:  # (the heightfield's shape alone decides them)
            self._near_reads = horizon_near_define(cols_per_row)
        with self._sampler(self.height_texture) as nearest:
            near = self._texel_pass("horizons_near.frag", (self._near_reads,), {"u_height": nearest}, components=4,
                                    targets=HORIZON_SLICES // 4, dtype="f2", u_sign=sign)
        layers = self.ctx.texture_array((hw, hh, 4), 1, dtype="f2")
        layers.filter = (self._mgl.NEAREST, self._mgl.NEAREST)  # (read at texel centres)
        lines = hh + hw + 1  # (at most, over the azimuths)
        made: list = []
        try:
            for group, first in enumerate(range(0, HORIZON_SLICES, 4)):
                self._sweep.run((-(-lines // _SWEEP_GROUP), 4), {"u_height": self.height_texture}, {0: (layers, False, True)},
                                u_first=first, u_sign=sign, u_cols_per_row=cols_per_row)
                with self._sampler(near[group]) as near_texels:
                    made.append(self._texel_pass("horizons_pack.frag", (), {"u_slices": layers, "u_near": near_texels},
                                                 components=4, dtype="f2"))
                if group + 1 < len(near):
                    self._keep(near[group])  # (the next group's texture)
                else:
                    near[group].release()
                near[group] = None
        except BaseException:
            for tex in made + [tex for tex in near if tex is not None]:
                tex.release()
            raise
        finally:
            layers.release()
        return made

    @contextmanager
    def _sampler(self, texture, filter: tuple | None = None):
        """A sampler that reads ``texture`` with its edges clamped, for the passes drawn while it is held,
        through ``filter`` (default nearest-texel: a plain ``texture()`` read at texel centres, on llvmpipe
        cheaper than ``texelFetch``); the texture's own filter stays as other passes read it. Released
        after (OpenGL unbinds a deleted sampler from every unit it was bound to)."""
        nearest = (self._mgl.NEAREST, self._mgl.NEAREST)
        sampler = self.ctx.sampler(texture=texture, filter=filter or nearest, repeat_x=False, repeat_y=False)
        try:
            yield sampler
        finally:
            sampler.release()

    def _sampled(self, sign: float) -> list:
        """The horizon map by sampling each ray (``horizons.frag``), every texel near and farther apart far,
        where there are no compute shaders."""
        hh, hw = self.height.shape
        if not self._height_mipmaps:  # the far samples read means: mipmaps of the height texture itself
            self.height_texture.build_mipmaps()
            self._height_mipmaps = True
        # read through a mipmap filter (whole levels: one bilinear read)
        with self._sampler(self.height_texture, (self._mgl.LINEAR_MIPMAP_NEAREST, self._mgl.LINEAR)) as means:
            return self._texel_pass(
                "horizons.frag", (), {"u_height": means}, components=4, targets=HORIZON_SLICES // 4, dtype="f2",
                u_aspect=self.aspect, u_sign=sign, u_h_max=float((sign * self.height).max()),
                u_dense=float(HORIZON_DENSE), u_growth=float(HORIZON_GROWTH), u_far=horizon_reach(hh, hw))

    def read_horizons(self, sign: float = 1.0) -> np.ndarray:
        """The horizon map (:meth:`horizons`) as an (H, W, :data:`~impasto.heightfield.HORIZON_SLICES`) float32
        array, top row first: what :func:`impasto.heightfield.horizon_visibility` reads."""
        hh, hw = self.height.shape
        parts = [np.frombuffer(tex.read(), np.float16).reshape(hh, hw, 4)[::-1] for tex in self.horizons(sign)]
        return np.concatenate(parts, axis=-1).astype(np.float32)

    def _texel_pass(self, fragment: str, defines: tuple[str, ...], textures: dict, components: int = 1,
                    targets: int = 0, dtype: str = "f4", **uniforms):
        """A float texture the heightfield's size (``components`` channels), one fragment per texel of
        ``fragment``, sampled linearly and clamped at the edges; with ``targets``, a list of that many
        written at once (the fragment's outputs 0, 1, ...)."""
        hh, hw = self.height.shape
        spare = self._spare.get((components, dtype), [])
        made = [spare.pop() if spare else self.ctx.texture((hw, hh), components, dtype=dtype) for _ in range(max(targets, 1))]
        for tex in made:
            tex.repeat_x = tex.repeat_y = False
        fbo = self.ctx.framebuffer(made)
        previous = self.ctx.fbo
        if (fragment, defines) not in self._passes:
            self._passes[(fragment, defines)] = FullscreenPass(self.ctx, fragment, defines)
        try:
            fbo.use()
            self._passes[(fragment, defines)].draw(textures, **uniforms)
        finally:
            if previous is not None:
                previous.use()
            else:
                bind_default_framebuffer(self.ctx)
            fbo.release()
        return made if targets else made[0]

    def set_height(self, height: np.ndarray) -> list:
        """Another heightfield of the same shape (a painting as it grows): written into the height texture,
        and everything made from the old one dropped (the programs stay). Returns the mipmapped textures
        it released (those it handed to ``lazy_mipmaps``)."""
        if height.shape != self.height.shape:
            raise InputError(f"the new heightfield must be {self.height.shape[1]}x{self.height.shape[0]} like the first; "
                             f"got {height.shape[1]}x{height.shape[0]}")
        self.height = height
        self.height_range = (float(height.min()), float(height.max()))
        self.height_texture.write(np.ascontiguousarray(height[::-1]).tobytes())
        self._height_mipmaps, self._marched_steps = False, 0
        return self._drop_made()

    def _keep(self, tex) -> None:
        """Keep a texture no longer needed for the next pass that makes one of its format."""
        self._spare.setdefault((tex.components, tex.dtype), []).append(tex)

    def _drop_made(self) -> list:
        """Drop what was made from the heightfield (keeping the programs, and the textures for the next
        passes: :meth:`_keep`); returns the gradient textures, released (they are mipmapped)."""
        self._visibility.clear()
        self._occlusions.clear()
        self._shadings.clear()
        for made in (*self._horizons.values(), *self._occlusion_rises.values()):
            for tex in made:
                self._keep(tex)
        self._horizons, self._occlusion_rises = {}, {}
        gradients = list(set(self._gradients.values()))  # (use_slopes shares one texture among the filters)
        for tex in gradients:
            tex.release()
        self._gradients = {}
        return gradients

    def release(self) -> None:
        """Free the textures."""
        self._drop_made()
        for spare in self._spare.values():
            for tex in spare:
                tex.release()
        self._spare.clear()
        for one in self._passes.values():
            one.release()
        if self._sweep is not None:
            self._sweep.release()
        self._passes, self._sweep = {}, None
        self.height_texture.release()
