"""The local East-North-Up frame at a WGS84 origin, and the check of longitude/latitude pairs.

aheadcover plans in local metres (``x`` east, ``y`` north). Routes and worlds
drawn on a map come in WGS84 longitude/latitude; :class:`LocalFrame` projects
them to the ENU tangent frame at an origin (the first route point, or one the
user gives) and back, with :mod:`pymap3d` (WGS84 ellipsoid, vectorised).

Horizontal points live on the ellipsoid-height surface ``h = alt0_m`` of the
origin, not on the tangent plane: a point 20 km from the origin lies about
31 m below the plane, and dropping that ``u`` would move it by ~10 cm on the
way back. :meth:`LocalFrame.xy_to_lonlat` therefore inverts on the surface (a
fixed-point iteration on ``u`` that converges by a factor ``d/R`` per step), so
``lonlat → xy → lonlat`` and ``xy → lonlat → xy`` both round-trip to well under
a millimetre over 20 km (tested).

This is the bottom of the WGS84 files: every format module (:mod:`aheadcover.io.geojson`,
:mod:`aheadcover.io.gpx`, :mod:`aheadcover.io.kml`, :mod:`aheadcover.io.lonlat_csv`) checks its
positions with :func:`validate_lonlat` and writes :data:`DEG_DECIMALS` decimals; the dispatch by
file type is :mod:`aheadcover.io.geodetic`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import FileFormatError, ParameterError

FloatArray = NDArray[np.float64]

#: Largest distance of a point from the frame origin [m]. The ENU tangent frame is
#: accurate far beyond this (scale error ~ (d/R)²/6 = 1e-4 at 500 km); the limit is
#: there to catch a wrong ``--origin`` or swapped latitude/longitude early.
MAX_LOCAL_RADIUS_M = 500_000.0

#: Fixed-point iterations of the surface inverse (each gains a factor ~d/R).
_SURFACE_ITERATIONS = 4

#: Decimal places of degrees written to GeoJSON/GPX/KML (1e-9 deg ≈ 0.1 mm).
DEG_DECIMALS = 9


# ---------------------------------------------------------------------- the frame
@dataclass(frozen=True)
class LocalFrame:
    """A local East-North-Up frame at a WGS84 origin.

    Parameters
    ----------
    lat0_deg, lon0_deg : float
        Origin latitude and longitude [deg], WGS84.
    alt0_m : float
        Origin ellipsoidal height [m]; local horizontal points lie on the surface
        of this height. Missions use it as the home altitude (AMSL is taken equal
        to ellipsoidal height: aheadcover has no geoid model).
    """

    lat0_deg: float
    lon0_deg: float
    alt0_m: float = 0.0

    def __post_init__(self) -> None:
        lat = _finite("origin latitude", self.lat0_deg)
        lon = _finite("origin longitude", self.lon0_deg)
        alt = _finite("origin altitude", self.alt0_m)
        if not -90.0 <= lat <= 90.0:
            hint = " (latitude and longitude swapped?)" if -90.0 <= lon <= 90.0 else ""
            raise ParameterError(f"origin latitude {lat:g} is outside [-90, 90]{hint}")
        if not -180.0 <= lon <= 180.0:
            raise ParameterError(f"origin longitude {lon:g} is outside [-180, 180]")
        object.__setattr__(self, "lat0_deg", lat)
        object.__setattr__(self, "lon0_deg", lon)
        object.__setattr__(self, "alt0_m", alt)

    @classmethod
    def parse(cls, text: str) -> LocalFrame:
        """Parse ``"LAT,LON"`` or ``"LAT,LON,ALT"`` (degrees, metres), e.g. a ``--origin``."""
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) not in (2, 3):
            raise ParameterError(f"origin must be LAT,LON or LAT,LON,ALT, got {text!r}")
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise ParameterError(f"origin must be numbers LAT,LON[,ALT], got {text!r}") from None
        return cls(*vals)

    # ------------------------------------------------------------------ 3-D
    def to_enu(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike | None = None
               ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Geodetic → local ENU (vectorised).

        Parameters
        ----------
        lat_deg, lon_deg : array_like
            Latitude and longitude [deg].
        alt_m : array_like, optional
            Ellipsoidal height [m]; default the origin's ``alt0_m``.

        Returns
        -------
        e_m, n_m, u_m : ndarray
            East, north, up [m].
        """
        lat = np.asarray(lat_deg, dtype=float)
        lon = np.asarray(lon_deg, dtype=float)
        alt = np.full(np.broadcast(lat, lon).shape, self.alt0_m) if alt_m is None \
            else np.asarray(alt_m, dtype=float)
        e, n, u = pymap3d.geodetic2enu(lat, lon, alt, self.lat0_deg, self.lon0_deg, self.alt0_m)
        return np.asarray(e, float), np.asarray(n, float), np.asarray(u, float)

    def to_geodetic(self, e_m: ArrayLike, n_m: ArrayLike, u_m: ArrayLike | None = None
                    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Local ENU → geodetic (vectorised), the exact inverse of :meth:`to_enu`.

        Parameters
        ----------
        e_m, n_m : array_like
            East and north [m].
        u_m : array_like, optional
            Up [m] along the origin's normal; default 0 (the tangent plane). For
            points on the map surface use :meth:`xy_to_lonlat` instead.

        Returns
        -------
        lat_deg, lon_deg, alt_m : ndarray
            Latitude, longitude [deg], ellipsoidal height [m].
        """
        e = np.asarray(e_m, dtype=float)
        n = np.asarray(n_m, dtype=float)
        u = np.zeros(np.broadcast(e, n).shape) if u_m is None else np.asarray(u_m, dtype=float)
        lat, lon, alt = pymap3d.enu2geodetic(e, n, u, self.lat0_deg, self.lon0_deg, self.alt0_m)
        return np.asarray(lat, float), np.asarray(lon, float), np.asarray(alt, float)

    # ------------------------------------------------------------------ 2-D (map surface)
    def lonlat_to_xy(self, lonlat_deg: ArrayLike) -> FloatArray:
        """``(N, 2)`` longitude/latitude [deg] → ``(N, 2)`` local ``x`` east, ``y`` north [m].

        Points are taken at the origin's height ``alt0_m`` (elevations of route
        files are ignored: plans are 2-D).
        """
        ll = np.asarray(lonlat_deg, dtype=float).reshape(-1, 2)
        e, n, _ = self.to_enu(ll[:, 1], ll[:, 0])
        return np.stack([e, n], axis=-1)

    def xy_to_lonlat(self, xy_m: ArrayLike) -> FloatArray:
        """``(N, 2)`` local metres → ``(N, 2)`` longitude/latitude [deg] on the map surface.

        Finds the point at height ``alt0_m`` whose ENU east/north are ``xy``: the
        inverse of :meth:`lonlat_to_xy` (not of the tangent plane).
        """
        lat, lon = self.xy_to_latlon(xy_m)
        return np.stack([lon, lat], axis=-1)

    def xy_to_latlon(self, xy_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Local metres → ``(lat_deg, lon_deg)`` arrays on the surface ``h = alt0_m``."""
        xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(xy)):
            raise ParameterError("local coordinates must be finite")
        e, n = xy[:, 0], xy[:, 1]
        u = -(e**2 + n**2) / (2.0 * 6_371_000.0)  # first guess: the sphere's drop
        target_e, target_n = e, n
        for _ in range(_SURFACE_ITERATIONS):
            lat, lon, _ = self.to_geodetic(target_e, target_n, u)
            e2, n2, u2 = self.to_enu(lat, lon)  # the surface point below (e, n, u)
            # move the query so that the surface point lands on (e, n)
            target_e = target_e + (e - e2)
            target_n = target_n + (n - n2)
            u = u2
        lat, lon, _ = self.to_geodetic(target_e, target_n, u)
        return lat, lon

    def check_near(self, xy_m: FloatArray, what: str, lonlat_deg: FloatArray | None = None
                   ) -> None:
        """Raise :class:`FileFormatError` if a point is beyond :data:`MAX_LOCAL_RADIUS_M`.

        When the points given as ``lonlat_deg`` would be near the origin with
        latitude and longitude exchanged, the message says so.
        """
        d = np.hypot(xy_m[:, 0], xy_m[:, 1])
        if d.size == 0 or float(d.max()) <= MAX_LOCAL_RADIUS_M:
            return
        k = int(np.argmax(d))
        hint = "wrong origin?"
        if lonlat_deg is not None and np.all(np.abs(lonlat_deg[:, 0]) <= 90.0):
            swapped = self.lonlat_to_xy(lonlat_deg[:, ::-1])
            if float(np.hypot(swapped[:, 0], swapped[:, 1]).max()) <= MAX_LOCAL_RADIUS_M:
                hint = "latitude and longitude look swapped"
        raise FileFormatError(
            f"{what}: point {k} is {d[k] / 1000:.0f} km from the origin ({self.lat0_deg:.6f}, "
            f"{self.lon0_deg:.6f}); local frames are limited to {MAX_LOCAL_RADIUS_M / 1000:.0f} km "
            f"— {hint}")


