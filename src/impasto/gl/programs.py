"""Shader programs from the package's ``.glsl`` files.

A source file may contain lines ``#include "name.glsl"`` (resolved in ``shaders/include``, one level,
each file at most once); ``#define`` lines for the requested permutation go right after ``#version``: a
define ``NAME`` is ``#define NAME 1``, a define ``NAME text`` is ``#define NAME text`` (a constant the
program is compiled with, such as a table of offsets: a shader compiler unrolls what it reads of it; or
statements made for it, such as a pass's reads at constant offsets).
a map from composed lines back to files keeps compiler messages pointing at the real file and line, and
a failed compile raises :class:`~impasto.errors.ShaderError` naming the file, the line and its source.
"""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources

import numpy as np

from ..errors import ShaderError
from .context import signals_deferred

__all__ = ["shader_source", "compose", "build_program", "set_uniform", "declared_uniforms", "FullscreenPass", "ComputePass",
           "glsl_library", "glsl_es", "GLSL_ES_HEADER"]

#: What a shader for OpenGL 3.3 starts with as GLSL ES 3.00 (WebGL2): the version, and the precision ES
#: asks of floats, integers and samplers (highp: what desktop OpenGL computes in).
GLSL_ES_HEADER = ("#version 300 es", "precision highp float;", "precision highp int;", "precision highp sampler2D;",
                  "precision highp sampler2DArray;")

_UNIFORM = re.compile(r"^\s*uniform\s+(?:(?:lowp|mediump|highp)\s+)?\w+\s+(\w+)", re.MULTILINE)
_INCLUDE = re.compile(r'^\s*#include\s+"([A-Za-z0-9_./-]+)"\s*$')
_DEFINE = re.compile(r"^(?!.*(?://|/\*))[A-Z][A-Z0-9_]*(?: [-+*/().,;=\[\]\w ]+)?$")  # (no comment: it would end the line)


def glsl_library() -> str:
    """The text of ``impasto.glsl``: the paper's displacement, normal-from-height and Blinn-Phong as a
    standalone GLSL library (functions only; paste or include it in any GLSL 3.30+ program)."""
    return shader_source("include/impasto.glsl")


@lru_cache(maxsize=None)
def shader_source(name: str) -> str:
    """The text of ``shaders/<name>`` from the package."""
    path = resources.files("impasto").joinpath("shaders", *name.split("/"))
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ShaderError(f"shader file {name!r} is not in the impasto package") from None


def compose(name: str, defines: tuple[str, ...] = ()) -> tuple[str, list[tuple[str, int]]]:
    """Resolve includes and inject defines (``NAME``, or ``NAME text`` for a define with a value).

    Returns the source and, for each of its lines, the ``(file, line)`` it came from (injected
    ``#define`` lines map to line 1 of ``name``). Drivers differ in how they honour ``#line`` source
    numbers (Mesa reports string 0 whatever it is told), so the map is kept here instead.
    """
    for d in defines:
        if not _DEFINE.match(d):
            raise ShaderError(f"shader define {d[:80]!r} is not an upper-case identifier (with, after a space, "
                              "a value of numbers, names, brackets, = and ;, and no comment)")
    lines = shader_source(name).splitlines()
    if not lines or not lines[0].startswith("#version"):
        raise ShaderError(f"shader file {name!r} must start with #version")
    out = [lines[0]] + [f"#define {d}" if " " in d else f"#define {d} 1" for d in defines]
    origin = [(name, 1)] * len(out)
    included: list[str] = []
    for number, line in enumerate(lines[1:], start=2):
        m = _INCLUDE.match(line)
        if not m:
            if line.lstrip().startswith("#include"):
                raise ShaderError(f"{name}:{number}: malformed #include line {line.strip()!r}; write #include \"file.glsl\"")
            out.append(line)
            origin.append((name, number))
            continue
        inc = "include/" + m.group(1)
        if inc in included:
            raise ShaderError(f"{name}:{number}: {m.group(1)!r} is included twice")
        text = shader_source(inc)
        if "#include" in text:
            raise ShaderError(f"{inc}: nested #include is not supported")
        included.append(inc)
        for k, inc_line in enumerate(text.splitlines(), start=1):
            out.append(inc_line)
            origin.append((inc, k))
    return "\n".join(out) + "\n", origin


def glsl_es(name: str) -> str:
    """``shaders/<name>`` composed (:func:`compose`, no defines) as GLSL ES 3.00 for WebGL2: its
    ``#version 330`` line becomes :data:`GLSL_ES_HEADER`; the rest is the same source (written in the
    common subset of GLSL 3.30 and ES 3.00). A page injects its defines after the header, one
    ``#define NAME 1`` line each, as :func:`compose` does. Compute shaders have no ES 3.00 form."""
    source, _ = compose(name)
    first, rest = source.split("\n", 1)
    if first.strip() != "#version 330":
        raise ShaderError(f"shader file {name!r} is GLSL {first.split()[-1]}; only #version 330 shaders have a GLSL ES 3.00 form")
    return "\n".join(GLSL_ES_HEADER) + "\n" + rest


_MESA_LOCATION = re.compile(r"(\d+):(\d+)\((\d+)\)")


