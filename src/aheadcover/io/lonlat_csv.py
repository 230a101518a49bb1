"""WGS84 routes as CSV with named latitude/longitude columns, in and out (degrees).

Reading finds the latitude and longitude columns by their header names, in any order
and case, and ignores the other columns; writing produces ``lat,lon`` rows with
:data:`~aheadcover.io.frame.DEG_DECIMALS` decimals, atomically. (Routes in local metres,
``x_m,y_m``, are :mod:`aheadcover.io.routes`.)
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from aheadcover.errors import FileFormatError
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.frame import DEG_DECIMALS, FloatArray, validate_lonlat
from aheadcover.io.inputs import read_input_text

LAT_NAMES = ("lat", "latitude", "lat_deg", "latitude_deg")
LON_NAMES = ("lon", "lng", "long", "longitude", "lon_deg", "longitude_deg")


def read_csv_lonlat(path: str | Path) -> FloatArray:
    """A CSV with named latitude/longitude columns as ``(N, 2)`` longitude/latitude [deg].

    The header must name one latitude column (``lat``, ``latitude``, ``lat_deg``)
    and one longitude column (``lon``, ``lng``, ``long``, ``longitude``,
    ``lon_deg``), in any order and case; other columns are ignored.
    """
    path = Path(path)
    rows = list(csv.reader(io.StringIO(read_input_text(path, "route"))))
    if not rows:
        raise FileFormatError(f"{path} is empty")
    header = [h.strip().lower() for h in rows[0]]
    ilat = [i for i, h in enumerate(header) if h in LAT_NAMES]
    ilon = [i for i, h in enumerate(header) if h in LON_NAMES]
    if len(ilat) != 1 or len(ilon) != 1:
        raise FileFormatError(f"{path}: CSV header must name one latitude column (lat) and one "
                              f"longitude column (lon), got {','.join(rows[0])!r}")
    out = []
    for n, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            out.append((float(row[ilon[0]]), float(row[ilat[0]])))
        except (IndexError, ValueError):
            raise FileFormatError(f"{path}, line {n}: lat and lon must be numbers") from None
    if len(out) < 2:
        raise FileFormatError(f"{path}: {len(out)} point(s); a route needs at least 2")
    return validate_lonlat(np.asarray(out), f"{path}", order="named")


def write_csv_lonlat(lonlat_deg: ArrayLike, path: str | Path) -> None:
    """Write ``(N, 2)`` longitude/latitude [deg] as CSV rows ``lat,lon`` [deg], atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["lat", "lon"])
    for lon, lat in np.asarray(lonlat_deg, dtype=float).reshape(-1, 2):
        w.writerow([f"{lat:.{DEG_DECIMALS}f}", f"{lon:.{DEG_DECIMALS}f}"])
    write_text_atomic(path, buf.getvalue())
