"""LocalFrame: round trips to within a millimetre over 20 km, the map surface, validation, parsing."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pymap3d
import pytest

from aheadcover.errors import ParameterError
from aheadcover.io.frame import LocalFrame

ORIGINS = [(47.3977419, 8.5455938, 488.0), (-33.8568, 151.2153, 0.0), (0.0, -78.5, 2850.0),
           (69.65, 18.96, 10.0), (-54.8, -68.3, 0.0)]


@pytest.mark.parametrize("origin", ORIGINS)
def test_enu_wgs84_enu_round_trip_within_1mm_over_20km(origin: tuple[float, float, float],
                                                        ring: Callable[..., np.ndarray]) -> None:
    frame = LocalFrame(*origin)
    xy = np.concatenate([ring(r) for r in (1.0, 1000.0, 10_000.0, 20_000.0)])
    # 3-D: exact inverse pair
    u = np.linspace(-40.0, 300.0, xy.shape[0])
    lat, lon, h = frame.to_geodetic(xy[:, 0], xy[:, 1], u)
    e, n, u2 = frame.to_enu(lat, lon, h)
    assert np.max(np.abs(np.stack([e, n, u2], -1) - np.column_stack([xy, u]))) < 1e-3
    # 2-D on the map surface, both ways
    back = frame.lonlat_to_xy(frame.xy_to_lonlat(xy))
    assert np.max(np.hypot(*(back - xy).T)) < 1e-3
    ll = frame.xy_to_lonlat(xy)
    assert np.max(np.abs(frame.xy_to_lonlat(frame.lonlat_to_xy(ll)) - ll)) < 1e-3 / 111_000


def test_surface_points_are_at_origin_height_and_dropping_u_would_fail(
        zurich: LocalFrame, ring: Callable[..., np.ndarray]) -> None:
    xy = ring(20_000.0)
    lat, lon = zurich.xy_to_latlon(xy)
    # the surface inverse lands on the ellipsoid height of the origin …
    e, n, u = pymap3d.geodetic2enu(lat, lon, np.full(lat.shape, zurich.alt0_m), zurich.lat0_deg,
                                   zurich.lon0_deg, zurich.alt0_m)
    assert np.max(np.hypot(e - xy[:, 0], n - xy[:, 1])) < 1e-3
    assert np.all(u < -30.0)  # 20 km away the surface is ~31 m below the tangent plane
    # … whereas the tangent-plane inverse (u = 0) would be ~0.1 m off horizontally
    lat0, lon0, _ = zurich.to_geodetic(xy[:, 0], xy[:, 1])
    e0, n0, _ = zurich.to_enu(lat0, lon0)
    assert np.max(np.hypot(e0 - xy[:, 0], n0 - xy[:, 1])) > 0.05


def test_local_distances_match_geodesic_distances(zurich: LocalFrame) -> None:
    # a 20 km east-west line: local length vs. the geodesic on the WGS84 ellipsoid
    xy = np.array([[-10_000.0, 0.0], [10_000.0, 0.0]])
    ll = zurich.xy_to_lonlat(xy)
    lat1, lon1 = math.radians(ll[0, 1]), math.radians(ll[0, 0])
    lat2, lon2 = math.radians(ll[1, 1]), math.radians(ll[1, 0])
    # Vincenty would be overkill: the geodesic is within 1e-6 of the chord here; check the
    # chord through ECEF, an independent computation
    p1 = np.array(pymap3d.geodetic2ecef(math.degrees(lat1), math.degrees(lon1), zurich.alt0_m))
    p2 = np.array(pymap3d.geodetic2ecef(math.degrees(lat2), math.degrees(lon2), zurich.alt0_m))
    chord = float(np.linalg.norm(p2 - p1))
    assert abs(chord - 20_000.0) / 20_000.0 < 1e-5


def test_frame_validation_and_parse() -> None:
    assert LocalFrame.parse("47.5, 8.25") == LocalFrame(47.5, 8.25)
    assert LocalFrame.parse("47.5,8.25,400").alt0_m == 400.0
    with pytest.raises(ParameterError, match=r"latitude 120 is outside.*swapped"):
        LocalFrame(120.0, 47.0)
    with pytest.raises(ParameterError, match="longitude 200"):
        LocalFrame(47.0, 200.0)
    with pytest.raises(ParameterError, match="LAT,LON"):
        LocalFrame.parse("47.5")
    with pytest.raises(ParameterError, match="numbers"):
        LocalFrame.parse("north,east")
    with pytest.raises(ParameterError, match="finite"):
        LocalFrame(float("nan"), 8.0)