def _readable(message: str, parts: dict[str, list[tuple[str, int]]]) -> str:
    """Rewrite ``0:12(5): error`` into ``include/blinn_phong.glsl:14: error`` and the source line.

    moderngl heads each stage's log with ``vertex_shader`` or ``fragment_shader``; ``parts`` maps
    those names to the origin of each composed line.
    """
    lines = []
    origin = next(iter(parts.values()), [])
    for raw in str(message).splitlines():
        if raw.strip() in parts:
            origin = parts[raw.strip()]
        m = _MESA_LOCATION.search(raw)
        if m and 0 < int(m.group(2)) <= len(origin):
            fname, line = origin[int(m.group(2)) - 1]
            try:
                text = shader_source(fname).splitlines()[line - 1].strip()
            except IndexError:
                text = ""
            raw = f"{fname}:{line}: {raw[m.end():].lstrip(': ')}" + (f"\n    {text}" if text else "")
        lines.append(raw)
    return "\n".join(lines)


def build_program(ctx, vertex: str, fragment: str, defines: tuple[str, ...] = ()):
    """Compile and link ``shaders/<vertex>`` and ``shaders/<fragment>`` with ``defines``."""
    vs = compose(vertex, defines)
    fs = compose(fragment, defines)
    try:
        with signals_deferred():  # moderngl crashes on an exception raised while it builds the program
            program = ctx.program(vertex_shader=vs[0], fragment_shader=fs[0])
    except Exception as exc:  # moderngl raises plain Error with the driver's log
        detail = _readable(str(exc), {"vertex_shader": vs[1], "fragment_shader": fs[1]})
        raise ShaderError(f"shader program {vertex} + {fragment} {list(defines)} failed to build:\n{detail}") from None
    program.extra = {"name": f"{vertex} + {fragment}", "uniforms": declared_uniforms(vs[0]) | declared_uniforms(fs[0])}
    return program


def declared_uniforms(source: str) -> frozenset[str]:
    """The names of the uniforms a GLSL source declares (whether or not the linker keeps them)."""
    return frozenset(_UNIFORM.findall(source))


def set_uniform(program, name: str, value) -> None:
    """Set uniform ``name`` of a program made by :func:`build_program`: a (4, 4) array as a matrix (NumPy's
    rows become GLSL's columns), anything else as its value. A uniform the shaders declare but the linker
    dropped (unused in this permutation) is skipped; one they do not declare at all is a
    :class:`~impasto.errors.ShaderError`, so a misspelt name fails instead of being ignored."""
    declared = program.extra["uniforms"]
    if name not in declared:
        raise ShaderError(f"{program.extra['name']} declares no uniform {name!r}; it declares {', '.join(sorted(declared))}")
    if name not in program:
        return
    if isinstance(value, np.ndarray) and value.shape == (4, 4):
        program[name].write(value.T.astype("f4").tobytes())
    else:
        program[name].value = value


class FullscreenPass:
    """One triangle over the viewport with ``shaders/<fragment>`` (``fullscreen.vert``, no vertex buffer):
    the renderer's slope pass and the viewer's present pass."""

    def __init__(self, ctx, fragment: str, defines: tuple[str, ...] = ()):
        self.ctx = ctx
        self.program = build_program(ctx, "fullscreen.vert", fragment, defines)
        self.vao = ctx.vertex_array(self.program, [])

    def draw(self, textures: dict | None = None, **uniforms) -> None:
        """Draw into the framebuffer and viewport in use, without depth test or blending; ``textures`` maps
        sampler names to textures (bound to units 0, 1, ... in order), ``uniforms`` are set by name."""
        import moderngl

        for unit, (name, tex) in enumerate((textures or {}).items()):
            tex.use(unit)
            set_uniform(self.program, name, unit)
        for name, value in uniforms.items():
            set_uniform(self.program, name, value)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        self.vao.release()
        self.program.release()


class ComputePass:
    """A compute shader ``shaders/<name>`` (OpenGL 4.3), dispatched over workgroups."""

    def __init__(self, ctx, name: str, defines: tuple[str, ...] = ()):
        self.ctx, self.name = ctx, name
        source, origin = compose(name, defines)
        try:
            with signals_deferred():
                self.shader = ctx.compute_shader(source)
        except Exception as exc:
            detail = _readable(str(exc), {"compute_shader": origin})
            raise ShaderError(f"compute shader {name} {list(defines)} failed to build:\n{detail}") from None
        self.uniforms = declared_uniforms(source)

    def run(self, groups: tuple[int, int], textures: dict | None = None, images: dict | None = None, **uniforms) -> None:
        """Dispatch ``groups`` (x, y) workgroups: ``textures`` maps sampler names to textures (units 0, 1, ...),
        ``images`` image units to ``(texture, read, write)``, ``uniforms`` are set by name (a name the shader
        does not declare is a :class:`~impasto.errors.ShaderError`). Image writes are visible to the next pass."""
        for unit, (name, tex) in enumerate((textures or {}).items()):
            tex.use(unit)
            uniforms[name] = unit
        for unit, (tex, read, write) in (images or {}).items():
            tex.bind_to_image(unit, read=read, write=write)
        for name, value in uniforms.items():
            if name not in self.uniforms:
                raise ShaderError(f"{self.name} declares no uniform {name!r}; it declares {', '.join(sorted(self.uniforms))}")
            if self.shader.get(name, None) is not None:
                self.shader[name] = value
        self.shader.run(group_x=groups[0], group_y=groups[1])
        self.ctx.memory_barrier()

    def release(self) -> None:
        self.shader.release()
