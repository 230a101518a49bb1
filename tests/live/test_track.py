"""GV fixes: checks of a track, synthetic fixes along a route, CSV and GPX track files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from aheadcover.errors import FileFormatError, InputError, ParameterError
from aheadcover.geometry.route import Route
from aheadcover.io.frame import LocalFrame
from aheadcover.live.profiles import parse_profile
from aheadcover.live.track import Fixes, read_track, synthesize_fixes

ROUTE = Route.from_primitives([("straight", 300.0), ("arc", 150.0, np.pi / 2), ("straight", 300.0)])
ORIGIN = (47.397, 8.545)


# ---------------------------------------------------------------------- Fixes
def test_fixes_hold_read_only_arrays():
    f = Fixes([0.0, 1.0, 2.5], [0.0, 5.0, 10.0], [1.0, 1.0, 1.0], speed_mps=[5, 5, 4])
    assert len(f) == 3 and f.duration_s == 2.5 and f.heading_rad is None
    assert f.xy.tolist() == [[0.0, 1.0], [5.0, 1.0], [10.0, 1.0]]
    with pytest.raises(ValueError, match="read-only"):
        f.t_s[0] = 3.0


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"t_s": [0, 1, 0.5, 2]}, "fix 2: time goes backwards: t_s = 0.5 s after 1 s"),
    ({"t_s": [0, 1, 1, 2]}, "fix 2: duplicate timestamp t_s = 1 s \\(the same as fix 1\\)"),
    ({"x_m": [0, np.nan, 2, 3]}, "fix 1: x_m is nan, not a finite number"),
    ({"y_m": [0, 1, 2, np.inf]}, "fix 3: y_m is inf, not a finite number"),
    ({"t_s": [], "x_m": [], "y_m": []}, "fix 0: a track needs at least one fix, got none"),
    ({"x_m": [0, 1, 2]}, "x_m has 3 values for 4 times"),
    ({"speed_mps": [1, 2, -1, 3]}, "fix 2: speed_mps is -1, negative"),
    ({"heading_rad": [0, 0, np.nan, 0]}, "fix 2: heading_rad is nan"),
    ({"t_s": [[0, 1], [2, 3]]}, "t_s must be a 1-D array"),
    ({"t_s": ["a", "b", "c", "d"]}, "t_s must be numbers"),
])
def test_a_bad_track_names_the_first_bad_fix_in_one_line(kwargs, message):
    cols = {"t_s": [0, 1, 2, 3], "x_m": [0, 1, 2, 3], "y_m": [0, 0, 0, 0]} | kwargs
    with pytest.raises(InputError, match=message) as info:
        Fixes(**cols)
    assert "\n" not in str(info.value)


# ---------------------------------------------------------------------- synthetic fixes
def test_noise_free_fixes_lie_on_the_route_at_the_motions_progress():
    m = parse_profile("stop:20,30", 5.0, ROUTE.length_m)
    f = synthesize_fixes(ROUTE, m, 2.0)
    assert f.t_s[0] == 0.0 and f.t_s[1] == 0.5 and f.t_s[-1] <= m.end_time_s
    assert len(f) == math.floor(m.end_time_s * 2) + 1
    assert np.allclose(f.xy, ROUTE.position(m.progress_m(f.t_s)), atol=1e-9)


def test_noise_is_gaussian_with_the_given_sigma_and_seeded():
    m = parse_profile("constant", 5.0, ROUTE.length_m)
    clean = synthesize_fixes(ROUTE, m, 50.0)
    noisy = synthesize_fixes(ROUTE, m, 50.0, gps_noise_m=3.0, seed=7)
    d = noisy.xy - clean.xy
    assert d.shape[0] > 5000
    assert np.std(d[:, 0]) == pytest.approx(3.0, rel=0.05)
    assert np.std(d[:, 1]) == pytest.approx(3.0, rel=0.05)
    assert abs(np.mean(d)) < 0.1
    again = synthesize_fixes(ROUTE, m, 50.0, gps_noise_m=3.0, seed=7)
    assert np.array_equal(again.xy, noisy.xy)
    other = synthesize_fixes(ROUTE, m, 50.0, gps_noise_m=3.0, seed=8)
    assert not np.allclose(other.xy, noisy.xy)


def test_dropping_removes_the_share_asked_keeps_the_first_and_the_noise():
    m = parse_profile("constant", 5.0, ROUTE.length_m)
    full = synthesize_fixes(ROUTE, m, 1.0, gps_noise_m=3.0, seed=3)
    dropped = synthesize_fixes(ROUTE, m, 1.0, gps_noise_m=3.0, seed=3, drop_fraction=0.1)
    assert len(dropped) == len(full) - round(0.1 * len(full))
    assert dropped.t_s[0] == 0.0
    kept = np.isin(full.t_s, dropped.t_s)
    assert np.array_equal(full.xy[kept], dropped.xy)  # the same noise on the fixes kept


def test_a_lateral_excursion_moves_the_fixes_along_the_left_normal():
    m = parse_profile("constant", 5.0, ROUTE.length_m)
    f = synthesize_fixes(ROUTE, m, 1.0, lateral_offset_m=lambda t: np.where(t > 50, -40.0, 0.0))
    p, _, n = ROUTE.frame(m.progress_m(f.t_s))
    off = np.einsum("ij,ij->i", f.xy - p, n)
    assert np.allclose(off, np.where(f.t_s > 50, -40.0, 0.0), atol=1e-9)
    as_array = synthesize_fixes(ROUTE, m, 1.0, lateral_offset_m=np.where(f.t_s > 50, -40.0, 0.0))
    assert np.allclose(as_array.xy, f.xy)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"rate_hz": 0.0}, "fix rate"),
    ({"gps_noise_m": -1.0}, "GPS noise"),
    ({"drop_fraction": 1.0}, "drop fraction must be in \\[0, 1\\)"),
    ({"seed": -1}, "seed must be a whole number"),
    ({"seed": 1.5}, "seed must be a whole number"),
    ({"lateral_offset_m": [1.0, 2.0]}, "lateral offsets must be"),
    ({"lateral_offset_m": lambda t: t * np.nan}, "lateral offset 0 is not finite"),
    ({"rate_hz": 1e6}, "more than 10,000,000"),
])
def test_bad_synthesis_options_are_parameter_errors(kwargs, message):
    m = parse_profile("constant", 5.0, ROUTE.length_m)
    args = {"rate_hz": 1.0} | kwargs
    with pytest.raises(ParameterError, match=message):
        synthesize_fixes(ROUTE, m, **args)


def test_a_motion_longer_than_the_route_is_refused():
    with pytest.raises(ParameterError, match="along a route of"):
        synthesize_fixes(ROUTE, parse_profile("constant", 5.0, 2 * ROUTE.length_m), 1.0)


# ---------------------------------------------------------------------- CSV
def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_csv_in_local_metres_with_optional_columns(tmp_path):
    p = _write(tmp_path, "t.csv", "y_m,T_S,x_m,note,speed_mps\n2,0,1,a,5\n\n3,1,4,b,5.5\n")
    f, frame = read_track(p)
    assert frame is None
    assert f.t_s.tolist() == [0, 1] and f.x_m.tolist() == [1, 4] and f.y_m.tolist() == [2, 3]
    assert f.speed_mps is not None and f.speed_mps.tolist() == [5, 5.5]
    given = LocalFrame(*ORIGIN)
    assert read_track(p, given)[1] is given  # local metres: the frame given is passed through


def test_csv_lat_lon_is_projected_from_the_first_fix_or_a_given_frame(tmp_path):
    lat0, lon0 = ORIGIN
    p = _write(tmp_path, "t.csv", f"t_s,lat,lon\n0,{lat0},{lon0}\n10,{lat0 + 0.001},{lon0}\n"
                                  f"20,{lat0 + 0.001},{lon0 + 0.001}\n")
    f, frame = read_track(p)
    assert frame is not None and (frame.lat0_deg, frame.lon0_deg) == (lat0, lon0)
    assert f.xy[0] == pytest.approx([0.0, 0.0], abs=1e-9)
    # 0.001° of latitude is 111.2 m at 47.4°N; 0.001° of longitude 75.4 m there
    assert f.xy[1] == pytest.approx([0.0, 111.2], abs=0.2)
    assert f.xy[2] - f.xy[1] == pytest.approx([75.4, 0.0], abs=0.2)
    shifted = LocalFrame(lat0 - 0.001, lon0)
    g, frame2 = read_track(p, shifted)
    assert frame2 is shifted and g.xy[0] == pytest.approx([0.0, 111.2], abs=0.2)


@pytest.mark.parametrize(("text", "message"), [
    ("", "is empty"),
    ("t_s,x_m,y_m\n", "no fixes after the header"),
    ("x_m,y_m\n1,2\n", "must be t_s,x_m,y_m or t_s,lat,lon \\(no t_s column\\)"),
    ("t_s,x_m\n1,2\n", "neither x_m,y_m nor lat,lon"),
    ("t_s,x_m,y_m,lat,lon\n1,2,3,4,5\n", "both x_m,y_m and lat,lon"),
    ("t_s,x_m,x_m,y_m\n1,2,3,4\n", "names x_m 2 times"),
    ("t_s,x_m,y_m\n0,1,2\n1,a,3\n", "line 3: t_s, x_m, y_m must be numbers"),
    ("t_s,x_m,y_m\n0,1,2\n1,3\n", "line 3"),
    ("t_s,x_m,y_m\n0,1,2\n1,2,3\n\n0.5,3,4\n", "line 5: time goes backwards"),
    ("t_s,x_m,y_m\n0,1,2\n0,2,3\n", "line 3: duplicate timestamp"),
    ("t_s,x_m,y_m\n0,1,2\n1,nan,3\n", "line 3: x_m is nan"),
    ("t_s,lat,lon\n0,47,nan\n", "line 2: lon is nan"),
    ("t_s,lat,lon\n0,47,8\n1,95,8\n", "latitude 95, outside \\[-90, 90\\]"),
    ("t_s,lat,lon\n0,47,8\n1,-47,8\n", "km from the origin"),
])
def test_a_bad_csv_track_is_a_one_line_file_format_error(tmp_path, text, message):
    p = _write(tmp_path, "bad.csv", text)
    with pytest.raises(FileFormatError, match=message) as info:
        read_track(p)
    assert "\n" not in str(info.value)


def test_track_files_go_through_the_size_limited_reader(tmp_path, monkeypatch):
    p = _write(tmp_path, "t.csv", "t_s,x_m,y_m\n" + "".join(f"{k},{k},0\n" for k in range(100)))
    monkeypatch.setenv("AHEADCOVER_MAX_INPUT_BYTES", "100")
    with pytest.raises(FileFormatError, match="over the limit"):
        read_track(p)
    with pytest.raises(FileFormatError, match="track file not found"):
        read_track(tmp_path / "missing.csv")
    with pytest.raises(FileFormatError, match=r"unknown track file type '\.txt'"):
        read_track(_write(tmp_path, "t.txt", "t_s,x_m,y_m\n"))


# ---------------------------------------------------------------------- GPX
def _gpx(points: str) -> str:
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<gpx xmlns="http://www.topografix.com/GPX/1/1" '
            f'version="1.1" creator="test"><trk><trkseg>{points}</trkseg></trk></gpx>')


def _pt(lat: float, lon: float, time: str | None, extra: str = "") -> str:
    t = f"<time>{time}</time>" if time is not None else ""
    return f'<trkpt lat="{lat}" lon="{lon}"><ele>400</ele>{t}{extra}</trkpt>'


def test_gpx_times_become_seconds_from_the_first_fix(tmp_path):
    lat0, lon0 = ORIGIN
    body = (_pt(lat0, lon0, "2024-05-01T12:00:00Z")
            + _pt(lat0 + 0.001, lon0, "2024-05-01T12:00:10.5Z")
            + _pt(lat0 + 0.002, lon0, "2024-05-01T14:00:30+02:00")  # 12:00:30 UTC
            + _pt(lat0 + 0.003, lon0, "2024-05-01T12:00:40"))  # no zone: UTC
    f, frame = read_track(_write(tmp_path, "t.gpx", _gpx(body)))
    assert f.t_s.tolist() == [0.0, 10.5, 30.0, 40.0]
    assert frame is not None and frame.lat0_deg == lat0
    assert f.y_m == pytest.approx([0.0, 111.2, 222.4, 333.6], abs=0.5)
    assert f.speed_mps is None and f.heading_rad is None


def test_gpx_written_by_gpxpy_with_speed_and_course(tmp_path):
    gpxpy = pytest.importorskip("gpxpy")
    import datetime as dt

    g = gpxpy.gpx.GPX()
    g.version = "1.0"  # GPX 1.0 has <speed> and <course>
    seg = gpxpy.gpx.GPXTrackSegment()
    g.tracks.append(gpxpy.gpx.GPXTrack())
    g.tracks[0].segments.append(seg)
    start = dt.datetime(2024, 5, 1, 8, 0, 0, tzinfo=dt.UTC)
    for k in range(5):
        seg.points.append(gpxpy.gpx.GPXTrackPoint(ORIGIN[0], ORIGIN[1] + 1e-4 * k,
                                                  time=start + dt.timedelta(seconds=2 * k),
                                                  speed=3.8))
        seg.points[-1].course = 90.0  # due east
    f, _ = read_track(_write(tmp_path, "g.gpx", g.to_xml(version="1.0")))
    assert f.t_s.tolist() == [0.0, 2.0, 4.0, 6.0, 8.0]
    assert f.speed_mps is not None and f.speed_mps.tolist() == [3.8] * 5
    assert f.heading_rad is not None and f.heading_rad == pytest.approx([0.0] * 5, abs=1e-12)
    assert np.diff(f.x_m) == pytest.approx([7.54] * 4, abs=0.02)  # 1e-4° of longitude at 47.4°N


@pytest.mark.parametrize(("points", "message"), [
    (_pt(47.0, 8.0, "2024-05-01T12:00:00Z") + _pt(47.001, 8.0, None),
     "trkpt 1 has no <time>; a track needs a time on every point"),
    (_pt(47.0, 8.0, "yesterday"), "trkpt 0 <time> 'yesterday' is not an ISO 8601 date and time"),
    (_pt(47.0, 8.0, "2024-05-01"), "not an ISO 8601 date and time"),
    (_pt(47.0, 8.0, "2024-05-01T12:00:05Z") + _pt(47.001, 8.0, "2024-05-01T12:00:01Z"),
     "trkpt 1: time goes backwards"),
    (_pt(47.0, 8.0, "2024-05-01T12:00:05Z") + _pt(47.001, 8.0, "2024-05-01T12:00:05Z"),
     "trkpt 1: duplicate timestamp"),
    (_pt(47.0, 8.0, "2024-05-01T12:00:05Z") + _pt("nan", 8.0, "2024-05-01T12:00:06Z"),  # type: ignore[arg-type]
     "trkpt 1: lat is nan"),
    ('<trkpt lat="47"><time>2024-05-01T12:00:05Z</time></trkpt>', "trkpt 0 has no 'lon' attribute"),
    (_pt(47.0, 8.0, "2024-05-01T12:00:05Z", "<speed>fast</speed>"), "<speed> 'fast' is not a number"),
    ("", "GPX has no track points"),
])
def test_a_bad_gpx_track_is_a_one_line_file_format_error(tmp_path, points, message):
    with pytest.raises(FileFormatError, match=message) as info:
        read_track(_write(tmp_path, "bad.gpx", _gpx(points)))
    assert "\n" not in str(info.value)


def test_gpx_is_parsed_safely(tmp_path):
    evil = ('<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY a "aaaa">]><gpx xmlns="http://www.'
            'topografix.com/GPX/1/1"><trk><trkseg><trkpt lat="47" lon="8"><time>&a;</time>'
            '</trkpt></trkseg></trk></gpx>')
    with pytest.raises(FileFormatError, match="DOCTYPE/ENTITY"):
        read_track(_write(tmp_path, "evil.gpx", evil))
    with pytest.raises(FileFormatError, match="not well-formed"):
        read_track(_write(tmp_path, "broken.gpx", "<gpx><trk>"))
    with pytest.raises(FileFormatError, match="root element is <kml>"):
        read_track(_write(tmp_path, "k.gpx", "<kml/>"))
