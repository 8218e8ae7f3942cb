"""Shared fixtures. GL tests run on Mesa's llvmpipe through EGL; they skip (with the reason) only
outside CI when no context can be made, and fail in CI."""

import os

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
    """``make(painting, height, **options)`` -> an :class:`impasto.gl.Renderer`, all released after the test."""
    from impasto.gl import Renderer

    made = []

    def make(painting, height, **options):
        r = Renderer(painting, height, **options)
        made.append(r)
        return r

    yield make
    for r in made:
        r.release()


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
