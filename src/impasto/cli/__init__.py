"""The ``impasto`` command line: parses, calls the Python API, reports. ``main(argv)`` is testable in-process.

:mod:`~impasto.cli.parser` holds every command's options, :mod:`~impasto.cli.commands` their handlers,
:mod:`~impasto.cli.run` the running of one command line (errors, stop signals), and
:mod:`~impasto.cli.batch` ``impasto batch``, which runs the single commands on Dask workers.
"""

from __future__ import annotations

from .commands import COMMANDS
from .parser import build_parser
from .run import run

__all__ = ["main", "build_parser"]


def main(argv=None) -> int:
    """``impasto ARGV...``: every command, ``batch`` included; returns the exit status."""
    return run(argv, {**COMMANDS, "batch": _batch})


def _batch(args) -> int:
    """``impasto batch``, imported when it runs (it alone needs Dask's company: sockets, hashes, CSV)."""
    from .batch import cmd_batch

    return cmd_batch(args)
