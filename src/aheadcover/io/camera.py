"""Camera model: ground footprint from altitude and field of view, and back.

The thesis models the UAV's camera as a square footprint of side ``f`` on the
ground (ch. 3.2, "fixed-size square optical footprint with sides of length f").
Users know other things — flight altitude and the camera's field of view, or
the camera itself — so this module converts between them for a nadir-pointing
pinhole camera over flat ground:

    width_m  = 2 h tan(hfov / 2)      (across the image's horizontal axis)
    height_m = 2 h tan(vfov / 2)      (across its vertical axis)

A rectangular image contains a square of side ``min(width_m, height_m)``
whatever the direction of flight, so **the square footprint is the smaller
side**: ``f = min(width, height)``; and the altitude that gives a wanted ``f``
is ``h = f / (2 tan(min(hfov, vfov) / 2))``. The camera is assumed mounted
"landscape" (long image side across track), so the along-track image extent is
the short side, ``f``, and a trigger distance of ``f (1 − overlap)`` tiles the
sweep without gaps.

Sensor presets are taken from QGroundControl's camera list,
``src/Camera/CameraMetaData.json`` in https://github.com/mavlink/qgroundcontrol
(sensor width and height [mm], focal length [mm]); their fields of view are
``2 atan(sensor / (2 focal))``. They are examples: check your own lens.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import ParameterError, check_choice, check_positive

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Camera:
    """A nadir pinhole camera.

    Parameters
    ----------
    hfov_rad : float
        Full horizontal field of view [rad], in (0, π).
    vfov_rad : float
        Full vertical field of view [rad], in (0, π).
    name : str
        Label (preset name or ``"custom"``).
    """

    hfov_rad: float
    vfov_rad: float
    name: str = "custom"

    def __post_init__(self) -> None:
        for field in ("hfov_rad", "vfov_rad"):
            v = check_positive(f"camera {field[:4]}", getattr(self, field))
            if not v < math.pi:
                raise ParameterError(f"camera {field[:4]} must be below 180 deg, got "
                                     f"{math.degrees(v):g} deg")
            object.__setattr__(self, field, v)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_fov_deg(cls, hfov_deg: float, vfov_deg: float | None = None,
                     name: str = "custom") -> Camera:
        """From full fields of view [deg]; ``vfov_deg`` defaults to ``hfov_deg`` (square)."""
        h = check_positive("--hfov", hfov_deg)
        v = h if vfov_deg is None else check_positive("--vfov", vfov_deg)
        if not (h < 180.0 and v < 180.0):
            raise ParameterError(f"fields of view must be below 180 deg, got {h:g} x {v:g}")
        return cls(math.radians(h), math.radians(v), name)

    @classmethod
    def from_sensor(cls, sensor_width_mm: float, sensor_height_mm: float,
                    focal_length_mm: float, name: str = "custom") -> Camera:
        """From the sensor size and focal length [mm]: ``fov = 2 atan(side / (2 focal))``."""
        w = check_positive("sensor width", sensor_width_mm)
        h = check_positive("sensor height", sensor_height_mm)
        fl = check_positive("focal length", focal_length_mm)
        return cls(2.0 * math.atan(w / (2.0 * fl)), 2.0 * math.atan(h / (2.0 * fl)), name)

    # ------------------------------------------------------------------ queries
    @property
    def hfov_deg(self) -> float:
        """Horizontal field of view [deg]."""
        return math.degrees(self.hfov_rad)

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view [deg]."""
        return math.degrees(self.vfov_rad)

    def footprint_m(self, altitude_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Ground footprint ``(width_m, height_m)`` at height ``altitude_m`` above ground [m]."""
        h = _positive_array("altitude", altitude_m)
        return (2.0 * h * math.tan(self.hfov_rad / 2.0),
                2.0 * h * math.tan(self.vfov_rad / 2.0))

    def square_footprint_m(self, altitude_m: ArrayLike) -> FloatArray:
        """The thesis's square footprint side ``f`` [m]: the smaller image side on the ground."""
        w, h = self.footprint_m(altitude_m)
        return np.minimum(w, h)

    def altitude_for_footprint_m(self, footprint_m: ArrayLike) -> FloatArray:
        """Height above ground [m] at which :meth:`square_footprint_m` equals ``footprint_m``."""
        f = _positive_array("footprint", footprint_m)
        return f / (2.0 * math.tan(min(self.hfov_rad, self.vfov_rad) / 2.0))

    def trigger_distance_m(self, altitude_m: float, forward_overlap: float = 0.0) -> float:
        """Camera trigger distance along track [m] for a forward overlap in ``[0, 1)``.

        The along-track image extent is the short side ``f`` (landscape mounting),
        so images every ``f (1 - overlap)`` leave no gap along a sweep.
        """
        ov = float(forward_overlap)
        if not 0.0 <= ov < 1.0:
            raise ParameterError(f"forward overlap must be in [0, 1), got {forward_overlap!r}")
        return float(self.square_footprint_m(altitude_m)) * (1.0 - ov)


def _positive_array(name: str, value: ArrayLike) -> FloatArray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not np.all(np.isfinite(a) & (a > 0.0)):
        raise ParameterError(f"{name} must be finite and > 0 [m], got {value!r}")
    return a


#: Sensor presets ``name → (sensor width mm, sensor height mm, focal length mm)``, copied
#: from QGroundControl ``src/Camera/CameraMetaData.json`` (see the module docstring).
SENSOR_SPECS_MM: dict[str, tuple[float, float, float]] = {
    "sony-a6000-16mm": (23.5, 15.6, 16.0),
    "sony-rx100ii-28mm": (13.2, 8.8, 10.4),
    "canon-s100": (7.6, 5.7, 5.2),
    "gopro-hero4": (6.17, 4.55, 2.98),
    "parrot-sequoia-rgb": (6.17, 4.63, 4.9),
}

#: Camera presets built from :data:`SENSOR_SPECS_MM`.
SENSOR_PRESETS: dict[str, Camera] = {
    name: Camera.from_sensor(*spec, name=name) for name, spec in SENSOR_SPECS_MM.items()
}


def preset(name: str) -> Camera:
    """The camera preset ``name`` (one of :data:`SENSOR_PRESETS`)."""
    check_choice("--sensor preset", name, tuple(SENSOR_PRESETS))
    return SENSOR_PRESETS[name]


def resolve_camera(hfov_deg: float | None = None, vfov_deg: float | None = None,
                   sensor: str | None = None) -> Camera | None:
    """The camera the user described: ``--sensor`` preset or ``--hfov``/``--vfov``, or None.

    Raises :class:`ParameterError` if both a preset and fields of view are given,
    or ``--vfov`` without ``--hfov``.
    """
    if sensor is not None:
        if hfov_deg is not None or vfov_deg is not None:
            raise ParameterError("give either --sensor or --hfov/--vfov, not both")
        return preset(sensor)
    if hfov_deg is None:
        if vfov_deg is not None:
            raise ParameterError("--vfov needs --hfov")
        return None
    return Camera.from_fov_deg(hfov_deg, vfov_deg)


def resolve_footprint(camera: Camera | None, altitude_m: float | None = None,
                      footprint_m: float | None = None,
                      rel_tol: float = 1e-6) -> tuple[float | None, float]:
    """Fill in altitude or footprint from the other, so users can give what they know.

    Parameters
    ----------
    camera : Camera or None
        The camera; needed unless only ``footprint_m`` is given.
    altitude_m : float, optional
        Flight height above ground [m].
    footprint_m : float, optional
        Square footprint side ``f`` [m].
    rel_tol : float
        Relative tolerance when both are given and must agree.

    Returns
    -------
    altitude_m : float or None
        None only when neither a camera nor an altitude was given.
    footprint_m : float
    """
    if altitude_m is None and footprint_m is None:
        raise ParameterError("give the footprint f, or an altitude with a camera "
                             "(--hfov/--vfov or --sensor)")
    if camera is None:
        if footprint_m is None:
            raise ParameterError("an altitude alone does not give a footprint: add --hfov/--vfov "
                                 "or --sensor")
        return (None if altitude_m is None else check_positive("--altitude", altitude_m),
                check_positive("footprint", footprint_m))
    if altitude_m is None:
        f = check_positive("footprint", footprint_m)  # type: ignore[arg-type]
        return float(camera.altitude_for_footprint_m(f)), f
    h = check_positive("--altitude", altitude_m)
    f_cam = float(camera.square_footprint_m(h))
    if footprint_m is not None:
        f = check_positive("footprint", footprint_m)
        if abs(f - f_cam) > rel_tol * f:
            raise ParameterError(f"footprint {f:g} m disagrees with altitude {h:g} m and camera "
                                 f"{camera.name} (f = {f_cam:.4g} m); give one of them")
    return h, f_cam
