"""The README and docs/: every picture they show is the one tools/pictures.py made from the code as it is
now, and every picture in docs/ is shown somewhere; the README stays a page a newcomer reads."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import pictures  # noqa: E402


def _shown() -> set[str]:
    """The docs/ pictures that the README and the docs pages show."""
    names = set()
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)\s]+\.png)\)", page.read_text(encoding="utf-8")):
            names.add(Path(target).name)
    return names


def test_every_picture_is_made_from_the_code_as_it_is():
    stale = pictures.stale()
    assert not stale, f"stale pictures in docs/ ({', '.join(stale)}): run python tools/pictures.py and look at them"


def test_every_picture_shown_is_made_by_the_script_and_every_one_made_is_shown():
    made = set(pictures.PICTURES)
    assert _shown() <= made, _shown() - made
    assert made == _shown(), made ^ _shown()
    assert {p.name for p in (ROOT / "docs").glob("*.png")} == made  # no picture left behind that nothing remakes


def test_the_record_notices_a_change_of_code_but_not_of_a_comment(tmp_path, monkeypatch):
    source = tmp_path / "src" / "mod.py"
    source.parent.mkdir()
    source.write_text('"""Doc."""\n\ndef f(x):\n    return x + 1  # one\n')
    monkeypatch.setattr(pictures, "ROOT", tmp_path)
    monkeypatch.setitem(pictures.PICTURES, "x.png", ["src/*.py"])
    before = pictures.inputs_hash("x.png")
    source.write_text('"""Another doc."""\n\n\ndef f(x):\n    """Adds one."""\n    return x + 1  # two\n')
    assert pictures.inputs_hash("x.png") == before
    source.write_text('def f(x):\n    return x + 2\n')
    assert pictures.inputs_hash("x.png") != before


def test_the_readme_is_short_and_speaks_of_the_project_alone():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    for page in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]:
        words = re.findall(r"\b(?:issue \d+|this task|sessions?|lent)\b", page.read_text(encoding="utf-8"), re.I)
        assert not words, (page.name, words)


def test_the_painter_page_states_the_compositing_the_painter_records():
    """docs/painter.md shows the two rules params.json records (impasto.painter.params), word for word."""
    from impasto.painter.params import COLOUR_OVER, COMPOSITING, HEIGHT_OVER

    page = (ROOT / "docs" / "painter.md").read_text(encoding="utf-8")
    shown = {line.strip() for line in page.splitlines() if "<-" in line}
    assert shown == {COLOUR_OVER, HEIGHT_OVER}
    assert COLOUR_OVER in COMPOSITING and HEIGHT_OVER in COMPOSITING
