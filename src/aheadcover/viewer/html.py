"""One self-contained HTML page of a :class:`~aheadcover.viewer.scene.Scene`.

The page embeds plotly.js (from the ``plotly`` package: axes, zoom, pan, hover, legend) and the
run's arrays as base64 binary (no JSON object per cell), plus a small hand-written script
(``viewer.js``: the time slider, the play button, axes and map tiles; ``view_<kind>.js``: what
each kind of run shows). It opens from
disk with no server and no network. A map background is fetched from a tile server only when
the run is in WGS84, a tile URL is given and the browser is online.

The cell layer is precomputed here so the page does the least work per frame: every cell
changes state once — to *seen in time* at its first-seen time, or to *expired* at its expiry —
so the cells are sent sorted by that change time with their final state, and the state of the
whole corridor at time ``t`` is "the first ``k`` cells have changed", ``k`` found by bisection;
moving the slider repaints only the cells between the old and the new ``k``.
"""

from __future__ import annotations

import base64
import json
import os
import re
import zlib
from functools import cache
from importlib import resources
from typing import Any

import numpy as np

from aheadcover.io.atomic import write_text_atomic
from aheadcover.simulation.simulate import IN_TIME_TOLERANCE_S
from aheadcover.viewer.runfile import validate
from aheadcover.viewer.scene import Scene

#: Largest cell layer drawn at one pixel per cell; larger grids are shown in blocks.
MAX_LAYER_PIXELS = 4_000_000
#: Final states of a cell, in the page's colour order.
SEEN, LATE, NEVER = 0, 1, 2
#: OpenStreetMap's standard tiles (used only online, and only when asked for).
OSM_TILES = "https://tile.openstreetmap.org/{z}/{x}/{y}.png"


@cache
def _plotly_js() -> str:
    from plotly.offline import get_plotlyjs

    return str(get_plotlyjs())


def _asset(name: str) -> str:
    return resources.files("aheadcover.viewer").joinpath(name).read_text(encoding="utf-8")


def _viewer_js() -> str:
    """The shared glue (``viewer.js``), every kind of view (``view_*.js``) and the start call."""
    kinds = sorted(f.name for f in resources.files("aheadcover.viewer").iterdir()
                   if f.name.startswith("view_") and f.name.endswith(".js"))
    return "\n".join([_asset("viewer.js"), *(_asset(k) for k in kinds),
                      "window.aheadcoverViewer.start();\n"])


def encode_array(a: np.ndarray, dtype: str, *, delta: bool = False) -> dict[str, Any]:
    """An array for the page: its bytes, deflated when that saves a tenth, in base64.

    Floats are byte-shuffled before deflating (the bytes of equal significance together: the
    high bytes of times and coordinates repeat); ``delta`` sends the differences of an integer
    array (sorted or spatially coherent indices shrink to almost nothing). The page undoes
    each step exactly (``viewer.js``, ``decode``); :func:`decode_array` is the same in Python.
    """
    arr = np.ascontiguousarray(a, dtype=dtype)
    if delta:
        if arr.dtype.kind not in "iu":
            raise ValueError("delta encoding is for integer arrays")
        arr = np.diff(arr.ravel(), prepend=arr.dtype.type(0)).astype(dtype)
    raw = arr.tobytes()
    size = arr.dtype.itemsize
    shuffle = arr.dtype.kind == "f" and size > 1
    body = np.frombuffer(raw, np.uint8).reshape(-1, size).T.tobytes() if shuffle else raw
    packed = zlib.compress(body, 6)
    codec = "deflate" if len(packed) < 0.9 * len(raw) else "raw"
    return {"dtype": dtype, "shape": list(np.shape(a)), "codec": codec,
            "shuffle": shuffle and codec == "deflate", "delta": delta,
            "b64": base64.b64encode(packed if codec == "deflate" else raw).decode("ascii")}


def decode_array(d: dict[str, Any]) -> np.ndarray:
    """The inverse of :func:`encode_array` (what the page computes)."""
    data = base64.b64decode(d["b64"])
    if d["codec"] == "deflate":
        data = zlib.decompress(data)
    dt = np.dtype(d["dtype"])
    if d["shuffle"]:
        data = np.frombuffer(data, np.uint8).reshape(dt.itemsize, -1).T.tobytes()
    arr = np.frombuffer(data, dtype=dt)
    if d["delta"]:
        arr = np.cumsum(arr, dtype=dt)
    return arr.reshape(d["shape"])


def _lonlat(scene: Scene, xy: np.ndarray) -> np.ndarray:
    """``(n, 2)`` local metres → lon/lat (NaN rows stay NaN)."""
    assert scene.frame is not None
    out = np.full(xy.shape, np.nan)
    ok = np.all(np.isfinite(xy), axis=1)
    if ok.any():
        out[ok] = scene.frame.xy_to_lonlat(xy[ok])
    return out


