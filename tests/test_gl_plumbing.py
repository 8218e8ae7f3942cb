"""Shader composition, readable compile errors, the OpenGL import boundary and the no-context error."""

import subprocess
import sys

import pytest

from impasto import GLUnavailableError, ShaderError
from impasto.gl import programs
from impasto.heightfield import HORIZON_NEAR


def test_import_impasto_does_not_need_opengl():
    code = "import sys, impasto, impasto.heightfield, impasto.io; print('moderngl' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_painting_needs_no_scipy():
    # scipy.ndimage costs about a second to import: the painter's blur is its own (bit for bit scipy's)
    code = ("import sys, numpy as np, impasto; impasto.paint(np.full((12, 16, 3), 90, np.uint8)); "
            "print(any(m.startswith('scipy') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_compose_injects_defines_after_version_and_resolves_includes():
    src, origin = programs.compose("surface.frag", ("PIXEL_NORMALS", "ORTHOGRAPHIC"))
    lines = src.splitlines()
    assert lines[0].startswith("#version 330")
    assert lines[1:3] == ["#define PIXEL_NORMALS 1", "#define ORTHOGRAPHIC 1"]
    assert "#include" not in src and "vec3 blinn_phong_shadowed(" in src and "vec3 impasto_height_normal(" in src
    files = list(dict.fromkeys(f for f, _ in origin))
    assert files == ["surface.frag", "include/impasto.glsl", "include/blinn_phong.glsl"]
    assert len(origin) == len(lines)
    k = next(i for i, line in enumerate(lines) if "vec3 blinn_phong_shadowed(" in line)
    assert origin[k][0] == "include/blinn_phong.glsl"
    assert "vec3 blinn_phong_shadowed(" in programs.shader_source(origin[k][0]).splitlines()[origin[k][1] - 1]
    with pytest.raises(ShaderError, match="upper-case identifier"):
        programs.compose("surface.frag", ("x = 1; //",))
    # a define with a value is compiled in as it is given; one that would end its line is refused
    src, _ = programs.compose("surface.frag", ("TABLE vec3[2](vec3(1.0, -2.5e-05, 0.0), vec3(0.0))", "ORTHOGRAPHIC"))
    assert src.splitlines()[1:3] == ["#define TABLE vec3[2](vec3(1.0, -2.5e-05, 0.0), vec3(0.0))", "#define ORTHOGRAPHIC 1"]
    for bad in ("TABLE 1\n#error", "TABLE 1; //", ""):
        with pytest.raises(ShaderError, match="upper-case identifier"):
            programs.compose("surface.frag", (bad,))


def test_compile_error_names_the_file_line_and_source(gl, monkeypatch):
    real = programs.shader_source

    def broken(name):
        text = real(name)
        if name == "include/impasto.glsl":
            text = text.replace("    float spec = 0.0;", "    float spec = undefined_thing;")
        return text

    monkeypatch.setattr(programs, "shader_source", broken)
    with pytest.raises(ShaderError) as info:
        programs.build_program(gl, "surface.vert", "surface.frag", ())
    message = str(info.value)
    assert "include/impasto.glsl:75" in message
    assert "undefined_thing" in message


def test_a_compute_shader_s_errors_name_the_file_line_and_uniform(gl, monkeypatch):
    if gl.version_code < 430:
        pytest.skip("no compute shaders in this context")
    near = (f"NEAR {HORIZON_NEAR}",)  # (the define the renderer builds it with)
    sweep = programs.ComputePass(gl, "horizons.comp", near)
    try:
        with pytest.raises(ShaderError, match="horizons.comp declares no uniform 'u_heights'"):
            sweep.run((1, 1), u_heights=1.0)
    finally:
        sweep.release()
    real = programs.shader_source
    monkeypatch.setattr(programs, "shader_source",
                        lambda name: real(name).replace("--n;", "--n + undefined_thing;") if name == "horizons.comp" else real(name))
    with pytest.raises(ShaderError) as info:
        programs.ComputePass(gl, "horizons.comp", near)
    line = 1 + real("horizons.comp").splitlines().index(next(t for t in real("horizons.comp").splitlines() if "--n;" in t))
    assert f"horizons.comp:{line}" in str(info.value) and "undefined_thing" in str(info.value)


def test_no_context_says_what_to_install(monkeypatch):
    import moderngl

    from impasto.gl import context

    def fail(*args, **kwargs):
        raise Exception("cannot open display")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(GLUnavailableError, match="apt-get install libegl1"):
        context.create_context()


def test_glsl_library_works_standalone(gl, tmp_path):
    """impasto.glsl in someone else's program: no impasto composer, its own #version and main()."""
    import numpy as np

    from impasto.cli import main

    assert main(["glsl", "-o", str(tmp_path / "impasto.glsl")]) == 0
    lib = (tmp_path / "impasto.glsl").read_text()
    code = "\n".join(line.split("//")[0] for line in lib.splitlines())
    assert "#version" not in code and "uniform " not in code and " in " not in code  # functions only
    vs = "#version 330\n" + lib + """
in vec2 pos;
uniform sampler2D heights;
out vec2 uv;
void main() {
    uv = pos * 0.5 + 0.5;
    vec3 p = impasto_displace(vec3(pos, 0.0), vec3(0.0, 0.0, 1.0), textureLod(heights, uv, 0.0).r, 0.5, 0.5);
    gl_Position = vec4(p.xy, 0.0, 1.0);
}"""
    fs = "#version 330\n" + lib + """
in vec2 uv;
uniform sampler2D heights;
out vec4 color;
void main() {
    ivec2 t = ivec2(uv * vec2(textureSize(heights, 0)));
    vec3 n = impasto_height_normal(vec3(0, 0, 1), vec3(1, 0, 0), vec3(0, 1, 0), impasto_slope_central(heights, t), 0.5);
    vec3 l = normalize(vec3(0.0, 0.6, 0.8));
    vec3 rgb = impasto_blinn_phong(n, l, vec3(0, 0, 1), vec3(0.5), 0.0, vec3(1.0), vec3(0.0), 32.0, 1.0);
    color = vec4(rgb, 1.0);
}"""
    prog = gl.program(vertex_shader=vs, fragment_shader=fs)
    rows = 16
    ramp = np.repeat(((np.arange(rows)[::-1] + 0.5) / rows)[:, None], rows, axis=1).astype("f4")  # rises up: dh/dv = 1
    tex = gl.texture((rows, rows), 1, np.ascontiguousarray(ramp[::-1]).tobytes(), dtype="f4")
    tex.use(0)
    prog["heights"].value = 0
    target = gl.texture((8, 8), 4, dtype="f4")
    fbo = gl.framebuffer([target])
    fbo.use()
    vbo = gl.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
    vao = gl.vertex_array(prog, [(vbo, "2f", "pos")])
    vao.render(mode=gl.TRIANGLE_STRIP)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), "f4").reshape(8, 8, 4)
    n = np.array([0.0, -0.5, 1.0]) / np.sqrt(1.25)  # normalize(-s dh/du, -s dh/dv, 1) with s = 0.5, dh/dv = 1
    expect = 0.5 * max(n @ np.array([0.0, 0.6, 0.8]), 0.0)
    assert np.allclose(out[2:-2, 2:-2, :3], expect, atol=1e-4)  # inside: away from the clamped edges
    for obj in (vao, vbo, fbo, target, tex, prog):
        obj.release()
    from impasto.gl.context import bind_default_framebuffer

    bind_default_framebuffer(gl)