# ---------------------------------------------------------------------- validation
def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return v


def validate_lonlat(lonlat_deg: ArrayLike, where: str, order: str = "lonlat") -> FloatArray:
    """Check ``(N, 2)`` longitude/latitude pairs [deg]; return them as a float array.

    Parameters
    ----------
    lonlat_deg : (N, 2) array_like
        Longitude, latitude [deg].
    where : str
        Prefix naming the file and field for error messages.
    order : {'lonlat', 'named'}
        ``'lonlat'``: the file stores positions as ``[lon, lat]`` (GeoJSON, KML),
        so a latitude beyond ±90 whose longitude would be a valid latitude is
        reported as a likely swap. ``'named'``: the file names its fields
        (GPX attributes, CSV headers), so only ranges are checked.
    """
    ll = np.asarray(lonlat_deg, dtype=float).reshape(-1, 2)
    bad = ~np.isfinite(ll).all(axis=1)
    if np.any(bad):
        raise FileFormatError(f"{where}: position {int(np.argmax(bad))} is not finite")
    lat_bad = np.abs(ll[:, 1]) > 90.0
    if np.any(lat_bad):
        k = int(np.argmax(lat_bad))
        msg = f"{where}: position {k} has latitude {ll[k, 1]:g}, outside [-90, 90]"
        if order == "lonlat" and abs(ll[k, 0]) <= 90.0:
            msg += ("; positions must be [longitude, latitude] — this looks like "
                    "[latitude, longitude]")
        raise FileFormatError(msg)
    lon_bad = np.abs(ll[:, 0]) > 180.0
    if np.any(lon_bad):
        k = int(np.argmax(lon_bad))
        raise FileFormatError(f"{where}: position {k} has longitude {ll[k, 0]:g}, "
                              "outside [-180, 180]")
    return ll
