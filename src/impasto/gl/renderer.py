"""The renderer: a painting and its heightfield drawn as a lit 3D surface (the paper's system).

Passes, each small:

1. the heightfield's own passes (:class:`~impasto.gl.relief.ReliefPasses`, ``relief``): its slope with
   the chosen normal filter, the light's visibility past the relief and ambient occlusion, each a float
   texture the heightfield's size, made once for what it depends on and kept.
2. ``surface``: the mesh, displaced in the vertex shader by the heightfield (vertex texture fetch),
   shaded per pixel with Blinn-Phong; the normal comes from the mode (docs/DESIGN.md's table).
3. ``wire``: the mesh's edges, displaced the same way, over the surface (polygon offset) or alone
   over a depth-only surface (hidden lines removed).

Colour: the decal is an sRGB texture (sampling decodes to linear), lighting is linear, and the target
is an sRGB framebuffer (``GL_FRAMEBUFFER_SRGB``) that encodes on write and resolves multisampling in
linear light. Output arrays are ``uint8 (H, W, 3)`` sRGB with row 0 at the top.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..camera import View, frame_camera
from ..color import srgb_to_linear
from ..errors import ImpastoError, InputError
from ..mesh import BUILTIN_MESHES, Mesh, build_mesh
from ..scene import DirectionalLight, PointLight, RenderSettings, default_grid
from ..validate import as_height, as_painting
from .context import (
    GL_FRAMEBUFFER_SRGB,
    GL_SRGB8_ALPHA8,
    bind_default_framebuffer,
    check_target_size,
    check_texture_size,
    clear_errors,
    get_context,
)
from .programs import build_program, set_uniform
from .recent import Recent
from .relief import ReliefPasses

__all__ = ["Renderer"]

#: The most steps of a shadow ray marched per fragment (curved meshes; the plane's are precomputed).
_FRAGMENT_SHADOW_STEPS = 64

_ATTRIBUTES = (("in_position", 3), ("in_normal", 3), ("in_uv", 2), ("in_grad_u", 3), ("in_grad_v", 3))


#: The material's fields and the surface shader's uniforms for them: written once, each checked against
#: the linked program (:func:`~impasto.gl.programs.set_uniform`), so a misspelt name fails.
_MATERIAL_UNIFORMS = {"ambient": "u_ambient", "diffuse": "u_diffuse", "specular": "u_specular",
                      "shininess": "u_shininess", "blend": "u_blend", "unpainted": "u_unpainted"}


def _material_value(value):
    return tuple(float(v) for v in value) if isinstance(value, tuple) else float(value)


class _GpuMesh:
    """A mesh's vertex and index buffers, and its vertex arrays per program."""

    def __init__(self, ctx, mesh: Mesh):
        self.ctx, self.mesh = ctx, mesh
        self.vbo = ctx.buffer(mesh.interleaved().tobytes())
        self.ibo = ctx.buffer(np.ascontiguousarray(mesh.triangles, dtype=np.uint32).tobytes())
        self.ebo = None
        self._vaos: dict[tuple[int, bool], Any] = {}  # moderngl vertex arrays

    def vao(self, program, lines: bool = False):
        key = (id(program), lines)
        if key not in self._vaos:
            fmt, names = [], []
            for name, n in _ATTRIBUTES:
                if name in program:
                    fmt.append(f"{n}f")
                    names.append(name)
                else:
                    fmt.append(f"{4 * n}x")
            if lines and self.ebo is None:
                self.ebo = self.ctx.buffer(self.mesh.edges().astype(np.uint32).tobytes())
            index = self.ebo if lines else self.ibo
            self._vaos[key] = self.ctx.vertex_array(
                program, [(self.vbo, " ".join(fmt), *names)], index_buffer=index, index_element_size=4
            )
        return self._vaos[key]

    def release(self):
        for vao in self._vaos.values():
            vao.release()
        for b in (self.vbo, self.ibo, self.ebo):
            if b is not None:
                b.release()


def _decal_bytes(painting: np.ndarray) -> bytes:
    """The decal texture's data for ``painting`` (H, W, 3) uint8: RGBA, opaque, bottom row first."""
    ph, pw = painting.shape[:2]
    rgba = np.empty((ph, pw, 4), dtype=np.uint8)
    rgba[:, :, :3] = painting[::-1]
    rgba[:, :, 3] = 255
    return rgba.tobytes()


