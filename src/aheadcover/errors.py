"""Exception hierarchy.

Every error the library raises on purpose derives from :class:`AheadcoverError`.
The subclasses also inherit the matching built-in exception, so callers that
already catch ``ValueError`` or ``OSError`` keep working. The CLI turns any
:class:`AheadcoverError` into a one-line message and exit status 2 (bad input)
or 1 (internal failure).
"""

from __future__ import annotations


class AheadcoverError(Exception):
    """Root of all errors raised by aheadcover on purpose."""

    exit_code = 1


class InputError(AheadcoverError, ValueError):
    """Invalid parameters or input data (exit status 2)."""

    exit_code = 2


class RouteError(InputError):
    """A route is empty, degenerate, non-finite or otherwise unusable."""


class ParameterError(InputError):
    """A numeric or option parameter is out of range or not one of the allowed values."""


class FileFormatError(InputError):
    """A file could not be read or does not have the expected format."""


class WindowError(AheadcoverError, LookupError):
    """A planner asked for route information beyond its look-ahead window.

    This is a programming error in a planner, never a user error: the online
    planners must only see the route up to the window boundary.
    """


class SolverError(AheadcoverError, RuntimeError):
    """An optimisation backend failed or is not available."""


def check_positive(name: str, value: float) -> float:
    """Return ``float(value)`` if it is finite and > 0, else raise :class:`ParameterError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not (v > 0.0 and v < float("inf")):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def check_nonnegative(name: str, value: float) -> float:
    """Return ``float(value)`` if it is finite and >= 0, else raise :class:`ParameterError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not (v >= 0.0 and v < float("inf")):
        raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def check_choice(name: str, value: str, choices: tuple[str, ...] | list[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`ParameterError`."""
    if value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ParameterError(f"{value!r} is not a valid {name}, must be one of {allowed}")
    return value
