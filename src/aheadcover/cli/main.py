"""The ``aheadcover`` command line: thin over the library.

:func:`build_parser` assembles the commands of :mod:`.known`, :mod:`.selective` and
:mod:`.experiments`; :func:`main` runs one with the error, warning, signal and memory-limit
handling every command shares (:mod:`.common` for the conventions).
"""

from __future__ import annotations

import argparse
import signal
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from aheadcover import __version__
from aheadcover.cli import experiments, known, link, live, selective, view
from aheadcover.cli.common import Parser, command_started, finish_options, one_line
from aheadcover.errors import AheadcoverError
from aheadcover.resources import memory_limit

__all__ = ["build_parser", "main"]


def cmd_run(args: argparse.Namespace) -> int:
    from aheadcover.cli.scenario import scenario_argv

    argv = scenario_argv(args.scenario, build_parser())
    sub = build_parser().parse_args(argv)
    # the scenario's command runs under its own memory limit; its time limit counts from the
    # start of `run` (command_started keeps the outer start)
    with command_started(), memory_limit(getattr(sub, "max_memory", None)):
        return int(sub.func(sub))


def build_parser() -> argparse.ArgumentParser:
    """The ``aheadcover`` parser: the commands of :mod:`.known`, :mod:`.selective` and :mod:`.experiments`."""
    p = Parser(prog="aheadcover",
               description="Plan where a UAV must fly so the terrain ahead of a moving ground "
                           "vehicle is seen before the vehicle gets there.")
    p.add_argument("--version", action="version", version=f"aheadcover {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    known.add_parsers(sub)
    live.add_parsers(sub)
    link.add_parsers(sub)
    selective.add_parsers(sub)
    view.add_parsers(sub)
    experiments.add_parsers(sub, cmd_run)
    finish_options(p)
    return p


def _one_line_warnings(message: Any, category: Any, filename: str, lineno: int,
                       file: Any = None, line: Any = None) -> None:
    sys.stderr.write(f"aheadcover: warning: {one_line(message)}\n")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C where the program is.

    SIGTERM is what ``timeout``, Slurm and ``docker stop`` send; raised like Ctrl-C, every
    cleanup and resume path for Ctrl-C also runs for it.
    """


def _terminate_like_ctrl_c() -> Any:
    """Make SIGTERM raise :class:`Terminated` in the main thread; returns the old handler."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum: int, frame: Any) -> None:
        raise Terminated()

    try:
        return signal.signal(signal.SIGTERM, handler)
    except (ValueError, OSError):  # pragma: no cover - not the main interpreter
        return None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    warnings.showwarning = _one_line_warnings
    previous = _terminate_like_ctrl_c()
    try:
        with command_started(), memory_limit(getattr(args, "max_memory", None)):
            return int(args.func(args))
    except AheadcoverError as exc:
        sys.stderr.write(f"aheadcover: error: {one_line(exc)}\n")
        return exc.exit_code
    except Terminated:
        sys.stderr.write("aheadcover: terminated (SIGTERM); finished work is kept\n")
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        sys.stderr.write("aheadcover: interrupted\n")
        return 130
    except Exception as exc:
        sys.stderr.write(f"aheadcover: internal error: {type(exc).__name__}: {one_line(exc)} "
                         "(please report this with the command you ran)\n")
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
