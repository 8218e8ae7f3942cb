"""The ``impasto`` command line: parses, calls the Python API, reports. ``main(argv)`` is testable in-process."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading

from ..errors import ImpastoError
from .commands import COMMANDS
from .parser import _as_options, _value_options, build_parser, join_negative_values

__all__ = ["main", "build_parser"]


class _Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the process is so that every output is cleaned up as for Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _interrupt_handled() -> None:
    """Tell CPython the KeyboardInterrupt was handled. One that passed through ``exec`` of a string on its
    way here (dataclasses build their methods so, when a module is imported mid-command) leaves the
    interpreter's mark of an unhandled Ctrl-C set although this function caught it; under ``python -m`` or
    ``-c`` the interpreter then kills itself with SIGINT at exit instead of exiting with main's status.
    Evaluating a string clears the mark (CPython resets it before every such evaluation)."""
    exec("pass")


def _raise_terminated(signum, frame):
    raise _Terminated(signum)


@contextlib.contextmanager
def _signals_interrupt():
    """SIGTERM and SIGHUP interrupt the command like Ctrl-C (outputs cleaned up); restored afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None:
            previous[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)




def main(argv=None) -> int:
    parser = build_parser()
    argv = join_negative_values(list(sys.argv[1:] if argv is None else argv), _value_options(parser))
    args, extra = parser.parse_known_args(argv)
    if args.command is None:
        if extra:
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        parser.print_help()
        return 2
    if args.command == "batch":
        args.job_options, extra = extra, []  # the rest goes to each item's command
    if extra:  # the subcommand's usage, not the top level's
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    handler = COMMANDS[args.command]
    try:
        with _signals_interrupt():
            return handler(args)
    except ImpastoError as exc:
        print(f"impasto {args.command}: error: {_as_options(str(exc), parser, args.command, argv)}", file=sys.stderr)
        return 1
    except _Terminated as exc:
        _interrupt_handled()
        print(f"impasto {args.command}: stopped by {signal.Signals(exc.signum).name}; nothing was written", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        _interrupt_handled()
        print(f"impasto {args.command}: interrupted; nothing was written", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"impasto {args.command}: error: out of memory; try a smaller image (paint: --max-side)", file=sys.stderr)
        return 1
    except OSError as exc:  # a read or write that no check foresaw: said in one line, not as a traceback
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"impasto {args.command}: error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 1


