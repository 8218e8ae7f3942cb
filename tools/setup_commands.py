"""The README's two set-up commands, read from its "Set up on a fresh machine" section, so that what
CI runs and what the tests try is what a newcomer copies.

    python3 tools/setup_commands.py demo    # prints the command that installs and runs the demo
    python3 tools/setup_commands.py test    # prints the command that installs the test dependencies and tests
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION = "## Set up on a fresh machine"


def setup_commands(readme: Path = README) -> dict[str, str]:
    """``{"demo": ..., "test": ...}``: the section's two code blocks, in that order."""
    text = readme.read_text(encoding="utf-8")
    if SECTION not in text:
        raise SystemExit(f"{readme} has no section {SECTION!r}")
    section = text.split(SECTION, 1)[1].split("\n## ", 1)[0]
    blocks = [b.strip() for b in re.findall(r"```\n(.*?)\n```", section, re.S)]
    if len(blocks) != 2 or any("\n" in b for b in blocks):
        raise SystemExit(f"{readme}'s {SECTION!r} must hold exactly two one-line commands; it holds {blocks}")
    return dict(zip(("demo", "test"), blocks))


if __name__ == "__main__":
    if sys.argv[1:] not in (["demo"], ["test"]):
        raise SystemExit(__doc__)
    print(setup_commands()[sys.argv[1]])
