import numpy as np
import shapely
from hypothesis import given
from hypothesis import strategies as st

from aheadcover.geometry.grid import Grid


@given(st.integers(0, 10_000), st.booleans())
def test_scan_conversion_matches_shapely(seed, conservative):
    rng = np.random.default_rng(seed)
    grid = Grid(-5.3, -2.1, 1.5, 60, 50)
    pts = rng.uniform([-10, -8], [90, 80], size=(12, 2))
    hull = shapely.convex_hull(shapely.MultiPoint(pts))
    ring = np.asarray(hull.exterior.coords)[:-1]
    if ring.shape[0] < 3:
        return
    poly = ring[None]
    pid, flat = grid.cells_in_polygons(poly, conservative=conservative)
    assert np.all(pid == 0) and np.unique(flat).size == flat.size
    allc = np.arange(grid.size)
    cx, cy = grid.centres(allc)
    if conservative:
        c = grid.cell_m / 2
        boxes = shapely.box(cx - c, cy - c, cx + c, cy + c)
        want = allc[shapely.intersects(boxes, hull)]
        assert set(want) <= set(flat)
    else:
        inside = shapely.contains_xy(hull, cx, cy)
        boundary = shapely.distance(hull.boundary, shapely.points(cx, cy)) < 1e-6
        got = np.zeros(grid.size, bool)
        got[flat] = True
        assert np.all(got[inside & ~boundary]) and not np.any(got[~inside & ~boundary])
