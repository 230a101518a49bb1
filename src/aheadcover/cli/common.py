"""What every command shares: one-line errors, progress, option converters, output.

Conventions: SI units (m, m/s, s); ``--json`` prints exactly one JSON object on stdout and
nothing else there; progress and warnings go to stderr; exit status 0 ok, 2 bad input, 1
internal failure.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any, NoReturn

from aheadcover.errors import ParameterError
from aheadcover.io.jsonvalues import json_safe
from aheadcover.limits import DEFAULT_OPTION_RANGE, OPTION_RANGES

__all__ = ["PATH_OPTIONS", "Parser", "Progress", "add_output_options", "clean", "emit",
           "finish_options", "float_range", "fraction", "int_range", "nonneg", "one_line",
           "positive"]


#: When the running command started (set by :func:`aheadcover.cli.main.main`; a time limit
#: covers the whole command). A context variable, not a namespace attribute: the CLI never
#: writes into ``argparse.Namespace``, and a scenario's command shares its ``run``'s start.
_STARTED: ContextVar[float | None] = ContextVar("aheadcover_command_started", default=None)


@contextmanager
def command_started() -> Iterator[float]:
    """Mark the start of a command (the outermost one, if commands nest); yields it [s]."""
    now = _STARTED.get()
    token = _STARTED.set(time.monotonic() if now is None else now)
    try:
        yield float(_STARTED.get() or 0.0)
    finally:
        _STARTED.reset(token)


def deadline(seconds: float) -> float:
    """The ``time.monotonic()`` by which a command's ``seconds`` of time limit are over."""
    start = _STARTED.get()
    return (time.monotonic() if start is None else start) + seconds


def one_line(text: object) -> str:
    r"""``text`` with every control character escaped (``\x1c``, ``\n``, ...).

    Messages echo user input (file names, option values); a line break or a separator that
    ``str.splitlines`` counts as one would split the one-line error message.
    """
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message: str) -> NoReturn:
        """Write ``message`` as one line on stderr and exit with status 2."""
        sys.stderr.write(f"{self.prog}: error: {one_line(message)} (see --help)\n")
        raise SystemExit(2)


class Progress:
    """A progress bar on stderr (tqdm), shown only on a terminal and not with --quiet.

    Library code reports through a plain callback: a fraction done (``progress(0.4)``) or,
    for pipelines, a stage name (``progress.stage("visibility")``).
    """

    def __init__(self, label: str, enabled: bool, budget_s: float | None = None) -> None:
        self.label = label
        self.enabled = enabled and sys.stderr.isatty()
        self._bar: Any = None
        self._last = 0
        self._budget = None if budget_s is None else float(budget_s)
        self._ticker: Any = None
        import threading

        self._lock = threading.Lock()  # the budget's ticker thread and the caller both draw
        if self.enabled and self._budget is not None:
            self._start_ticker()

    def _start_ticker(self) -> None:
        """With a time budget (``--time-limit``), the bar moves with the time spent of it.

        Pipelines report stages, not fractions, and a solver may use all its time: the bar then
        shows the share of the budget used (an upper bound on the time left), not a standstill.
        """
        import threading
        import time

        t0 = time.monotonic()
        stop = threading.Event()
        budget = self._budget
        assert budget is not None

        def tick() -> None:
            while not stop.wait(0.5):
                self((time.monotonic() - t0) / budget)

        thread = threading.Thread(target=tick, daemon=True, name="progress")
        self._ticker = (stop, thread)
        thread.start()

    def _ensure(self) -> Any:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=100, desc=self.label, file=sys.stderr, leave=False,
                             bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")
        return self._bar

    def __call__(self, fraction: float) -> None:
        """Advance the bar to ``fraction`` done (0 to 1, clipped; it never moves back)."""
        if not self.enabled:
            return
        pct = int(100 * min(1.0, max(0.0, fraction)))
        with self._lock:
            if pct > self._last:
                self._ensure().update(pct - self._last)
                self._last = pct

    def stage(self, name: str) -> None:
        """Show the name of the current stage (for pipelines that report stages, not fractions)."""
        if self.enabled:
            with self._lock:
                self._ensure().set_description_str(f"{self.label}: {name}")

    def done(self) -> None:
        """Close the bar, if one was shown."""
        if self._ticker is not None:
            self._ticker[0].set()
            self._ticker[1].join(2.0)
            self._ticker = None
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _number(name: str, strict: bool) -> Callable[[str], float]:
    """A number option > 0 (``strict``) or >= 0, at most its largest value (OPTION_RANGES)."""
    lo, hi = OPTION_RANGES.get(name, DEFAULT_OPTION_RANGE)
    rel = ">" if strict else ">="

    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not ((v > 0 if strict else v >= 0) and math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"{name} must be a finite number {rel} 0, got "
                                             f"{text!r}")
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be in [{lo:g}, {hi:g}], got {text!r}")
        return v

    conv.__name__ = name
    low = f"{lo:g}" if lo > 0 else ("> 0" if strict else "0")
    conv.range_text = f"range {low} to {hi:g}"  # type: ignore[attr-defined]  # in --help
    return conv


