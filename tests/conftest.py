"""Shared fixtures. GL tests run on Mesa's llvmpipe through EGL; they skip (with the reason) only
outside CI when no context can be made, and fail in CI."""

import os

import numpy as np
import pytest


@pytest.fixture(scope="session")
def gl_context():
    from impasto.errors import GLUnavailableError
    from impasto.gl import get_context

    try:
        return get_context()
    except GLUnavailableError as exc:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"no OpenGL context: {exc}")


@pytest.fixture
def gl(gl_context):
    """The context, with the GL error state checked clean before and after the test."""
    assert gl_context.error == "GL_NO_ERROR"
    yield gl_context
    assert gl_context.error == "GL_NO_ERROR"


@pytest.fixture
def renderer(gl):
    """``make(painting, height)`` -> an :class:`impasto.gl.Renderer`, all released after the test."""
    from impasto.gl import Renderer

    made = []

    def make(painting, height):
        r = Renderer(painting, height)
        made.append(r)
        return r

    yield make
    for r in made:
        r.release()


def srgb_encode(x):
    x = np.asarray(x, dtype=np.float64)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(np.maximum(x, 0), 1 / 2.4) - 0.055)


def srgb_decode(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def sine_height(rows=96, cols=128, periods=(2.0, 3.0), amplitude=0.5):
    """h = 0.5 + A sin(2 pi px u) sin(2 pi py v) at texel centres (row 0 at the top, v up).

    Returns h and its analytic slopes dh/du, dh/dv per texture-coordinate unit, all (rows, cols).
    """
    v = 1.0 - (np.arange(rows) + 0.5) / rows  # texture v of each row (row 0 at the top)
    u = (np.arange(cols) + 0.5) / cols
    U, V = np.meshgrid(u, v)
    kx, ky = 2 * np.pi * periods[0], 2 * np.pi * periods[1]
    h = 0.5 + amplitude * np.sin(kx * U) * np.sin(ky * V)
    dh_du = amplitude * kx * np.cos(kx * U) * np.sin(ky * V)
    dh_dv = amplitude * ky * np.sin(kx * U) * np.cos(ky * V)
    return h, dh_du, dh_dv


def angle_deg(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))


# ---------------------------------------------------------------- robustness tally
#: (suite, cases, outcome) lines that the robustness tests report, printed in the test summary.
ROBUSTNESS_TALLY: list[tuple[str, int, str]] = []


#: outcomes of the tests in tests/robustness, by file: each test there is one hostile case (or a suite of them)
ROBUSTNESS_OUTCOMES: dict[str, dict[str, int]] = {}


def pytest_runtest_logreport(report):
    if "robustness/" not in report.nodeid:
        return
    if report.when == "call" or (report.when == "setup" and not report.passed):
        counts = ROBUSTNESS_OUTCOMES.setdefault(report.nodeid.split("::")[0].split("/")[-1], {})
        counts[report.outcome] = counts.get(report.outcome, 0) + 1


def pytest_terminal_summary(terminalreporter):
    if not ROBUSTNESS_TALLY and not ROBUSTNESS_OUTCOMES:
        return
    terminalreporter.section("robustness")
    for name, counts in sorted(ROBUSTNESS_OUTCOMES.items()):
        outcome = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
        terminalreporter.write_line(f"{name:<44} {sum(counts.values()):>5} tests  {outcome}")
    for suite, cases, outcome in ROBUSTNESS_TALLY:
        terminalreporter.write_line(f"{suite:<44} {cases:>5} cases  {outcome}")
    tests = sum(sum(c.values()) for c in ROBUSTNESS_OUTCOMES.values())
    cases = sum(c for _, c, _ in ROBUSTNESS_TALLY)
    terminalreporter.write_line(f"robustness in all: {tests} tests, {cases} of them cases of the fuzz and signal suites above")


@pytest.fixture
def tally():
    """``tally(suite, cases, outcome)``: report a robustness suite's count in the test summary."""

    def record(suite: str, cases: int, outcome: str) -> None:
        ROBUSTNESS_TALLY.append((suite, int(cases), outcome))

    return record