def test_a_misspelt_uniform_fails_and_a_dropped_one_is_skipped(gl):
    from impasto.errors import ShaderError
    from impasto.gl.programs import build_program, set_uniform

    prog = build_program(gl, "surface.vert", "surface.frag", ())  # no PIXEL_NORMALS: u_gradient is unused
    try:
        assert "u_gradient" in prog.extra["uniforms"] and "u_gradient" not in prog
        set_uniform(prog, "u_gradient", 2)  # declared, dropped by the linker: nothing to set, no error
        set_uniform(prog, "u_shininess", 12.0)
        assert prog["u_shininess"].value == 12.0
        with pytest.raises(ShaderError, match="declares no uniform 'u_shininness'"):
            set_uniform(prog, "u_shininness", 12.0)
    finally:
        prog.release()


_SIGNAL_IN_HELPER = """
import signal, sys
import _moderngl
from impasto.gl.context import get_context
from impasto.gl.programs import build_program

ctx = get_context()
sig = getattr(signal, sys.argv[1])
if sig != signal.SIGINT:
    def stop(signum, frame):
        raise SystemExit(100 + signum)
    signal.signal(sig, stop)
real = _moderngl.make_uniform

def make_uniform(*args):  # the signal lands while moderngl's C code is in its Python helper
    signal.raise_signal(sig)
    return real(*args)

_moderngl.make_uniform = make_uniform
try:
    build_program(ctx, "surface.vert", "surface.frag")
except KeyboardInterrupt:
    sys.exit(3)
print("not interrupted")
"""


@pytest.mark.parametrize("name, code", [("SIGINT", 3), ("SIGTERM", 100 + 15)])
def test_a_stop_signal_while_moderngl_builds_a_program_stops_it_without_a_crash(gl, name, code):
    # moderngl does not check what its Python helpers return: an exception raised in one (Python runs
    # signal handlers between any two bytecodes) was a SIGSEGV. The handler now runs once the build is done.
    out = subprocess.run([sys.executable, "-c", _SIGNAL_IN_HELPER, name], capture_output=True, text=True, timeout=120)
    assert out.returncode == code, (out.returncode, out.stdout, out.stderr)
    assert "not interrupted" not in out.stdout and "Fatal" not in out.stderr


def test_signals_deferred_restores_the_handlers_and_raises_what_came_once_each():
    import signal

    from impasto.gl.context import signals_deferred

    seen = []
    before = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    try:
        with signals_deferred():
            signal.raise_signal(signal.SIGTERM)
            signal.raise_signal(signal.SIGTERM)
            assert seen == []
        assert seen == [signal.SIGTERM]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        with signals_deferred():
            pass
        assert seen == [signal.SIGTERM] and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGTERM, before)