def positive(name: str) -> Callable[[str], float]:
    """A converter for the number option ``name``: > 0, at most its largest value (OPTION_RANGES)."""
    return _number(name, strict=True)


def nonneg(name: str) -> Callable[[str], float]:
    """A converter for the number option ``name``: >= 0, at most its largest value (OPTION_RANGES)."""
    return _number(name, strict=False)


def _in_range(name: str, lo: float, hi: float, integer: bool) -> Callable[[str], Any]:
    """An integer or number option in ``[lo, hi]`` (a bad value: a one-line usage error)."""
    kind = "an integer" if integer else "a number"
    span = f"[{int(lo)}, {int(hi)}]" if integer else f"[{lo:g}, {hi:g}]"

    def conv(text: str) -> int | float:
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be {kind}, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be {kind} in {span}, got {text!r}")
        return v

    conv.__name__ = name
    return conv


def int_range(name: str, lo: int, hi: int) -> Callable[[str], int]:
    """A converter for the integer option ``name`` in ``[lo, hi]`` (a bad value: a usage error)."""
    return _in_range(name, lo, hi, integer=True)


def float_range(name: str, lo: float, hi: float) -> Callable[[str], float]:
    """A converter for the number option ``name`` in ``[lo, hi]`` (a bad value: a usage error)."""
    return _in_range(name, lo, hi, integer=False)


#: Options that name a file or folder: an empty name is a usage error, never "no output".
PATH_OPTIONS = frozenset({"--route", "--mission-out", "--out", "--plot", "--plan-out", "--plan",
                          "--world", "--graph", "--animate", "--store"})


def _path_name(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("needs a file name, got an empty one")
    return text


def finish_options(parser: argparse.ArgumentParser) -> None:
    """Add the checks and ``--help`` ranges to the options of ``parser`` and its subcommands.

    For ``parser`` and its subcommands: the non-empty check on every path option, and the
    range of every number option at the end of its ``--help`` line.
    """
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs and parser.prog != "aheadcover":  # a command: the memory limit is one of its options
        parser.add_argument("--max-memory", type=_memory_size, default=None, metavar="SIZE",
                            help="refuse, before allocating, a run that would need more memory "
                                 "(e.g. 4G, 800M; default 80 %% of the memory available, or "
                                 "$AHEADCOVER_MAX_MEMORY)")
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                finish_options(sub)
        elif action.type is None and PATH_OPTIONS.intersection(action.option_strings):
            action.type = _path_name
        elif (span := getattr(action.type, "range_text", None)) and action.help is not None \
                and action.help != argparse.SUPPRESS:
            action.help = f"{action.help} [{span}]"


def _memory_size(text: str) -> int:
    from aheadcover.resources import parse_size

    try:
        return parse_size(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def fraction(text: str) -> float:
    """``text`` as a number in (0, 1] (an option converter; else a usage error)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got {text!r}") from None
    if not 0 < v <= 1:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got {text!r}")
    return v


def _valid_text(value: Any) -> Any:
    r"""``value`` with every string made valid Unicode (lone surrogates become U+FFFD).

    A file name that is not UTF-8 reaches Python with lone surrogates (``\udcff``), which are
    no characters of any JSON text; they become U+FFFD, as a terminal shows them.
    """
    if isinstance(value, str):
        try:
            raw = value.encode("utf-8", "surrogateescape")  # undo Python's escape of bad bytes
        except UnicodeEncodeError:  # other lone surrogates
            raw = value.encode("utf-8", "surrogatepass")
        return raw.decode("utf-8", "replace")
    if isinstance(value, dict):
        return {_valid_text(k): _valid_text(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_valid_text(v) for v in value]
    return value


def emit(args: argparse.Namespace, data: dict[str, Any], text: str) -> None:
    """Print ``data`` as one JSON object with ``--json``, else ``text``, on stdout.

    ``--json``: ``data`` as one JSON object (:func:`~aheadcover.io.jsonvalues.json_safe`);
    else ``text``. A value with no JSON form is our bug, not the user's: an internal error.
    """
    if getattr(args, "json", False):
        try:
            safe = json_safe(data)
        except ParameterError as exc:
            raise TypeError(str(exc)) from None
        sys.stdout.write(json.dumps(_valid_text(safe)) + "\n")
    else:
        sys.stdout.write(_valid_text(text).rstrip("\n") + "\n")


def clean(v: Any) -> Any:
    """``v`` as plain JSON values, non-finite floats as None (:func:`json_safe`)."""
    return json_safe(v)


def add_output_options(p: argparse.ArgumentParser, quiet: bool = True) -> None:
    """``--json`` (and ``--quiet`` for commands that show progress)."""
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    if quiet:
        p.add_argument("--quiet", action="store_true", help="no progress on stderr")
