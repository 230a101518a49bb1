"""WGS84 CSV routes with named latitude/longitude columns: reading, and bad-input errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aheadcover.errors import FileFormatError
from aheadcover.io.frame import LocalFrame
from aheadcover.io.geodetic import read_geo_points
from aheadcover.io.lonlat_csv import read_csv_lonlat


def test_csv_route_with_named_columns(tmp_path: Path, drawn_route_lonlat: np.ndarray) -> None:
    ll = drawn_route_lonlat
    path = tmp_path / "road.csv"
    path.write_text("name,Longitude,Latitude\n" + "".join(
        f"p{i},{float(lon)!r},{float(lat)!r}\n" for i, (lon, lat) in enumerate(ll)))
    assert np.array_equal(read_csv_lonlat(path), ll)
    origin = LocalFrame(47.39, 8.54)
    xy, frame = read_geo_points(path, origin)
    assert frame is origin
    assert np.allclose(frame.xy_to_lonlat(xy), ll, atol=1e-11)


@pytest.mark.parametrize(("text", "match"), [
    ("x,y\n1,2\n3,4\n", "must name one latitude column"),
    ("lat,lon\n47.1,8.1\n", r"1 point\(s\)"),
    ("lat,lon\n47.1,8.1\n47.2,east\n", "line 3: lat and lon must be numbers"),
    ("lat,lon\n147.1,8.1\n47.2,8.2\n", "position 0 has latitude 147.1"),
    ("", "is empty"),
])
def test_bad_csv(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_csv_lonlat(path)
