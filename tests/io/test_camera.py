"""Camera footprint model: pinhole geometry, its inverse, presets, option resolution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aheadcover.errors import ParameterError
from aheadcover.io.camera import (
    SENSOR_PRESETS,
    SENSOR_SPECS_MM,
    Camera,
    preset,
    resolve_camera,
    resolve_footprint,
)


def test_footprint_matches_similar_triangles() -> None:
    # pinhole: ground extent / altitude = sensor side / focal length
    cam = Camera.from_sensor(23.5, 15.6, 16.0)
    w, h = cam.footprint_m(100.0)
    assert w == pytest.approx(100.0 * 23.5 / 16.0, rel=1e-12)
    assert h == pytest.approx(100.0 * 15.6 / 16.0, rel=1e-12)
    assert cam.square_footprint_m(100.0) == pytest.approx(h)  # the smaller side


def test_ninety_degree_fov_footprint_is_twice_the_altitude() -> None:
    cam = Camera.from_fov_deg(90.0)
    assert cam.vfov_deg == pytest.approx(90.0)
    assert np.allclose(cam.footprint_m([10.0, 50.0]), [[20.0, 100.0], [20.0, 100.0]])


@pytest.mark.parametrize("name", sorted(SENSOR_PRESETS))
def test_altitude_for_footprint_inverts_footprint(name: str) -> None:
    cam = preset(name)
    f = np.array([10.0, 100.0, 250.0])
    h = cam.altitude_for_footprint_m(f)
    assert np.allclose(cam.square_footprint_m(h), f, rtol=1e-12)
    # independent: along the short sensor side, f = h * short / focal
    sw, sh, fl = SENSOR_SPECS_MM[name]
    assert np.allclose(h, f * fl / min(sw, sh), rtol=1e-12)


def test_thesis_footprint_with_a_real_camera() -> None:
    # thesis ch. 3: f = 100 m; with the Sony a6000 16 mm that is ~103 m above ground
    h = float(preset("sony-a6000-16mm").altitude_for_footprint_m(100.0))
    assert h == pytest.approx(100.0 * 16.0 / 15.6)
    assert preset("sony-a6000-16mm").trigger_distance_m(h, 0.2) == pytest.approx(80.0)


def test_resolve_footprint_gives_what_is_missing() -> None:
    cam = Camera.from_fov_deg(80.0, 60.0)
    _, f = resolve_footprint(cam, altitude_m=120.0)
    assert f == pytest.approx(2 * 120.0 * math.tan(math.radians(30.0)))
    h2, f2 = resolve_footprint(cam, footprint_m=f)
    assert h2 == pytest.approx(120.0) and f2 == f
    assert resolve_footprint(cam, 120.0, f) == (120.0, pytest.approx(f))
    assert resolve_footprint(None, footprint_m=100.0) == (None, 100.0)
    assert resolve_footprint(None, 80.0, 100.0) == (80.0, 100.0)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"camera": None}, "give the footprint f"),
    ({"camera": None, "altitude_m": 100.0}, "an altitude alone does not give a footprint"),
    ({"camera": Camera.from_fov_deg(90.0), "altitude_m": 50.0, "footprint_m": 90.0},
     "disagrees"),
    ({"camera": Camera.from_fov_deg(90.0), "altitude_m": -5.0}, "--altitude"),
])
def test_resolve_footprint_errors(kwargs: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        resolve_footprint(**kwargs)


def test_resolve_camera_and_validation() -> None:
    assert resolve_camera() is None
    assert resolve_camera(sensor="gopro-hero4") is SENSOR_PRESETS["gopro-hero4"]
    assert resolve_camera(hfov_deg=70.0).vfov_deg == pytest.approx(70.0)
    with pytest.raises(ParameterError, match="not both"):
        resolve_camera(hfov_deg=70.0, sensor="gopro-hero4")
    with pytest.raises(ParameterError, match="--vfov needs --hfov"):
        resolve_camera(vfov_deg=50.0)
    with pytest.raises(ParameterError, match="not a valid --sensor preset"):
        preset("hasselblad")
    with pytest.raises(ParameterError, match="below 180"):
        Camera.from_fov_deg(180.0)
    with pytest.raises(ParameterError, match="--hfov"):
        Camera.from_fov_deg(0.0)
    with pytest.raises(ParameterError, match="altitude must be finite"):
        Camera.from_fov_deg(60.0).footprint_m([10.0, float("nan")])
    with pytest.raises(ParameterError, match="forward overlap"):
        Camera.from_fov_deg(60.0).trigger_distance_m(100.0, 1.0)
