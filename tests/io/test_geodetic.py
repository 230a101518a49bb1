"""WGS84 route files by type: read into local metres and written back, the frame recorded or
given, the origin check, and unknown types."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pymap3d
import pytest

from aheadcover.errors import FileFormatError
from aheadcover.geometry.route import Route
from aheadcover.io.frame import LocalFrame
from aheadcover.io.geodetic import read_geo_points, read_geo_route, write_geo_route
from aheadcover.io.geojson import route_to_wgs84_geojson


@pytest.mark.parametrize("wrap", ["bare", "feature", "collection"])
def test_geojson_route_in_local_metres(tmp_path: Path, wrap: str, drawn_route_lonlat: np.ndarray,
                                       write_geojson_line: Callable[..., None]) -> None:
    ll = drawn_route_lonlat
    path = tmp_path / "road.geojson"
    write_geojson_line(path, ll.tolist(), wrap)
    xy, frame = read_geo_points(path)
    assert (frame.lat0_deg, frame.lon0_deg) == (ll[0, 1], ll[0, 0])
    assert np.allclose(xy[0], 0.0)
    # against pymap3d directly
    e, n, _ = pymap3d.geodetic2enu(ll[:, 1], ll[:, 0], 0.0, ll[0, 1], ll[0, 0], 0.0)
    assert np.max(np.hypot(xy[:, 0] - e, xy[:, 1] - n)) < 1e-6
    # the drawing's own scale: north extent ~1500 m (the crude degree scale is within 0.5 %)
    assert abs(xy[-1, 1] - 1500.0) < 8.0
    route, _ = read_geo_route(path)
    assert isinstance(route, Route)
    assert abs(route.length_m - np.hypot(*np.diff(xy, axis=0).T).sum()) < 2.0


def test_written_route_reads_back(tmp_path: Path, zurich: LocalFrame, curved_route: Route
                                  ) -> None:
    for ext in ("geojson", "gpx", "kml", "csv"):
        path = tmp_path / f"route.{ext}"
        write_geo_route(curved_route, zurich, path, spacing_m=5.0)
        xy, _ = read_geo_points(path, zurich)
        expect = curved_route.sample(5.0)
        assert xy.shape == expect.shape
        assert np.max(np.hypot(*(xy - expect).T)) < 1e-3, ext  # 1e-9 deg written
    feat = route_to_wgs84_geojson(curved_route, zurich)
    assert feat["properties"]["aheadcover:origin"] == [zurich.lat0_deg, zurich.lon0_deg,
                                                       zurich.alt0_m]
    # the GeoJSON export records its frame: read back without --origin, same local metres
    xy, frame = read_geo_points(tmp_path / "route.geojson")
    assert frame == zurich
    assert np.max(np.hypot(*(xy - curved_route.sample(5.0)).T)) < 1e-3


def test_swap_detected_against_the_origin(tmp_path: Path, zurich: LocalFrame,
                                          write_geojson_line: Callable[..., None]) -> None:
    # [lat, lon] pairs near Zürich read as [lon, lat] land in Somalia: caught by the origin
    path = tmp_path / "swapped.geojson"
    write_geojson_line(path, [[47.3977, 8.5456], [47.3990, 8.5460]])
    with pytest.raises(FileFormatError, match=r"km from the origin.*latitude and longitude look "
                                              r"swapped"):
        read_geo_points(path, zurich)
    far = tmp_path / "far.geojson"
    write_geojson_line(far, [[2.35, 48.85], [2.36, 48.86]])  # Paris, 490 km: allowed
    read_geo_points(far, zurich)
    write_geojson_line(far, [[-0.12, 51.5], [-0.13, 51.5]])  # London
    with pytest.raises(FileFormatError, match="wrong origin"):
        read_geo_points(far, zurich)


def test_unknown_extension_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"unknown WGS84 route file type '\.shp'"):
        read_geo_points(tmp_path / "x.shp")
    with pytest.raises(FileFormatError, match="route file not found"):
        read_geo_points(tmp_path / "x.geojson")
