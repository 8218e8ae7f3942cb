"""The README's first set-up command, verbatim, on a copy of the repository, with a Python that has no
pip of its own (as Debian's and Ubuntu's python3 without python3-pip; their pip, where there is one,
refuses to install into the system: PEP 668). The second command is what .ci/run runs, word for word."""

import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from setup_commands import setup_commands  # noqa: E402


def _tracked_copy(dest: Path) -> None:
    """The files git tracks, as they are in the working tree: what a clone of this commit holds."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: the files a clone would hold are not known")
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in filter(None, listed.decode().split("\0")):
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def test_the_readme_sets_up_and_runs_the_demo_verbatim_without_a_system_pip(tmp_path):
    repo = tmp_path / "impasto"
    _tracked_copy(repo)
    base = tmp_path / "python"
    venv.create(base, with_pip=False, symlinks=True)  # python3 with venv but no pip, as a stock Debian has
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PIP_", "PYTHON", "VIRTUAL_ENV", "CONDA"))}
    env["PATH"] = f"{base / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    naive = subprocess.run("python3 -m pip install .", shell=True, cwd=repo, env=env, capture_output=True, text=True)
    assert naive.returncode != 0 and "No module named pip" in naive.stderr  # the bare install does not work here
    command = setup_commands(ROOT / "README.md")["demo"]
    assert command.startswith("python3 -m venv ")
    done = subprocess.run(command, shell=True, cwd=repo, env=env, capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, (done.stdout[-3000:], done.stderr[-3000:])
    demo = repo / "impasto-demo"
    for name in ("painting.png", "height.png", "preview.png", "render_oblique.png", "fig4.png", "light_sweep.gif", "page.html"):
        assert (demo / name).is_file() and (demo / name).stat().st_size > 1000, name
    assert f"wrote 18 files to {demo.resolve()}" in done.stdout


def test_ci_runs_the_readmes_test_command_as_written():
    commands = setup_commands(ROOT / "README.md")
    assert commands["test"].startswith("python3 -m venv .venv && ") and "pytest -q tests" in commands["test"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'test_command=$(python3 tools/setup_commands.py test)' in ci and 'bash -c "$test_command"' in ci
