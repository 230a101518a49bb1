"""The viewer's pages in a real browser: Debian's chromium driven by Playwright.

Every page opens from disk with the network off; the slider is moved to the start, the middle
and the end; what the page says (its own state) and what it shows (screenshot pixels) are
checked against the simulator's result at those times. Playwright never downloads a browser
here: it drives ``/usr/bin/chromium`` (``.ci/run`` installs Debian's package when missing and
sets ``AHEADCOVER_BROWSER_TESTS=required``, so a missing browser fails in CI instead of
skipping).
"""

from __future__ import annotations

import http.server
import io
import os
import shutil
import threading
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from tests.helpers import small_random_route

from aheadcover.coverage import cover
from aheadcover.geometry.corridor import Corridor
from aheadcover.io.frame import LocalFrame
from aheadcover.io.missions.build import mission_items
from aheadcover.io.missions.formats import write_qgc_plan
from aheadcover.plans.registry import make_planner
from aheadcover.viewer.html import write_html
from aheadcover.viewer.scene import cell_states, known_scene, mission_file_scene

CHROMIUM = os.environ.get("AHEADCOVER_CHROMIUM", "/usr/bin/chromium")
#: The flags this machine's closed network needs (env notes: no background connections).
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
COLOURS = {0: (0, 158, 115), 1: (230, 159, 0), 2: (170, 51, 119), "pending": (221, 221, 221)}
DEADLINE = (0xD5, 0x5E, 0x00)
UAV = (0x00, 0x72, 0xB2)


def _have_browser() -> bool:
    return shutil.which(CHROMIUM) is not None or Path(CHROMIUM).is_file()


if not _have_browser():
    if os.environ.get("AHEADCOVER_BROWSER_TESTS") == "required":
        raise RuntimeError(f"the browser tests need chromium at {CHROMIUM}; .ci/run installs "
                           "Debian's package (apt-get install chromium)")
    pytest.skip(f"no chromium at {CHROMIUM} (apt-get install chromium; .ci/run does)",
                allow_module_level=True)

sync_api = pytest.importorskip("playwright.sync_api")


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


class Page:
    """One page opened from disk, with every network request refused and recorded."""

    def __init__(self, browser, path: Path, offline: bool = True, allow: str | None = None):
        self.ctx = browser.new_context(viewport={"width": 1200, "height": 800},
                                       device_scale_factor=1)
        self.ctx.set_offline(offline)
        self.requests: list[str] = []
        self.errors: list[str] = []

        def route(r) -> None:
            url = r.request.url
            if url.startswith("file://") or url.startswith("data:") or url.startswith("blob:"):
                r.continue_()
            elif allow is not None and url.startswith(allow):
                self.requests.append(url)
                r.continue_()
            else:
                self.requests.append(url)
                r.abort()

        self.ctx.route("**/*", route)
        self.page = self.ctx.new_page()
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(path.as_uri())
        self.page.wait_for_function("window.aheadcoverView && window.aheadcoverView.ready",
                                    timeout=60_000)

    def slide(self, where: str) -> dict:
        """Move the slider as a user would (keyboard Home/End, or dragged to the middle)."""
        s = self.page.locator("#time")
        if where == "start":
            s.focus()
            self.page.keyboard.press("Home")
        elif where == "end":
            s.focus()
            self.page.keyboard.press("End")
        else:
            box = s.bounding_box()
            assert box is not None
            self.page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        self.page.evaluate("() => window.aheadcoverView.drawn")
        self.page.wait_for_timeout(50)
        return dict(self.page.evaluate("window.aheadcoverView.state"))

    def slide_checking_cells(self, where: str, scene) -> dict:
        """:meth:`slide`, then check the page's cell counts and its layer image's pixels against
        the library's states of ``scene``'s cells at the page's time; the page's state."""
        st = self.slide(where)
        want = tuple(int(v) for v in np.bincount(cell_states(scene, float(st["t"])), minlength=3))
        assert (st["seen"], st["expired"], st["pending"]) == want, (where, st["t"])
        assert st["late"] + st["never"] == st["expired"]
        layer = self.page.evaluate("window.aheadcoverView.layerCounts()")
        assert (layer["seen"], layer["late"] + layer["never"], layer["pending"]) == want
        return st

    def to_pixel(self, x: float, y: float) -> tuple[int, int]:
        px, py = self.page.evaluate(f"window.aheadcoverView.toPixel({float(x)!r}, {float(y)!r})")
        return round(px), round(py)

    def shot(self) -> np.ndarray:
        from PIL import Image

        return np.asarray(Image.open(io.BytesIO(self.page.screenshot())).convert("RGB"))

    def close(self) -> None:
        self.ctx.close()


def _near(img: np.ndarray, px: int, py: int, colour, r: int = 4, tol: int = 40) -> bool:
    h, w, _ = img.shape
    patch = img[max(0, py - r):min(h, py + r + 1), max(0, px - r):min(w, px + r + 1)].astype(int)
    return bool(np.any(np.all(np.abs(patch - np.array(colour)) <= tol, axis=-1)))


