"""Shader composition, readable compile errors, the OpenGL import boundary and the no-context error."""

import subprocess
import sys

import pytest

from impasto import GLUnavailableError, ShaderError
from impasto.gl import programs


def test_import_impasto_does_not_need_opengl():
    code = "import sys, impasto, impasto.heightfield, impasto.io; print('moderngl' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_compose_injects_defines_after_version_and_resolves_includes():
    src, origin = programs.compose("surface.frag", ("PIXEL_NORMALS", "ORTHOGRAPHIC"))
    lines = src.splitlines()
    assert lines[0].startswith("#version 330")
    assert lines[1:3] == ["#define PIXEL_NORMALS 1", "#define ORTHOGRAPHIC 1"]
    assert "#include" not in src and "vec3 blinn_phong(" in src and "vec3 height_normal(" in src
    files = list(dict.fromkeys(f for f, _ in origin))
    assert files == ["surface.frag", "include/height_normal.glsl", "include/blinn_phong.glsl", "include/srgb.glsl"]
    assert len(origin) == len(lines)
    k = next(i for i, line in enumerate(lines) if "vec3 blinn_phong(" in line)
    assert origin[k][0] == "include/blinn_phong.glsl" and "vec3 blinn_phong(" in programs.shader_source(origin[k][0]).splitlines()[origin[k][1] - 1]
    with pytest.raises(ShaderError, match="upper-case identifier"):
        programs.compose("surface.frag", ("x = 1; //",))


def test_compile_error_names_the_file_line_and_source(gl, monkeypatch):
    real = programs.shader_source

    def broken(name):
        text = real(name)
        if name == "include/blinn_phong.glsl":
            text = text.replace("float diffuse = max(n_dot_l, 0.0);", "float diffuse = max(n_dot_l, 0.0) + undefined_thing;")
        return text

    monkeypatch.setattr(programs, "shader_source", broken)
    with pytest.raises(ShaderError) as info:
        programs.build_program(gl, "surface.vert", "surface.frag", ())
    message = str(info.value)
    assert "include/blinn_phong.glsl:16" in message
    assert "undefined_thing" in message


def test_no_context_says_what_to_install(monkeypatch):
    import moderngl

    from impasto.gl import context

    def fail(*args, **kwargs):
        raise Exception("cannot open display")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(GLUnavailableError, match="apt-get install libegl1"):
        context.create_context()