def _scale(scene: Scene) -> tuple[float, float]:
    """Degrees per metre east and north at the origin (1, 1 for a local run)."""
    if scene.frame is None:
        return 1.0, 1.0
    ll = scene.frame.xy_to_lonlat(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    return float(ll[1, 0] - ll[0, 0]), float(ll[2, 1] - ll[0, 1])


def cell_layer(scene: Scene) -> dict[str, Any]:
    """The cells sorted by the time they change state, with their final state and layer pixel.

    Returns a mapping with ``order_t`` (change times, ascending), ``final`` (:data:`SEEN`,
    :data:`LATE`, :data:`NEVER`), ``pixel`` (index into the layer image), ``slack`` (expiry −
    first seen [s], ``inf`` unless seen in time), and the layer's ``nx``, ``ny``, ``block``.
    """
    a = scene.arrays
    seen = a["cell_seen_s"].astype(float)
    exp = a["cell_expiry_s"].astype(float)
    in_time = seen <= exp + IN_TIME_TOLERANCE_S  # CoverageResult.covered
    change = np.where(in_time, seen, exp)
    final = np.where(in_time, SEEN, np.where(np.isfinite(seen), LATE, NEVER)).astype(np.uint8)
    order = np.argsort(change, kind="stable")
    g = scene.meta["grid"]
    nx, ny = int(g["nx"]), int(g["ny"])
    block = 1
    while (-(-nx // block)) * (-(-ny // block)) > MAX_LAYER_PIXELS:
        block += 1
    lx, ly = -(-nx // block), -(-ny // block)
    flat = a["cell_flat"].astype(np.int64)
    pixel = (flat // nx // block) * lx + (flat % nx) // block
    slack = np.where(in_time, exp - seen, np.inf)
    return {"order_t": change[order], "final": final[order], "pixel": pixel[order],
            "slack": slack[order], "nx": lx, "ny": ly, "block": block}


def page_data(scene: Scene, tiles: str | None = None) -> dict[str, Any]:
    """Everything the page's script reads, JSON-safe (arrays as base64)."""
    validate(scene)
    lonlat = scene.frame is not None
    arrays: dict[str, Any] = {}
    for name, arr in scene.arrays.items():
        if name.startswith("cell_"):  # the cells go as the sorted layer below
            continue
        a = np.asarray(arr)
        if lonlat and a.ndim == 2 and a.shape[1] >= 2 and (name.endswith("_xy")):
            a = _lonlat(scene, a.astype(float))
        elif lonlat and a.ndim == 2 and name.endswith(("_rows", "_track")):
            a = a.astype(float).copy()
            for c in range(1, a.shape[1] - 1, 2):  # (x, y) column pairs after the time
                a[:, c:c + 2] = _lonlat(scene, a[:, c:c + 2])
        arrays[name] = encode_array(a, "float64" if a.dtype.kind == "f" else "int32")
    meta = dict(scene.meta)
    if "cell_flat" in scene.arrays:  # any kind with cells: the page's sorted layer of them
        layer = cell_layer(scene)
        min_slack = np.minimum(np.minimum.accumulate(layer["slack"]), 1e30)
        arrays.update({"layer_t": encode_array(layer["order_t"], "float64"),
                       "layer_final": encode_array(layer["final"], "uint8"),
                       "layer_pixel": encode_array(layer["pixel"], "int32", delta=True),
                       "layer_min_slack": encode_array(min_slack, "float32")})
        g = meta["grid"]
        x1 = g["x0"] + g["nx"] * g["cell_m"]
        y1 = g["y0"] + g["ny"] * g["cell_m"]
        corners = np.array([[g["x0"], g["y0"]], [x1, y1]], dtype=float)
        if lonlat:
            corners = _lonlat(scene, corners)
        meta["layer"] = {"nx": layer["nx"], "ny": layer["ny"], "block": layer["block"],
                         "x0": float(corners[0, 0]), "y0": float(corners[0, 1]),
                         "x1": float(corners[1, 0]), "y1": float(corners[1, 1])}
    origin = None if scene.frame is None else [scene.frame.lat0_deg, scene.frame.lon0_deg]
    return {"kind": scene.kind, "meta": meta, "lonlat": lonlat, "origin": origin,
            "scale": _scale(scene), "tiles": tiles if lonlat else None, "arrays": arrays}


def render_html(scene: Scene, tiles: str | None = None) -> str:
    """The page as one string.

    Parameters
    ----------
    scene : Scene
    tiles : str, optional
        Tile URL template with ``{z}``, ``{x}``, ``{y}`` (e.g. :data:`OSM_TILES`) for a map
        background of a WGS84 run, fetched only when the browser is online; default none.
    """
    data = json.dumps(page_data(scene, tiles), allow_nan=False, separators=(",", ":"))
    data = data.replace("</", "<\\/")  # never close the script element early
    title = str(scene.meta.get("title", "aheadcover run"))
    safe_title = title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    parts = {"TITLE": safe_title, "CSS": _asset("viewer.css"),
             "PLOTLY": _plotly_js().replace("</script", "<\\/script"), "DATA": data,
             "VIEWER": _viewer_js()}
    # one pass over the template only: inserted text is never searched for placeholders
    return re.sub(r"\{\{(TITLE|CSS|PLOTLY|DATA|VIEWER)\}\}", lambda m: parts[m.group(1)],
                  _asset("page.html"))


def write_html(scene: Scene, path: str | os.PathLike[str], tiles: str | None = None) -> int:
    """Write the page atomically (nothing half-written on an error); returns its size [bytes]."""
    text = render_html(scene, tiles)
    write_text_atomic(path, text)
    return len(text.encode())
