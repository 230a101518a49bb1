"""Environment: random worlds (ch. 5.5), GeoJSON round trip, and one-line input errors."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, box

from aheadcover.errors import FileFormatError, InputError, ParameterError
from aheadcover.selective.environment import (
    THESIS_START_FINISH_M,
    Environment,
    WorldError,
    random_environment,
)

from ._worlds import small_world


@pytest.mark.parametrize("n", [0, 20, 60, 100])
def test_random_world_matches_thesis_setting(n: int) -> None:
    env = random_environment(n, seed=7)
    assert env.n_obstacles == n
    assert env.start_finish_distance_m == pytest.approx(THESIS_START_FINISH_M, abs=1e-9)
    # start top left, finish bottom right (Fig. 5.4)
    assert env.start_m[0] < env.finish_m[0] and env.start_m[1] > env.finish_m[1]
    world = env.world
    for o in env.obstacles:
        assert world.contains(o)
        assert o.distance(Point(env.start_m)) >= 60.0 - 1e-9
        assert o.distance(Point(env.finish_m)) >= 60.0 - 1e-9
    for a, b in itertools.combinations(env.obstacles, 2):
        assert a.distance(b) >= 10.0 - 1e-6  # the gap: no overlaps, disjoint holes


def test_random_world_is_seeded_and_passable() -> None:
    a = random_environment(100, seed=11)
    b = random_environment(100, seed=11)
    c = random_environment(100, seed=12)
    coords = [np.asarray(o.exterior.coords) for o in a.obstacles]
    assert all(np.array_equal(p, np.asarray(q.exterior.coords))
               for p, q in zip(coords, b.obstacles, strict=True))
    assert not np.array_equal(coords[0], np.asarray(c.obstacles[0].exterior.coords))
    # obstacles grown by half the minimum passage leave start and finish connected
    free = a.world.difference(shapely.union_all([o.buffer(12.5) for o in a.obstacles]))
    parts = list(getattr(free, "geoms", [free]))
    assert any(g.intersects(Point(a.start_m)) and g.intersects(Point(a.finish_m))
               for g in parts)


def test_geojson_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    env = small_world()
    p = tmp_path / "w.geojson"
    env.save(p)
    doc = json.loads(p.read_text())
    kinds = sorted(f["properties"]["kind"] for f in doc["features"])
    assert kinds.count("obstacle") == 5 and "route" in kinds
    assert {f["geometry"]["type"] for f in doc["features"]} == {"Polygon", "Point", "LineString"}
    back = Environment.load(p)
    assert back.bounds_m == env.bounds_m
    assert back.start_m == env.start_m and back.finish_m == env.finish_m
    for o, q in zip(env.obstacles, back.obstacles, strict=True):
        assert o.equals_exact(q, 1e-9)
    assert back.route is not None and env.route is not None
    s = np.linspace(0, env.route.length_m, 50)
    np.testing.assert_allclose(back.route.position(s), env.route.position(s), atol=1e-9)


def test_plain_geojson_without_kinds_reads_polygons_as_obstacles(tmp_path) -> None:  # type: ignore[no-untyped-def]
    env = small_world(with_route=False)
    doc = env.to_geojson()
    for f in doc["features"]:
        if f["properties"]["kind"] == "obstacle":
            f["properties"] = {}
    back = Environment.from_geojson(doc)
    assert back.n_obstacles == 5


def _one_line(exc: BaseException) -> None:
    msg = str(exc)
    assert msg and "\n" not in msg
    assert isinstance(exc, InputError)


def test_self_intersecting_obstacle_is_rejected() -> None:
    bowtie = [(100, 100), (200, 200), (200, 100), (100, 200)]
    with pytest.raises(WorldError, match="obstacle 0: invalid polygon") as ei:
        Environment((0, 0, 500, 500), (bowtie,), (10, 10), (400, 400))
    _one_line(ei.value)


@pytest.mark.parametrize("start, finish, match", [
    ((150, 150), (400, 400), "start .* inside"),
    ((10, 10), (150, 120), "finish .* inside"),
    ((-5, 10), (400, 400), "start .* outside the world"),
])
def test_start_or_finish_in_obstacle_or_outside(start, finish, match) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(WorldError, match=match) as ei:
        Environment((0, 0, 500, 500), (box(100, 100, 200, 200),), start, finish)
    _one_line(ei.value)


@pytest.mark.parametrize("text, match", [
    ("{not json", "invalid JSON"),
    ('{"type": "Feature"}', "not a GeoJSON FeatureCollection"),
    ('{"type": "FeatureCollection", "features": []}', "exactly one boundary"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": '
     '{"kind": "start"}, "geometry": {"type": "Polygon", "coordinates": [[[0,0],[1,0],[1,1]]]}}]}',
     "must be a Point"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": '
     '{"kind": "obstacle"}, "geometry": {"type": "Polygon", "coordinates": [[["a",0],[1,0],[1,1]]]}}]}',
     "coordinates must be numbers"),
])
def test_malformed_geojson(tmp_path, text: str, match: str) -> None:  # type: ignore[no-untyped-def]
    p = tmp_path / "bad.geojson"
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match) as ei:
        Environment.load(p)
    _one_line(ei.value)


def test_missing_file_is_a_file_format_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(FileFormatError, match="world file not found"):
        Environment.load(tmp_path / "nope.geojson")


@pytest.mark.parametrize("kwargs", [
    {"side_min_m": 0.0}, {"side_max_m": -1.0}, {"start_finish_m": 0.0}, {"margin_m": math.inf},
    {"keepout_m": -3.0},
])
def test_non_positive_sizes(kwargs) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ParameterError) as ei:
        random_environment(10, seed=0, **kwargs)
    _one_line(ei.value)


def test_negative_obstacle_count() -> None:
    with pytest.raises(ParameterError, match=">= 0"):
        random_environment(-1, seed=0)


def test_free_space_orientation_suits_cgal() -> None:
    free = small_world().free_space()
    assert shapely.is_ccw(free.exterior)
    assert all(not shapely.is_ccw(h) for h in free.interiors)
    assert len(free.interiors) == 5