def _run(seed: int, planner: str, speed: float, uavs: int = 1):
    route = small_random_route(seed, width_m=200.0, length_m=800.0)
    corridor = Corridor(route, width_m=200.0, gv_speed_mps=4.0, footprint_m=60.0, d_map_m=300.0)
    return cover(corridor, make_planner(planner, uavs=uavs), speed, cell_m=4.0)


CASES = {
    "local": (21, "trimmed", 11.0, 1, None),
    "wgs84": (22, "conformal", 9.0, 1, LocalFrame(-33.8688, 151.2093, 30.0)),
    "team": (23, "conformal", 7.0, 2, None),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_known_view_matches_the_simulation(browser, tmp_path, case) -> None:
    seed, planner, speed, uavs, frame = CASES[case]
    result = _run(seed, planner, speed, uavs)
    scene = known_scene(result, frame=frame)
    path = tmp_path / "run.html"
    write_html(scene, path)
    page = Page(browser, path)
    plans = result.plan.plans if uavs > 1 else (result.plan,)
    corridor = result.raster.corridor

    def geo(xy):
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return xy if frame is None else frame.xy_to_lonlat(xy)

    metre = 1.0 if frame is None else 1.0 / 111_000  # tolerance unit
    try:
        times = []
        for where in ("start", "middle", "end"):
            st = page.slide_checking_cells(where, scene)
            t = float(st["t"])
            times.append(t)
            for u, p in enumerate(plans):
                x, y, _ = p.pose_at(t)
                got = np.array([st["uav"][u]["x"], st["uav"][u]["y"]])
                assert np.hypot(*(got - geo([x, y])[0])) < 1.0 * metre
            d = geo(corridor.deadline(t))
            assert np.max(np.abs(np.array(st["deadline"]) - d)) < 1.0 * metre
            s_gv = float(corridor.gv_s(t))
            if s_gv < 0:
                assert st["gv"] is None
            else:
                g = geo(corridor.route.position(s_gv))[0]
                assert np.hypot(st["gv"]["x"] - g[0], st["gv"]["y"] - g[1]) < 1.0 * metre
            img = page.shot()
            # the deadline on the screen: points along it (the UAV or the vehicle may hide one)
            ends = np.array(st["deadline"])
            hits = sum(_near(img, *page.to_pixel(*(ends[0] + u * (ends[1] - ends[0]))), DEADLINE,
                             r=2, tol=30) for u in (0.1, 0.3, 0.5, 0.7, 0.9))
            assert hits >= 3, f"the deadline shows at {hits} of 5 points at {where}"
            for u in range(uavs):
                px, py = page.to_pixel(st["uav"][u]["x"], st["uav"][u]["y"])
                colour = UAV if u == 0 else (0xCC, 0x79, 0xA7)
                assert _near(img, px, py, colour, r=6), f"no UAV {u + 1} marker at {where}"
            _check_cell_pixels(page, img, scene, t, geo)
        assert times[0] == 0.0 and 0 < times[1] < times[2]
        assert times[2] == pytest.approx(scene.meta["t_end_s"])
        assert page.errors == [] and page.requests == []
    finally:
        page.close()


def test_a_tracking_margin_shows_the_camera_footprint_around_the_planned_one(browser, tmp_path
                                                                             ) -> None:
    """With a tracking (wind) margin the plan uses the effective footprint; the page draws the
    camera's own square around it, both centred on the UAV, of the two sizes."""
    result = _run(26, "conformal", 10.0)  # planned and judged with f = 60 m
    scene = known_scene(result, camera_footprint_m=70.0)
    path = tmp_path / "wind.html"
    write_html(scene, path)
    page = Page(browser, path)
    try:
        st = page.slide("middle")
        traces = page.page.evaluate(
            "document.getElementById('plot').data.map(d => [d.name, d.x, d.y])")
        byname = {n: np.column_stack([x, y]) for n, x, y in traces}
        cam = next(v for k, v in byname.items() if k.startswith("UAV camera footprint"))
        foot = byname["UAV footprint"]
        centre = np.array([st["uav"][0]["x"], st["uav"][0]["y"]])
        for square, side in ((cam, 70.0), (foot, 60.0)):
            r = np.hypot(*(square[:4] - centre).T)
            np.testing.assert_allclose(r, side / np.sqrt(2.0), rtol=1e-9)
        assert page.errors == []
    finally:
        page.close()


def _check_cell_pixels(page: Page, img: np.ndarray, scene, t: float, geo) -> None:
    """Cells sampled by state show their state's colour on screen (lines and the footprints are
    drawn over some: at least 70 % of 40)."""
    states = cell_states(scene, t)
    seen = scene.arrays["cell_seen_s"]
    exp = scene.arrays["cell_expiry_s"]
    final = np.where(seen <= exp + 1e-9, 0, np.where(np.isfinite(seen), 1, 2))
    g = scene.meta["grid"]
    flat = scene.arrays["cell_flat"]
    xy = np.column_stack([g["x0"] + (flat % g["nx"] + 0.5) * g["cell_m"],
                          g["y0"] + (flat // g["nx"] + 0.5) * g["cell_m"]])
    rng = np.random.default_rng(int(t * 10) + 1)
    for state in (0, 1, 2):
        idx = np.flatnonzero(states == state)
        if idx.size < 20:
            continue
        pick = rng.choice(idx, 40, replace=False)
        ok = 0
        for i in pick:
            want = COLOURS["pending"] if state == 2 else COLOURS[int(final[i])]
            px, py = page.to_pixel(*geo(xy[i])[0])
            ok += _near(img, px, py, want, r=0, tol=12)
        assert ok >= 28, f"{ok}/40 cells of state {state} show their colour at t = {t:.1f} s"


def test_mission_view_steps_through_the_items(browser, tmp_path) -> None:
    result = _run(24, "conformal", 10.0)
    mission = mission_items(result.plan, LocalFrame(59.3293, 18.0686, 20.0), 50.0)
    plan = tmp_path / "m.plan"
    write_qgc_plan(mission, plan)
    path = tmp_path / "m.html"
    write_html(mission_file_scene(plan), path)
    page = Page(browser, path)
    try:
        first = page.slide("start")
        assert first["item"] == 0 and first["name"] == "NAV_TAKEOFF"
        last = page.slide("end")
        assert last["item"] == len(mission.items) - 1
        assert last["command"] == mission.items[-1].command
        speeds = [i for i, it in enumerate(mission.items) if it.kind == "speed"]
        assert speeds, "a mission sets its speed"
        row = page.page.locator(f"#item-{speeds[0]}").inner_text()
        assert f"speed {mission.items[speeds[0]].params[1]:g} m/s" in row
        mid = page.slide("middle")
        assert 0 < mid["item"] < last["item"]
        it = mission.items[mid["item"]]
        assert mid["command"] == it.command
        row = page.page.locator(f"#item-{mid['item']}")
        assert "current" in (row.get_attribute("class") or "")
        if mid["x"] is not None:
            lon, lat = mid["x"], mid["y"]
            assert (lat, lon) == pytest.approx((it.lat_deg, it.lon_deg), abs=1e-6)
            px, py = page.to_pixel(lon, lat)
            assert _near(page.shot(), px, py, (0xD5, 0x5E, 0x00), r=9)
        assert page.errors == [] and page.requests == []
    finally:
        page.close()


class _Tiles(http.server.BaseHTTPRequestHandler):
    """A tile server on loopback: the same PNG for every tile; records the paths asked for."""

    got: ClassVar[list[str]] = []
    png = b""

    def do_GET(self) -> None:
        type(self).got.append(self.path)
        self.send_response(200)
        self.send_header("Content-Type", "image/png")
        self.send_header("Content-Length", str(len(self.png)))
        self.end_headers()
        self.wfile.write(self.png)

    def log_message(self, *args) -> None:
        pass


def test_map_tiles_only_when_online(browser, tmp_path) -> None:
    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (256, 256), (40, 200, 240)).save(buf, format="PNG")
    _Tiles.png, _Tiles.got = buf.getvalue(), []
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Tiles)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"
    try:
        result = _run(25, "conformal", 9.0)
        path = tmp_path / "geo.html"
        write_html(known_scene(result, frame=LocalFrame(46.5197, 6.6323, 400.0)), path,
                   tiles=base + "/{z}/{x}/{y}.png")
        offline = Page(browser, path, offline=True)
        offline.page.wait_for_timeout(500)
        # at most the one probe tile is asked for (and refused; the browser logs that as a
        # failed resource, nothing else): the background stays plain
        assert len(offline.requests) <= 1
        assert all(e.startswith("Failed to load resource") for e in offline.errors)
        assert len(offline.errors) <= 1
        assert offline.page.evaluate("window.aheadcoverView.tiles") == 0
        offline.close()
        assert _Tiles.got == []
        online = Page(browser, path, offline=False, allow=base)
        online.page.wait_for_function("window.aheadcoverView.tiles > 0", timeout=10_000)
        assert _Tiles.got and all(p.count("/") == 3 and p.endswith(".png") for p in _Tiles.got)
        n = online.page.evaluate("window.aheadcoverView.tiles")
        assert 1 <= n <= 36
        st = online.slide("end")  # the cell layer still follows the slider above the tiles
        layer = online.page.evaluate("window.aheadcoverView.layerCounts()")
        assert layer["pending"] == st["pending"] and layer["seen"] == st["seen"]
        img = online.shot()
        assert np.any(np.all(img == np.array([40, 200, 240]), axis=-1)) or \
            np.any(np.all(np.abs(img.astype(int) - [40, 200, 240]) < 30, axis=-1))
        assert online.errors == []
        online.close()
    finally:
        server.shutdown()
