"""The ground vehicle's motion along a known route: progress ``s(t)`` and speed profiles.

:class:`GVMotion` is the GV's progress ``s(t)`` [m] along the route as a function of time
[s]: a piecewise-linear *speed* (so a piecewise-quadratic progress), with jumps of speed
allowed between segments. It holds as well a sampled progress (:meth:`GVMotion.from_progress`,
piecewise-constant speed). Progress is non-decreasing, stays at its first value before the
first knot and at its last value after the last one; every query is vectorised.

:func:`parse_profile` makes the synthetic profiles of issue 19 from a short text. Their exact
semantics (``v`` = the planned GV speed ``v_gv``, ``L`` = the route length, ``τ = t − delay``
the time since the GV departed; speed changes are instantaneous; the GV stands at ``s = 0``
for ``t < delay`` and at ``s = L`` once it arrives):

``constant``
    Speed ``v`` until ``s = L``. Arrival at ``delay + L/v``.
``sine:AMP,PERIOD``
    Speed ``v·(1 + AMP·sin(2π·τ/PERIOD))``, ``0 <= AMP < 1``, ``PERIOD > 0`` [s]; the phase
    starts at the departure. The sine is sampled :data:`SINE_SAMPLES_PER_PERIOD` times a period
    (its peak ``v·(1 + AMP)`` and trough are samples) and linear in between, so the progress over
    every whole period is exactly ``v·PERIOD`` (the mean speed is ``v``) and differs from the
    exact integral by less than 0.1 % of the sine's progress swing ``v·AMP·PERIOD/π``.
``stop-and-go:N,DURATION``
    ``N >= 1`` stops of ``DURATION > 0`` s at ``s = k·L/(N + 1)``, ``k = 1 … N`` (the route cut
    into ``N + 1`` equal legs), speed ``v`` on every leg. Arrival at ``delay + L/v + N·DURATION``.
``stop:AT_S,DURATION``
    Speed ``v``, a stop of ``DURATION > 0`` s beginning ``AT_S >= 0`` s after the departure (at
    ``s = v·AT_S``, which must be before the route's end), then ``v`` again. Arrival at
    ``delay + L/v + DURATION``.
``surge:FROM_M,TO_M,FACTOR``
    Speed ``v·FACTOR`` while ``FROM_M <= s < TO_M`` (``0 <= FROM_M < TO_M <= L``,
    ``FACTOR > 0``; below 1 it is a slow-down), ``v`` elsewhere. Arrival at
    ``delay + L/v − (TO_M − FROM_M)·(1/v − 1/(v·FACTOR))``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import InputError, ParameterError, check_nonnegative, check_positive

FloatArray = NDArray[np.float64]

#: Most segments of a motion (a 20 km drive at 5 m/s with a 1-min sine period has 4 300).
MAX_PROFILE_SEGMENTS = 1_000_000
#: Samples a period of the ``sine`` profile (a multiple of 4: the peak and trough are samples).
SINE_SAMPLES_PER_PERIOD = 64
#: The accepted profile texts, for messages.
PROFILE_FORMS = ("constant", "sine:AMP,PERIOD", "stop-and-go:N,DURATION", "stop:AT_S,DURATION",
                 "surge:FROM_M,TO_M,FACTOR")
#: Relative tolerance of the progress at the knots against the integral of the speed.
_REL_TOL = 1e-8


@dataclass(frozen=True, eq=False)
class GVMotion:
    """The GV's progress along its route as piecewise-linear speed between time knots.

    Build it with :meth:`from_speeds`, :meth:`from_progress` or :func:`parse_profile`; the
    constructor checks that the four arrays agree.

    Parameters
    ----------
    t_s : (n + 1,) array
        Knot times [s], strictly increasing.
    s_m : (n + 1,) array
        Progress at the knots [m], ``>= 0`` and non-decreasing; each step is the integral of the
        segment's speed.
    v_start_mps, v_end_mps : (n,) array
        Speed at the start and the end of each segment [m/s], ``>= 0``; linear in between.
    description : str
        What the motion is (the profile text), for messages.
    """

    t_s: FloatArray
    s_m: FloatArray
    v_start_mps: FloatArray
    v_end_mps: FloatArray
    description: str = ""
    _acc: FloatArray = field(init=False, repr=False)
    _dt: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        t, s, v0, v1 = (float_vector(name, a) for name, a in (
            ("knot times", self.t_s), ("knot progress", self.s_m),
            ("segment start speeds", self.v_start_mps), ("segment end speeds", self.v_end_mps)))
        n = v0.size
        if t.size < 2 or s.size != t.size or v0.size != t.size - 1 or v1.size != n:
            raise ParameterError(f"a GV motion needs n + 1 >= 2 knot times and progresses and n "
                                 f"segment speeds, got {t.size}, {s.size}, {v0.size}, {v1.size}")
        if n > MAX_PROFILE_SEGMENTS:
            raise ParameterError(f"a GV motion may have at most {MAX_PROFILE_SEGMENTS:,} "
                                 f"segments, got {n:,}")
        dt = np.diff(t)
        _first_bad(dt <= 0.0, "knot times must increase strictly: knot {k}", offset=1)
        _first_bad((v0 < 0.0) | (v1 < 0.0), "speeds must be >= 0: segment {k}")
        _first_bad(np.concatenate([[s[0] < 0.0], np.diff(s) < 0.0]),
                   "progress must be >= 0 and non-decreasing: knot {k}")
        gap = np.abs(np.diff(s) - 0.5 * (v0 + v1) * dt)
        _first_bad(gap > _REL_TOL * (np.abs(s[1:]) + 1.0),
                   "progress steps must equal the integral of the speed: segment {k}")
        for name, a in (("t_s", t), ("s_m", s), ("v_start_mps", v0), ("v_end_mps", v1),
                        ("_acc", (v1 - v0) / dt), ("_dt", dt)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_speeds(cls, t_s: ArrayLike, v_start_mps: ArrayLike, v_end_mps: ArrayLike,
                    s0_m: float = 0.0, description: str = "") -> GVMotion:
        """A motion from knot times [s] and the speeds at each segment's start and end [m/s].

        The progress at the knots is the integral of the speed from ``s0_m`` [m].
        """
        t = float_vector("knot times", t_s)
        v0 = float_vector("segment start speeds", v_start_mps)
        v1 = float_vector("segment end speeds", v_end_mps)
        if t.size < 2 or v0.size != t.size - 1 or v1.size != v0.size:
            raise ParameterError(f"a GV motion needs n + 1 >= 2 knot times and n segment speeds, "
                                 f"got {t.size}, {v0.size}, {v1.size}")
        steps = 0.5 * (v0 + v1) * np.diff(t)
        s = check_nonnegative("start progress", s0_m) + np.concatenate([[0.0], np.cumsum(steps)])
        return cls(t, s, v0, v1, description)

    @classmethod
    def from_progress(cls, t_s: ArrayLike, s_m: ArrayLike, description: str = "") -> GVMotion:
        """A motion through sampled progress ``s_m`` [m] at times ``t_s`` [s], linear between.

        Raises :class:`~aheadcover.errors.InputError` naming the sample if the times do not
        increase strictly or the progress goes backwards.
        """
        t = float_vector("progress times", t_s, InputError)
        s = float_vector("progress", s_m, InputError)
        if t.size < 2 or s.size != t.size:
            raise InputError(f"sampled progress needs >= 2 equally many times and progresses, got "
                             f"{t.size} and {s.size}")
        _first_bad(np.diff(t) <= 0.0, "sample {k}: times must increase strictly", InputError, 1)
        _first_bad(np.concatenate([[s[0] < 0.0], np.diff(s) < 0.0]),
                   "sample {k}: progress must be >= 0 and never go backwards", InputError)
        v = np.diff(s) / np.diff(t)
        return cls(t, s, v, v.copy(), description)

    # ------------------------------------------------------------------ queries
    @property
    def n_segments(self) -> int:
        """Number of segments."""
        return int(self.v_start_mps.size)

    @property
    def max_speed_mps(self) -> float:
        """The largest speed of the motion [m/s]."""
        return float(max(self.v_start_mps.max(), self.v_end_mps.max()))

    @property
    def start_time_s(self) -> float:
        """Time of the first knot [s]."""
        return float(self.t_s[0])

    @property
    def end_time_s(self) -> float:
        """Time of the last knot [s]; the GV stands still from then on.

        For the profiles of :func:`parse_profile` it is the arrival at the route's end.
        """
        return float(self.t_s[-1])

    @property
    def end_m(self) -> float:
        """Progress at the last knot [m] (the route length for :func:`parse_profile`)."""
        return float(self.s_m[-1])

    def _locate(self, t: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.intp], FloatArray]:
        """Segment index (-1 before, n after the knots), clipped index, time into the segment."""
        tt = _query("time", t)
        k = np.searchsorted(self.t_s, tt, side="right") - 1
        kk = np.clip(k, 0, self.n_segments - 1)
        return k, kk, np.clip(tt - self.t_s[kk], 0.0, self._dt[kk])

    def progress_m(self, t: ArrayLike) -> FloatArray:
        """Progress ``s(t)`` [m] at times ``t`` [s] (vectorised, non-decreasing in ``t``)."""
        k, kk, tau = self._locate(t)
        s = self.s_m[kk] + tau * (self.v_start_mps[kk] + 0.5 * self._acc[kk] * tau)
        s = np.clip(s, self.s_m[kk], self.s_m[kk + 1])
        out: FloatArray = np.where(k < 0, self.s_m[0], np.where(k >= self.n_segments,
                                                                 self.s_m[-1], s))
        return out

    def speed_mps(self, t: ArrayLike) -> FloatArray:
        """Speed [m/s] at times ``t`` [s]; right-continuous at a jump, 0 outside the knots."""
        k, kk, tau = self._locate(t)
        v = np.clip(self.v_start_mps[kk] + self._acc[kk] * tau, 0.0,
                    np.maximum(self.v_start_mps[kk], self.v_end_mps[kk]))
        out: FloatArray = np.where((k < 0) | (k >= self.n_segments), 0.0, v)
        return out

    def time_at_m(self, s: ArrayLike) -> FloatArray:
        """The first time [s] the progress reaches ``s`` [m]; ``inf`` if it never does.

        Progress already reached at the first knot gives the first knot's time.
        """
        ss = _query("progress", s)
        j = np.searchsorted(self.s_m, ss, side="left")  # first knot with s_m[j] >= s
        n = self.n_segments
        jj = np.minimum(j, n)
        at_knot = (j <= n) & ((j == 0) | (self.s_m[jj] == ss))
        k = np.clip(j - 1, 0, n - 1)
        delta = ss - self.s_m[k]
        v0 = self.v_start_mps[k]
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            root = np.sqrt(np.maximum(v0 * v0 + 2.0 * self._acc[k] * delta, 0.0))
            tau = np.clip(np.where(delta > 0.0, 2.0 * delta / (v0 + root), 0.0), 0.0,
                          self._dt[k])
        inside = np.where(j <= n, self.t_s[k] + tau, np.inf)
        out: FloatArray = np.where(at_knot, self.t_s[jj], inside)
        return out

    def __repr__(self) -> str:
        what = f"{self.description!r}, " if self.description else ""
        return (f"GVMotion({what}segments={self.n_segments}, end_m={self.end_m:.3f}, "
                f"end_time_s={self.end_time_s:.3f}, max_speed_mps={self.max_speed_mps:.4g})")


# ---------------------------------------------------------------------- the profiles
Segments = tuple[FloatArray, FloatArray, FloatArray]  # durations [s], start and end speeds [m/s]


def parse_profile(spec: str, v_gv_mps: float, route_length_m: float,
                  start_delay_s: float = 0.0) -> GVMotion:
    """The GV's motion along a route of ``route_length_m`` for a profile text.

    Parameters
    ----------
    spec : str
        ``constant``, ``sine:AMP,PERIOD``, ``stop-and-go:N,DURATION``, ``stop:AT_S,DURATION``
        or ``surge:FROM_M,TO_M,FACTOR``; semantics in the module docstring.
    v_gv_mps : float
        The planned GV speed ``v`` [m/s]: the speed between stops and outside surges.
    route_length_m : float
        Route length ``L`` [m]: the motion ends when the progress reaches it.
    start_delay_s : float
        Time the GV waits at ``s = 0`` before it departs [s]; the times in ``spec`` count from
        the departure, so a delay shifts the whole drive.

    Raises
    ------
    ParameterError
        For a malformed spec (naming it and the accepted forms) or values out of range.
    """
    v = check_positive("GV speed", v_gv_mps)
    length = check_positive("route length", route_length_m)
    delay = check_nonnegative("start delay", start_delay_s)
    if not isinstance(spec, str):
        raise ParameterError(f"a GV profile must be text, got {spec!r}; accepted forms: "
                             f"{', '.join(PROFILE_FORMS)}")
    name, colon, rest = spec.strip().partition(":")
    name = name.strip()
    builders: dict[str, tuple[int, Callable[[str, list[float], float, float], Segments]]] = {
        "constant": (0, _constant), "sine": (2, _sine), "stop-and-go": (2, _stop_and_go),
        "stop": (2, _stop), "surge": (3, _surge)}
    if name not in builders:
        raise _bad(spec, f"unknown profile {name!r}")
    n_args, build = builders[name]
    if n_args == 0 and colon:
        raise _bad(spec, f"'{name}' takes no parameters")
    values = _numbers(spec, rest, n_args) if n_args else []
    durations, v0, v1 = build(spec, values, v, length)
    if delay > 0.0:
        durations = np.concatenate([[delay], durations])
        v0 = np.concatenate([[0.0], v0])
        v1 = np.concatenate([[0.0], v1])
    return _ending_at(durations, v0, v1, length, spec.strip())


def _constant(spec: str, values: list[float], v: float, length: float) -> Segments:
    return np.array([length / v]), np.array([v]), np.array([v])


def _sine(spec: str, values: list[float], v: float, length: float) -> Segments:
    amp, period = values
    if not 0.0 <= amp < 1.0:
        raise _bad(spec, f"AMP must be a fraction in [0, 1), got {amp:g}")
    if not period > 0.0:
        raise _bad(spec, f"PERIOD must be > 0 s, got {period:g}")
    periods = math.ceil(length / (v * period)) + 1  # every whole period advances exactly v·PERIOD
    n = periods * SINE_SAMPLES_PER_PERIOD
    if not n <= MAX_PROFILE_SEGMENTS:
        raise _bad(spec, f"a {period:g}-s period over a {length / v:.6g}-s drive needs {n:,} "
                         f"segments (at most {MAX_PROFILE_SEGMENTS:,}); use a longer PERIOD")
    phase = np.arange(n + 1) % SINE_SAMPLES_PER_PERIOD
    speed = v * (1.0 + amp * np.sin(2.0 * np.pi * phase / SINE_SAMPLES_PER_PERIOD))
    return np.full(n, period / SINE_SAMPLES_PER_PERIOD), speed[:-1], speed[1:]


def _stop_and_go(spec: str, values: list[float], v: float, length: float) -> Segments:
    count, duration = values
    if not (count >= 1 and count == int(count)):
        raise _bad(spec, f"N must be a whole number of stops >= 1, got {count:g}")
    if not 2 * count + 1 <= MAX_PROFILE_SEGMENTS:
        raise _bad(spec, f"at most {(MAX_PROFILE_SEGMENTS - 1) // 2:,} stops, got {count:g}")
    if not duration > 0.0:
        raise _bad(spec, f"DURATION must be > 0 s, got {duration:g}")
    n = int(count)
    leg = length / (n + 1) / v
    durations = np.full(2 * n + 1, leg)
    durations[1::2] = duration
    speed = np.full(2 * n + 1, v)
    speed[1::2] = 0.0
    return durations, speed, speed.copy()


def _stop(spec: str, values: list[float], v: float, length: float) -> Segments:
    at, duration = values
    if not at >= 0.0:
        raise _bad(spec, f"AT_S must be >= 0 s, got {at:g}")
    if not duration > 0.0:
        raise _bad(spec, f"DURATION must be > 0 s, got {duration:g}")
    if not v * at < length:
        raise _bad(spec, f"the GV reaches the route's end {length / v:.6g} s after it departs, "
                         f"before a stop at {at:g} s")
    durations = np.array([at, duration, (length - v * at) / v])
    speed = np.array([v, 0.0, v])
    keep = durations > 0.0
    return durations[keep], speed[keep], speed[keep].copy()


def _surge(spec: str, values: list[float], v: float, length: float) -> Segments:
    a, b, factor = values
    if not 0.0 <= a < b <= length:
        raise _bad(spec, f"need 0 <= FROM_M < TO_M <= the route length {length:g} m, got "
                         f"{a:g} and {b:g}")
    if not factor > 0.0:
        raise _bad(spec, f"FACTOR must be > 0, got {factor:g}")
    legs = np.array([a, b - a, length - b])
    speed = np.array([v, v * factor, v])
    keep = legs > 0.0
    return legs[keep] / speed[keep], speed[keep], speed[keep].copy()


def _ending_at(durations: FloatArray, v0: FloatArray, v1: FloatArray, length: float,
               description: str) -> GVMotion:
    """The motion of the segments, cut where its progress reaches ``length`` exactly."""
    t = np.concatenate([[0.0], np.cumsum(durations)])
    s = np.concatenate([[0.0], np.cumsum(0.5 * (v0 + v1) * durations)])
    j = int(np.searchsorted(s, length, side="left"))
    if j > durations.size:  # the sums fall short of the length by rounding
        if not s[-1] >= length * (1.0 - 1e-9):  # pragma: no cover - the builders reach the end
            raise ParameterError(f"GV profile {description!r} does not reach the route's end")
        j = durations.size
    k = j - 1  # the segment in which the progress reaches the length
    delta = length - s[k]
    if delta <= 1e-9 * length and k >= 1:  # reached at knot k, up to rounding
        end = k
    else:
        acc = (v1[k] - v0[k]) / durations[k]
        tau = min(float(durations[k]), 2.0 * delta / (v0[k] + math.sqrt(max(
            v0[k] ** 2 + 2.0 * acc * delta, 0.0))))
        t[k + 1] = t[k] + tau
        v1 = v1.copy()
        v1[k] = v0[k] + acc * tau
        end = k + 1
    s = s[:end + 1].copy()
    s[end] = length
    return GVMotion(t[:end + 1], s, v0[:end].copy(), v1[:end].copy(), description)


# ---------------------------------------------------------------------- helpers
def _bad(spec: str, reason: str) -> ParameterError:
    return ParameterError(f"GV profile {spec!r}: {reason}; accepted forms: "
                          f"{', '.join(PROFILE_FORMS)}")


def _numbers(spec: str, text: str, count: int) -> list[float]:
    parts = [p.strip() for p in text.split(",")] if text.strip() else []
    if len(parts) != count:
        raise _bad(spec, f"needs {count} comma-separated numbers, got {len(parts)}")
    out = []
    for p in parts:
        try:
            value = float(p)
        except ValueError:
            raise _bad(spec, f"{p!r} is not a number") from None
        if not math.isfinite(value):
            raise _bad(spec, f"{p!r} is not a finite number")
        out.append(value)
    return out


def float_vector(name: str, values: ArrayLike, error: type[InputError] = ParameterError,
                 finite: bool = True) -> FloatArray:
    """``values`` as a 1-D float array, else ``error`` naming ``name`` (and the first NaN/inf)."""
    try:
        a = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{name} must be numbers") from None
    if a.ndim != 1:
        raise error(f"{name} must be a 1-D array, got shape {a.shape}")
    if finite:
        _first_bad(~np.isfinite(a), f"{name} must be finite: element {{k}}", error)
    return a


def _first_bad(bad: NDArray[np.bool_], message: str, error: type[InputError] = ParameterError,
               offset: int = 0) -> None:
    """Raise ``error(message)`` with ``{k}`` = the index of the first true element + ``offset``."""
    if bad.any():
        raise error(message.format(k=int(np.argmax(bad)) + offset))


def _query(name: str, values: ArrayLike) -> FloatArray:
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numbers") from None
    if np.isnan(a).any():
        raise ParameterError(f"{name} must not be NaN")
    return a
