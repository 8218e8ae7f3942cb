"""Running one command line: parse it, call its command's handler, and turn every failure and stop signal
into one line on stderr and an exit status. :func:`run_command` runs the single commands (what a batch's
items are); :func:`impasto.cli.main` adds ``impasto batch`` on top."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading

from ..errors import ImpastoError
from .commands import COMMANDS
from .parser import _as_options, _value_options, build_parser, command_parser, join_negative_values

__all__ = ["run", "run_command"]


class _Terminated(KeyboardInterrupt):
    """SIGINT, SIGTERM or SIGHUP, raised where the process is so that every output is cleaned up.

    A subclass, not KeyboardInterrupt itself: CPython marks a plain KeyboardInterrupt that passes through
    ``exec`` of a string (dataclasses build their methods so, when a module is imported mid-command) as
    unhandled even once ``main`` has caught it, and under ``python -m`` the interpreter then killed
    itself with SIGINT at exit instead of exiting 130. The mark is set for that exact type only."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame):
    raise _Terminated(signum)


@contextlib.contextmanager
def _signals_interrupt():
    """SIGINT, SIGTERM and SIGHUP stop the command (outputs cleaned up); the handlers before, restored afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None:
            previous[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run_command(argv) -> int:
    """Run one of the single commands (``paint``, ``render``, ... but not ``batch``), as :func:`run` does."""
    return run(argv, COMMANDS)


def _who(args) -> str:
    """What a message of the command line begins with: ``impasto COMMAND``, or ``impasto`` before one is known."""
    return "impasto" if args.command is None else f"impasto {args.command}"


def run(argv, handlers: dict) -> int:
    """Run the command line ``argv`` (None: ``sys.argv[1:]``) with ``handlers`` (command name: handler):
    the handler's exit status, 1 for an error, 2 for a usage error, 128 + N for stop signal N (from the
    parsing of the command line on, so that a Ctrl-C while it starts is one line too)."""
    args = argparse.Namespace(command=None)
    parser = None
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        with _signals_interrupt():
            parser = build_parser()
            argv = join_negative_values(argv, _value_options(parser))
            args, extra = parser.parse_known_args(argv)
            if args.command is None:
                if extra:
                    parser.error(f"unrecognized arguments: {' '.join(extra)}")
                parser.print_help()
                return 2
            if args.command == "batch":
                args.job_options, extra = extra, []  # the rest goes to each item's command
            if extra:  # the subcommand's usage, not the top level's
                command_parser(parser, args.command).error(f"unrecognized arguments: {' '.join(extra)}")
            if args.command not in handlers:
                parser.error(f"'impasto {args.command}' cannot be run from here (a batch runs the single commands)")
            return handlers[args.command](args)
    except ImpastoError as exc:
        message = str(exc) if parser is None else _as_options(str(exc), parser, args.command, argv)
        print(f"{_who(args)}: error: {message}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # _Terminated from a stop signal; a plain one off the main thread
        signum = getattr(exc, "signum", signal.SIGINT)
        how = "interrupted" if signum == signal.SIGINT else f"stopped by {signal.Signals(signum).name}"
        kept = (getattr(exc, "__notes__", None) or ["nothing was written"])[-1]  # a batch keeps its finished items
        print(f"{_who(args)}: {how}; {kept}", file=sys.stderr)
        return 128 + signum
    except MemoryError:
        print(f"{_who(args)}: error: out of memory; try a smaller image (paint: --max-side)", file=sys.stderr)
        return 1
    except OSError as exc:  # a read or write that no check foresaw: said in one line, not as a traceback
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"{_who(args)}: error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 1