class Renderer:
    """Draws one painting + heightfield under any :class:`~impasto.scene.RenderSettings`.

    Parameters
    ----------
    painting : array_like
        The decal, as accepted by :func:`impasto.validate.as_painting` (sRGB, row 0 at the top).
    height : array_like of shape (H, W)
        The heightfield, as accepted by :func:`impasto.validate.as_height`; it may differ in size from the
        painting (both cover the whole surface).
    ctx : moderngl.Context, optional
        Default: this thread's shared headless context.
    horizons : bool or "auto"
        For a light that moves (a viewer, a light sweep): True looks up the plane's shadows of directional
        lights in the horizon map (:meth:`ReliefPasses.horizons`, made once per relief), so that a new
        light or height scale costs one cheap pass instead of a march; ``"auto"`` marches until the
        lights marched would have paid for the map, then makes it (:meth:`ReliefPasses.horizons_pay`:
        never more than twice the cheaper of the two). Default False: the exact march, once per light
        (:meth:`ReliefPasses.visibility`). Point lights, curved meshes and heightfields too large for the
        map (:data:`~impasto.gl.relief.HORIZON_MAX_TEXELS`) are marched either way.

    Textures, meshes, the heightfield's passes and programs are made once and reused across renders, so one
    renderer serves a whole gallery of figures or a viewer's frames.
    """

    def __init__(self, painting, height, ctx=None, horizons: bool | str = False):
        import moderngl

        self._mgl = moderngl
        if isinstance(horizons, str) and horizons != "auto":
            raise InputError(f"horizons must be True, False or 'auto'; got {horizons!r}")
        self.horizons = horizons if horizons == "auto" else bool(horizons)
        self.ctx = ctx if ctx is not None else get_context()
        self.painting = as_painting(painting)
        self.height = as_height(height)
        ph, pw = self.painting.shape[:2]
        check_texture_size(self.ctx, "the painting", pw, ph)
        check_texture_size(self.ctx, "the heightfield", self.height.shape[1], self.height.shape[0])
        clear_errors(self.ctx)
        self.decal = self.ctx.texture((pw, ph), 4, _decal_bytes(self.painting), internal_format=GL_SRGB8_ALPHA8)
        self._no_mipmaps: list = []  # textures whose mipmaps are built when a view first minifies them
        self._lazy_mipmaps(self.decal)
        self.decal.repeat_x = self.decal.repeat_y = False
        self.relief = ReliefPasses(self.ctx, self.height, self.aspect, self._lazy_mipmaps)
        self._programs: dict = {}
        self._meshes = Recent(lambda gm: gm.release())  # a viewer's grid slider visits many grids
        self._targets = Recent(self._release_target)  # (size, samples) -> (fbo, resolve): a resized window asks for many
        self._views = Recent(lambda view: None)  # (camera, size, mesh, depth margin) -> View

    def set_surface(self, painting, height) -> None:
        """Draw another painting and heightfield of the same sizes from now on (a painting as it grows, a
        frame at a time): the textures are rewritten, the programs and meshes kept."""
        painting, height = as_painting(painting), as_height(height)
        if painting.shape != self.painting.shape:
            raise InputError(f"the new painting must be {self.painting.shape[1]}x{self.painting.shape[0]} like the first; "
                             f"got {painting.shape[1]}x{painting.shape[0]}")
        released = self.relief.set_height(height)
        self._no_mipmaps = [t for t in self._no_mipmaps if t not in released]
        self.painting, self.height = painting, height
        self.decal.write(_decal_bytes(painting))
        if self.decal not in self._no_mipmaps:
            self._lazy_mipmaps(self.decal)  # its mipmaps are made again when a view next minifies it

    # ------------------------------------------------------------------ resources
    @property
    def aspect(self) -> float:
        """Width / height of the painting: the plane is ``aspect`` units wide and 1 tall."""
        return self.painting.shape[1] / self.painting.shape[0]

    def program(self, vertex: str, fragment: str, defines: tuple[str, ...]):
        key = (vertex, fragment, tuple(sorted(defines)))
        if key not in self._programs:
            self._programs[key] = build_program(self.ctx, vertex, fragment, key[2])
        return self._programs[key]

    def grid_for(self, settings: RenderSettings) -> int:
        return settings.grid if settings.grid is not None else default_grid(self.height.shape[0])

    def resolved(self, settings: RenderSettings) -> RenderSettings:
        """``settings`` with the grid and output size this renderer draws them at filled in: saved as a
        settings file, they redraw the same picture whatever the painting (``--save-settings``)."""
        return settings.replace(grid=self.grid_for(settings), size=self.output_size(settings))

    def _mesh_key(self, settings: RenderSettings):
        grid = self.grid_for(settings)
        return (settings.mesh, grid if settings.mesh in BUILTIN_MESHES else None)

    def has_mesh(self, settings: RenderSettings) -> bool:
        """Whether the mesh ``settings`` asks for is already on the GPU."""
        return self._mesh_key(settings) in self._meshes

    def build_mesh(self, settings: RenderSettings) -> Mesh:
        """The CPU mesh ``settings`` asks for, without touching OpenGL: safe on another thread (the viewer
        builds a new grid there and hands it to :meth:`add_mesh`, so its window stays responsive)."""
        return build_mesh(settings.mesh, self.grid_for(settings), self.aspect)

    def add_mesh(self, settings: RenderSettings, mesh: Mesh) -> None:
        """Upload ``mesh`` (from :meth:`build_mesh` with the same settings) for later draws."""
        key = self._mesh_key(settings)
        if key not in self._meshes:
            self._meshes.put(key, _GpuMesh(self.ctx, mesh))

    def mesh(self, settings: RenderSettings) -> _GpuMesh:
        return self._meshes.get(self._mesh_key(settings), lambda: _GpuMesh(self.ctx, self.build_mesh(settings)))

    def _lazy_mipmaps(self, tex) -> None:
        """Sample ``tex`` from level 0 until a view minifies it (:meth:`_magnified`): mipmaps cost llvmpipe
        about 0.15 s a 600x400 texture, and a view that shows the painting at its own size or larger never
        reads them (at a level of detail <= 0 OpenGL magnifies, from level 0 alone)."""
        tex.filter = (self._mgl.LINEAR, self._mgl.LINEAR)
        self._no_mipmaps.append(tex)

    def _use_mipmaps(self) -> None:
        for tex in self._no_mipmaps:
            tex.build_mipmaps()
            tex.filter = (self._mgl.LINEAR_MIPMAP_LINEAR, self._mgl.LINEAR)
        self._no_mipmaps = []

    def _magnified(self, settings: RenderSettings, size: tuple[int, int]) -> bool:
        """Whether the view shows every texture at its own size or larger: the straight-down orthographic
        preset on the plane, not zoomed out or turned (a pan moves it whole), at least as many pixels as the painting and
        the heightfield have."""
        c = settings.camera.resolved()
        if not (c.orthographic and c.elevation == 90.0 and c.azimuth == -90.0 and c.zoom >= 1.0
                and settings.mesh == "plane"):
            return False
        (ph, pw), (hh, hw) = self.painting.shape[:2], self.height.shape
        return min(size[0] / pw, size[1] / ph) >= 1.0 and min(size[0] / hw, size[1] / hh) >= 1.0

    @staticmethod
    def flat_equivalent(settings: RenderSettings) -> RenderSettings:
        """Settings that draw ``settings``' picture on the undisplaced two-triangle plane, or ``settings``.

        Looking straight down orthographically at the plane under a directional light, displacement
        moves points only along the view, and neither the per-pixel normal nor the light depends on how
        far: the grid, most of such a view's cost on llvmpipe, changes nothing but float rounding (at
        most 1 level in about 0.1 % of pixels, where the grid's triangle edges were). The displaced
        mesh's own vertex normals (``displacement``), point lights, wireframes and other meshes keep it.
        """
        if not Renderer._flat(settings):
            return settings
        return settings.replace(mode="normal" if settings.pixel_normals else "texture", grid=1)

    @staticmethod
    def _flat(settings: RenderSettings) -> bool:
        """Whether :meth:`flat_equivalent` draws these settings on the two-triangle plane."""
        c = settings.camera.resolved()
        return (c.orthographic and c.elevation == 90.0 and settings.mesh == "plane" and settings.wireframe == "off"
                and isinstance(settings.light, DirectionalLight) and settings.mode != "displacement")

    def edgeless(self, settings: RenderSettings, size: tuple[int, int]) -> bool:
        """Whether the frame shows no edge to smooth: the flat plane (:meth:`flat_equivalent`) covering
        every pixel, its two triangles meeting along a diagonal where both shade each pixel at its
        centre. Multisampling such a frame changes nothing (at most 1 level in a few pixels, the
        resolve's rounding), so it is drawn with one sample: the resolve's first use costs llvmpipe
        about 50 ms in every process, and each multisampled frame more than a single-sampled one."""
        if not self._flat(settings):
            return False
        flat = self.flat_equivalent(settings)
        view = self.view(flat, size)
        (x0, y0, z), (x1, y1, _) = self.mesh(flat).mesh.bounds  # (the undisplaced plane: one z)
        corners = np.array([[x0, y0, z, 1.0], [x1, y0, z, 1.0], [x1, y1, z, 1.0], [x0, y1, z, 1.0]])
        clip = corners @ view.view_proj.T
        quad = clip[:, :2] / clip[:, 3:4]  # the plane's corners in normalised device coordinates, in order
        # every sample of every pixel inside the plane: the frame's corners, 0.1 pixel in (the nearest
        # sample of a 4x pattern lies 1/8 pixel from the pixel's edge), within the convex quad
        inset = 1.0 - 0.2 / np.asarray(size, np.float64)
        frame = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * inset
        edges = np.roll(quad, -1, axis=0) - quad
        rel = frame[:, None, :] - quad[None, :, :]
        cross = edges[None, :, 0] * rel[:, :, 1] - edges[None, :, 1] * rel[:, :, 0]  # (frame corner, edge)
        return bool((cross >= 0).all() or (cross <= 0).all())

    def _target(self, size: tuple[int, int], samples: int):
        def make():
            color = self.ctx.texture(size, 4, samples=samples, internal_format=GL_SRGB8_ALPHA8)
            depth = self.ctx.depth_renderbuffer(size, samples=samples)
            fbo = self.ctx.framebuffer([color], depth)
            resolve = None
            if samples:
                rcol = self.ctx.texture(size, 4, internal_format=GL_SRGB8_ALPHA8)
                resolve = self.ctx.framebuffer([rcol])
            return fbo, resolve

        return self._targets.get((size, samples), make)

    def _release_target(self, target):
        self._bind_default_framebuffer()  # never free the framebuffer that is bound
        for f in target:
            if f is not None:
                for a in f.color_attachments:
                    a.release()
                if f.depth_attachment is not None:
                    f.depth_attachment.release()
                f.release()

    def _bind_default_framebuffer(self):
        bind_default_framebuffer(self.ctx)

    # ------------------------------------------------------------------ drawing
    def output_size(self, settings: RenderSettings) -> tuple[int, int]:
        """Output (width, height): the settings' size, or the painting's own."""
        return settings.size if settings.size is not None else (self.painting.shape[1], self.painting.shape[0])

    def view(self, settings: RenderSettings, size: tuple[int, int]) -> View:
        """The camera framed on the settings' mesh at this output size, kept for the last few cameras
        (framing a perspective one is a search: 1.5 ms a frame, which a moving light need not pay)."""
        gm = self.mesh(settings)
        lo_h, hi_h = self.relief.height_range
        margin = abs(settings.height_scale) * max(abs(lo_h - settings.midlevel), abs(hi_h - settings.midlevel))
        key = (settings.camera, tuple(size), self._mesh_key(settings), margin)
        return self._views.get(key, lambda: frame_camera(settings.camera, *gm.mesh.bounds, size, depth_margin=margin))

    def _surface_defines(self, settings: RenderSettings, view: View) -> tuple[str, ...]:
        d = []
        if settings.displaced:
            d.append("DISPLACED")
        if settings.pixel_normals:
            d.append("PIXEL_NORMALS")
            if settings.normal_filter == "paper":
                d.append("FILTER_PAPER")
        if isinstance(settings.light, PointLight):
            d.append("POINT_LIGHT")
        if view.orthographic:
            d.append("ORTHOGRAPHIC")
        if settings.shading == "normals":
            d.append("SHADING_NORMALS")
        if self._shaded_together(settings):
            d.append("SHADOWS_AND_OCCLUSION")
        else:
            if self._shadowed(settings):
                d.append("SHADOWS" if settings.mesh == "plane" else "SHADOWS_TANGENT")
            if self._occluded(settings):
                d.append("OCCLUSION")
        return tuple(d)

    # ------------------------------------------------------------------ shadows and occlusion
    @staticmethod
    def _shadowed(settings: RenderSettings) -> bool:
        """Shadows are cast by relief: every mode but ``texture``. On the plane the visibility is a texture
        made once (exact); on other meshes the ray is marched per fragment in the tangent frame."""
        return settings.shadows and settings.mode != "texture"

    def _horizon_shadows(self, settings: RenderSettings) -> bool:
        """The plane's shadows from the horizon map: a renderer made for a moving light (``horizons``), a
        directional one."""
        if settings.mesh != "plane" or isinstance(settings.light, PointLight) or not self.horizons:
            return False
        return (self.horizons is True and self.relief.horizons_fit()) or self.relief.horizons_pay(settings)

    @staticmethod
    def _occluded(settings: RenderSettings) -> bool:
        return settings.occlusion and settings.mode != "texture"

    def _shaded_together(self, settings: RenderSettings) -> bool:
        """Shadows and occlusion on the plane: both from one texture (the visibility's pass writes the
        occlusion beside it), one read a fragment instead of two."""
        return self._shadowed(settings) and self._occluded(settings) and settings.mesh == "plane"

    def _common_uniforms(self, prog, settings: RenderSettings, view: View, gm: _GpuMesh):
        set_uniform(prog, "u_view_proj", view.view_proj)
        set_uniform(prog, "u_height", 0)
        set_uniform(prog, "u_height_scale", float(settings.height_scale))
        set_uniform(prog, "u_midlevel", float(settings.midlevel))
        set_uniform(prog, "u_vertex_step", tuple(float(x) for x in gm.mesh.vertex_step))

    def draw(self, settings: RenderSettings, size: tuple[int, int]) -> View:
        """Draw into the framebuffer in use (cleared here); returns the resolved view."""
        mgl, ctx = self._mgl, self.ctx
        # the viewer's GUI leaves blending on (moderngl-window's imgui renderer: enable_only(BLEND)); the
        # slope pass and the surface must not blend, so a frame after the GUI draws as impasto render does
        ctx.disable(mgl.BLEND)
        settings = self.flat_equivalent(settings)
        view = self.view(settings, size)
        gm = self.mesh(settings)
        slope = self.relief.gradient(settings.normal_filter) if settings.pixel_normals else None
        # the passes over the heightfield bind their own textures: made before the surface's are bound
        shaded = settings.wireframe != "only"  # (the surface is drawn)
        visibility = occlusion = shading = None
        if shaded and self._shaded_together(settings):
            shading = self.relief.visibility(settings, horizons=self._horizon_shadows(settings), occlusion=True)
        elif shaded and self._shadowed(settings) and settings.mesh == "plane":
            visibility = self.relief.visibility(settings, horizons=self._horizon_shadows(settings))
        elif shaded and self._occluded(settings):
            occlusion = self.relief.occlusion(settings)
        if self._no_mipmaps and not self._magnified(settings, size):
            self._use_mipmaps()  # before the first draw that minifies: every such view samples them as always
        ctx.enable_direct(GL_FRAMEBUFFER_SRGB)
        bg = tuple(float(c) for c in srgb_to_linear(settings.background))
        ctx.clear(*bg, 1.0, depth=1.0)
        ctx.enable(mgl.DEPTH_TEST)
        ctx.disable(mgl.CULL_FACE)
        ctx.depth_func = "<="
        self.relief.height_texture.use(0)

        surface = None
        if settings.wireframe != "only":
            defines = self._surface_defines(settings, view)
            surface = self.program("surface.vert", "surface.frag", defines)
            self._common_uniforms(surface, settings, view, gm)
            self.decal.use(1)
            set_uniform(surface, "u_decal", 1)
            if slope is not None:  # pixel normals
                slope.use(2)
                set_uniform(surface, "u_gradient", 2)
            if shading is not None:
                shading.use(3)
                set_uniform(surface, "u_shading", 3)
            elif visibility is not None:
                visibility.use(3)
                set_uniform(surface, "u_visibility", 3)
            elif self._shadowed(settings):  # SHADOWS_TANGENT: the ray marched per fragment
                set_uniform(surface, "u_z_max", self.relief.z_max(settings))
                set_uniform(surface, "u_light_radius", float(np.radians(settings.light_size) / 2.0))
                set_uniform(surface, "u_max_steps", _FRAGMENT_SHADOW_STEPS)
            if occlusion is not None:
                occlusion.use(4)
                set_uniform(surface, "u_occlusion", 4)
            for field, uniform in _MATERIAL_UNIFORMS.items():
                set_uniform(surface, uniform, _material_value(getattr(settings.material, field)))
            light = settings.light
            set_uniform(surface, "u_light", tuple(light.position if isinstance(light, PointLight) else light.direction))
            set_uniform(surface, "u_eye", tuple(float(x) for x in (-view.forward if view.orthographic else view.eye)))

        wire_defines = ("DISPLACED",) if settings.displaced else ()
        if settings.wireframe == "off":
            gm.vao(surface).render(mgl.TRIANGLES)
        else:
            wire = self.program("surface.vert", "wire.frag", wire_defines)
            self._common_uniforms(wire, settings, view, gm)
            ctx.polygon_offset = (1.0, 1.0)
            if surface is not None:
                gm.vao(surface).render(mgl.TRIANGLES)
            else:
                target = ctx.fbo
                target.color_mask = (False, False, False, False)
                target.use()  # moderngl applies a framebuffer's colour mask when it is bound
                gm.vao(wire).render(mgl.TRIANGLES)  # depth only: hidden lines stay hidden
                target.color_mask = (True, True, True, True)
                target.use()
            ctx.polygon_offset = (0.0, 0.0)
            luminance = float(np.dot(settings.background, (0.2126, 0.7152, 0.0722)))
            color = (0.9, 0.9, 0.9) if (settings.wireframe == "only" and luminance < 0.5) else (0.005, 0.005, 0.005)
            set_uniform(wire, "u_wire_color", color)
            gm.vao(wire, lines=True).render(mgl.LINES)
        return view

    def render_target(self, settings: RenderSettings):
        """Render into the renderer's own sRGB target and return that (single-sample) framebuffer.

        :meth:`render` reads it back; the viewer copies it to its window, so both show the same pixels.
        """
        if not isinstance(settings, RenderSettings):
            raise InputError(f"settings must be an impasto.RenderSettings; got {type(settings).__name__}")
        size = self.output_size(settings)
        samples = min(int(settings.samples), int(self.ctx.max_samples)) if settings.samples > 1 else 0
        if samples and self.edgeless(settings, size):
            samples = 0  # nothing to smooth
        check_target_size(self.ctx, size, samples)
        clear_errors(self.ctx)  # an earlier failure's error must not be reported as this render's
        try:
            fbo, resolve = self._target(size, samples)
            fbo.use()
            self.draw(settings, size)
        except self._mgl.Error as exc:  # e.g. out of GPU memory: said as impasto's error, the context left clean
            clear_errors(self.ctx)
            self._bind_default_framebuffer()
            raise ImpastoError(f"OpenGL could not draw {size[0]}x{size[1]} at {max(samples, 1)} samples: {exc}") from None
        if resolve is not None:
            self.ctx.copy_framebuffer(resolve, fbo)
            fbo = resolve
        return fbo

    def render(self, settings: RenderSettings | None = None) -> np.ndarray:
        """Render to an array ``uint8 (H, W, 3)``, sRGB, row 0 at the top."""
        settings = settings if settings is not None else RenderSettings()
        fbo = self.render_target(settings)
        size = fbo.size
        data = fbo.read(components=3, alignment=1)
        error = self.ctx.error
        if error != "GL_NO_ERROR":
            clear_errors(self.ctx)
            raise ImpastoError(f"OpenGL reported {error} while rendering")
        img = np.frombuffer(data, dtype=np.uint8).reshape(size[1], size[0], 3)
        return np.ascontiguousarray(img[::-1])

    def release(self):
        """Free the GPU resources (the context itself is shared and stays)."""
        for cache in (self._meshes, self._targets):
            cache.clear()
        self.relief.release()
        for p in self._programs.values():
            p.release()
        self.decal.release()
        self._programs = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
