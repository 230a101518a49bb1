"""The GV's motion along a known route: each profile of issue 19 against a hand computation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aheadcover.errors import InputError, ParameterError
from aheadcover.live.profiles import PROFILE_FORMS, GVMotion, parse_profile

V = 5.0
L = 2000.0


def _dense(m: GVMotion, step: float = 0.01) -> np.ndarray:
    return np.arange(-5.0, m.end_time_s + 5.0, step)


def test_constant_drives_at_v_from_the_delay_to_the_end():
    m = parse_profile("constant", V, L, start_delay_s=20.0)
    assert m.end_time_s == pytest.approx(20.0 + L / V, abs=1e-9)
    assert m.max_speed_mps == V
    t = np.array([0.0, 10.0, 20.0, 120.0, 420.0, 1e9, np.inf, -np.inf])
    assert m.progress_m(t) == pytest.approx([0, 0, 0, 500, L, L, L, 0], abs=1e-9)
    assert m.speed_mps([10.0, 20.0, 100.0, 419.9, 420.0, 500.0]) == pytest.approx([0, V, V, V, 0, 0])


def test_a_60_s_stop_delays_the_arrival_by_exactly_60_s():
    base = parse_profile("constant", V, L)
    m = parse_profile("stop:100,60", V, L)
    assert m.end_time_s - base.end_time_s == pytest.approx(60.0, abs=1e-9)
    assert m.time_at_m(L) - base.time_at_m(L) == pytest.approx(60.0, abs=1e-9)
    # it stands at v·AT_S from 100 s to 160 s, and drives at exactly v either side
    assert m.progress_m(np.linspace(100.0, 160.0, 61)) == pytest.approx(np.full(61, 500.0), abs=1e-9)
    assert np.all(m.speed_mps(np.linspace(100.0, 159.99, 50)) == 0.0)
    assert np.all(m.speed_mps(np.r_[np.linspace(0, 99.99, 50), np.linspace(160, 459.9, 50)]) == V)
    # the first time it reaches 500 m is the start of the stop, not its end
    assert m.time_at_m(500.0) == pytest.approx(100.0, abs=1e-9)
    assert m.time_at_m(500.0 + 1e-6) == pytest.approx(160.0, abs=1e-6)


def test_stop_and_go_puts_n_stops_on_equal_legs():
    m = parse_profile("stop-and-go:3,30", V, L, start_delay_s=5.0)
    assert m.end_time_s == pytest.approx(5.0 + L / V + 3 * 30.0, abs=1e-9)
    leg = L / 4
    for k in range(1, 4):
        arrive = 5.0 + k * leg / V + (k - 1) * 30.0
        assert m.time_at_m(k * leg) == pytest.approx(arrive, abs=1e-9)
        assert m.progress_m([arrive, arrive + 15.0, arrive + 30.0]) == pytest.approx([k * leg] * 3)
        assert m.speed_mps(arrive + 10.0) == 0.0
    t = _dense(m, 0.1)
    moving = m.speed_mps(t) > 0
    assert set(np.unique(m.speed_mps(t)[moving])) == {V}  # exactly v between the stops
    assert moving.sum() * 0.1 == pytest.approx(L / V, abs=0.2)


def test_a_surge_saves_exactly_its_distance_over_the_speed_difference():
    base = parse_profile("constant", V, L)
    m = parse_profile("surge:800,1000,1.2", V, L)
    saved = 200.0 / V - 200.0 / (1.2 * V)
    assert base.end_time_s - m.end_time_s == pytest.approx(saved, abs=1e-9)
    assert m.time_at_m(1000.0) - m.time_at_m(800.0) == pytest.approx(200.0 / (1.2 * V), abs=1e-9)
    assert m.max_speed_mps == pytest.approx(1.2 * V)
    at = m.time_at_m(np.array([100.0, 799.0, 800.0, 900.0, 999.0, 1000.0, 1500.0]))
    assert m.speed_mps(at) == pytest.approx([V, V, 1.2 * V, 1.2 * V, 1.2 * V, V, V])
    slow = parse_profile("surge:0,2000,0.5", V, L)  # a factor below 1 slows the whole drive
    assert slow.end_time_s == pytest.approx(L / (0.5 * V))


def test_the_sine_mean_speed_over_whole_periods_is_v():
    amp, period = 0.3, 60.0
    m = parse_profile(f"sine:{amp},{period}", V, L, start_delay_s=7.0)
    whole = 7.0 + period * np.arange(1, 6)
    assert m.progress_m(whole) == pytest.approx(V * period * np.arange(1, 6), abs=1e-9)
    assert m.max_speed_mps == pytest.approx(V * (1 + amp), abs=1e-12)
    assert m.speed_mps(7.0 + np.array([0.0, 15.0, 45.0])) == pytest.approx(
        [V, V * (1 + amp), V * (1 - amp)], abs=1e-12)
    # within 0.1 % of the swing v·AMP·PERIOD/π of the exact integral
    tau = np.linspace(0.0, 300.0, 3001)
    exact = V * tau + V * amp * period / (2 * np.pi) * (1 - np.cos(2 * np.pi * tau / period))
    err = np.abs(m.progress_m(7.0 + tau) - exact)
    assert err.max() < 1e-3 * V * amp * period / np.pi
    assert m.progress_m(m.end_time_s) == L


@pytest.mark.parametrize("spec", ["constant", "sine:0.3,60", "stop-and-go:3,30", "stop:100,60",
                                  "surge:500,700,1.2", "sine:0.9,7"])
def test_every_profile_is_monotone_clipped_and_inverted_by_time_at(spec):
    m = parse_profile(spec, V, L, start_delay_s=3.0)
    t = _dense(m)
    s = m.progress_m(t)
    assert np.all(np.diff(s) >= 0.0)
    assert s.min() == 0.0 and s.max() == L
    assert m.progress_m(m.end_time_s) == L and m.time_at_m(L) == m.end_time_s
    # time_at_m inverts progress_m: progress at the first time of s is s
    ss = np.linspace(0.0, L, 4001)
    assert m.progress_m(m.time_at_m(ss)) == pytest.approx(ss, abs=1e-7)
    # and the first time of the progress at t is never after t (times start at 0)
    assert np.all(m.time_at_m(s) <= np.maximum(t, 0.0) + 1e-7)
    assert np.all(np.isinf(m.time_at_m([L + 1e-6, np.inf])))
    assert m.time_at_m([-1.0, 0.0]) == pytest.approx([0.0, 0.0])
    # a start delay shifts the drive
    m0 = parse_profile(spec, V, L)
    assert m.progress_m(t) == pytest.approx(m0.progress_m(t - 3.0), abs=1e-9)


@given(st.lists(st.tuples(st.floats(0.01, 100.0), st.floats(0.0, 30.0), st.floats(0.0, 30.0)),
                min_size=1, max_size=20), st.floats(0.0, 1.0))
def test_time_at_inverts_progress_for_any_piecewise_linear_speed(segments, frac):
    dur, v0, v1 = (np.array(c) for c in zip(*segments, strict=True))
    m = GVMotion.from_speeds(np.r_[0.0, np.cumsum(dur)], v0, v1)
    s = frac * m.end_m
    t = m.time_at_m(s)
    assert np.isfinite(t)
    assert m.progress_m(t) == pytest.approx(s, abs=1e-6 * (1 + m.end_m))
    assert np.all(np.diff(m.progress_m(np.linspace(-1, m.end_time_s + 1, 500))) >= 0)


def test_sampled_progress_is_linear_between_samples():
    m = GVMotion.from_progress([0.0, 10.0, 20.0, 30.0], [0.0, 50.0, 50.0, 80.0])
    assert m.progress_m([5.0, 15.0, 25.0, 40.0]) == pytest.approx([25.0, 50.0, 65.0, 80.0])
    assert m.speed_mps([5.0, 15.0, 25.0]) == pytest.approx([5.0, 0.0, 3.0])
    assert m.time_at_m([50.0, 65.0, 81.0]) == pytest.approx([10.0, 25.0, np.inf])
    with pytest.raises(InputError, match="sample 2: progress must be >= 0 and never go backwards"):
        GVMotion.from_progress([0, 1, 2], [0, 5, 4])
    with pytest.raises(InputError, match="sample 2: times must increase strictly"):
        GVMotion.from_progress([0, 1, 1], [0, 5, 6])
    with pytest.raises(InputError, match="finite"):
        GVMotion.from_progress([0, np.nan], [0, 5])


def test_inconsistent_motion_arrays_are_refused():
    with pytest.raises(ParameterError, match="integral of the speed: segment 0"):
        GVMotion(np.array([0.0, 1.0]), np.array([0.0, 7.0]), np.array([5.0]), np.array([5.0]))
    with pytest.raises(ParameterError, match="speeds must be >= 0: segment 1"):
        GVMotion.from_speeds([0, 1, 2], [1, -1], [1, 1])
    with pytest.raises(ParameterError, match="knot times must increase strictly: knot 2"):
        GVMotion.from_speeds([0, 1, 1], [1, 1], [1, 1])
    with pytest.raises(ParameterError, match="n \\+ 1 >= 2"):
        GVMotion.from_speeds([0.0], [], [])
    with pytest.raises(ParameterError, match="must not be NaN"):
        parse_profile("constant", V, L).progress_m([1.0, np.nan])
    with pytest.raises(ParameterError, match="numbers"):
        parse_profile("constant", V, L).time_at_m("far")


@pytest.mark.parametrize(("spec", "why"), [
    ("", "unknown profile ''"),
    ("Constant", "unknown profile 'Constant'"),
    ("constant:1", "takes no parameters"),
    ("sine", "needs 2 comma-separated numbers, got 0"),
    ("sine:0.3", "needs 2 comma-separated numbers, got 1"),
    ("sine:0.3,60,1", "got 3"),
    ("sine:1,60", "AMP must be a fraction in \\[0, 1\\)"),
    ("sine:-0.1,60", "AMP"),
    ("sine:0.3,0", "PERIOD must be > 0"),
    ("sine:0.3,1e-4", "use a longer PERIOD"),
    ("sine:x,60", "'x' is not a number"),
    ("sine:nan,60", "not a finite number"),
    ("stop-and-go:0,30", "N must be a whole number of stops >= 1"),
    ("stop-and-go:2.5,30", "N must be a whole number"),
    ("stop-and-go:3,0", "DURATION must be > 0"),
    ("stop-and-go:1e9,1", "at most"),
    ("stop:-1,60", "AT_S must be >= 0"),
    ("stop:400,60", "reaches the route's end 400 s after it departs"),
    ("stop:10,-5", "DURATION must be > 0"),
    ("surge:700,500,1.2", "0 <= FROM_M < TO_M <= the route length 2000 m"),
    ("surge:500,2500,1.2", "TO_M"),
    ("surge:500,700,0", "FACTOR must be > 0"),
    ("surge:500,700", "needs 3"),
])
def test_a_malformed_spec_names_itself_and_the_accepted_forms(spec, why):
    with pytest.raises(ParameterError, match=why) as info:
        parse_profile(spec, V, L)
    msg = str(info.value)
    assert f"GV profile {spec!r}" in msg and "\n" not in msg
    assert all(form in msg for form in PROFILE_FORMS)


def test_bad_speed_length_delay_and_spec_type():
    with pytest.raises(ParameterError, match="GV speed"):
        parse_profile("constant", 0.0, L)
    with pytest.raises(ParameterError, match="route length"):
        parse_profile("constant", V, float("nan"))
    with pytest.raises(ParameterError, match="start delay"):
        parse_profile("constant", V, L, start_delay_s=-1.0)
    with pytest.raises(ParameterError, match="must be text"):
        parse_profile(3, V, L)  # type: ignore[arg-type]
