"""Run files: a :class:`~aheadcover.viewer.scene.Scene` saved to disk and read back.

A run file is a NumPy ``.npz`` archive (zip, compressed, no pickles): one array per scene array
plus ``__header__``, the UTF-8 JSON of ``{"format": "aheadcover-run", "version": 1, "kind",
"meta", "origin", "written_by"}``. Reading checks the format and version and validates the
arrays, so a file from another version, a truncated file or an empty run is a one-line
:class:`~aheadcover.errors.FileFormatError`, never a half-built view.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from aheadcover.errors import FileFormatError, InputError
from aheadcover.io.atomic import write_bytes_atomic
from aheadcover.io.frame import LocalFrame
from aheadcover.viewer.scene import KINDS, Scene, need_array, validate_cells

FORMAT = "aheadcover-run"
#: Version of the run-file layout this release writes and reads.
VERSION = 1
_HEADER = "__header__"


def save_run(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scene`` to ``path`` atomically (an existing file is replaced only when done)."""
    from aheadcover import __version__

    validate(scene, str(path))
    frame = scene.frame
    header = {"format": FORMAT, "version": VERSION, "kind": scene.kind, "meta": scene.meta,
              "origin": None if frame is None else [frame.lat0_deg, frame.lon0_deg, frame.alt0_m],
              "written_by": f"aheadcover {__version__}"}
    blob = np.frombuffer(json.dumps(header, allow_nan=False).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    arrays: dict[str, Any] = {_HEADER: blob, **scene.arrays}
    np.savez_compressed(buf, **arrays)
    write_bytes_atomic(path, buf.getvalue())


def load_run(path: str | os.PathLike[str]) -> Scene:
    """Read a run file written by :func:`save_run`; refuse anything else in one line."""
    name = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise FileFormatError(f"cannot read {name}: {exc.strerror or exc}") from None
    if not data:
        raise FileFormatError(f"{name} is empty: not an aheadcover run file")
    if not data.startswith(b"PK"):
        raise FileFormatError(f"{name} is not an aheadcover run file (write one with "
                              "--run-out on cover, or view a mission file)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            if _HEADER not in npz.files:
                raise FileFormatError(f"{name} is a zip archive but not an aheadcover run file")
            header = json.loads(npz[_HEADER].tobytes().decode())
            arrays = {k: npz[k] for k in npz.files if k != _HEADER}
    except FileFormatError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, ValueError, OSError, KeyError,
            UnicodeDecodeError) as exc:
        raise FileFormatError(f"{name} is truncated or damaged ({type(exc).__name__}); "
                              "write it again") from None
    return _scene_from(header, arrays, name)


def _scene_from(header: Any, arrays: dict[str, np.ndarray], name: str) -> Scene:
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise FileFormatError(f"{name} is not an aheadcover run file")
    version = header.get("version")
    if version != VERSION:
        by = header.get("written_by", "another aheadcover")
        raise FileFormatError(f"{name} is a run file of version {version!r} (written by {by}); "
                              f"this aheadcover reads version {VERSION}: write it again")
    kind = header.get("kind")
    if kind not in KINDS:
        raise FileFormatError(f"{name}: unknown run kind {kind!r}")
    meta = header.get("meta")
    if not isinstance(meta, dict):
        raise FileFormatError(f"{name}: the run file has no metadata")
    origin = header.get("origin")
    try:
        frame = None if origin is None else LocalFrame(*[float(v) for v in origin])
        scene = Scene(str(kind), meta, arrays, frame)
    except (InputError, TypeError, ValueError) as exc:
        raise FileFormatError(f"{name}: {exc}") from None
    validate(scene, name)
    return scene


def validate(scene: Scene, name: str = "the run") -> None:
    """Check that a scene has every array its kind needs, with consistent shapes.

    Known-route and mission scenes are checked here; every other kind by the ``validate``
    function of its own module, ``aheadcover.viewer.<kind>``.
    """
    if scene.kind == "mission":
        xy = need_array(scene, name, "item_xy", 2)
        if len(scene.meta.get("items", [])) != xy.shape[0]:
            raise FileFormatError(f"{name}: the mission's items and positions differ in number")
        return
    if scene.kind != "known":
        import importlib

        importlib.import_module(f"aheadcover.viewer.{scene.kind}").validate(scene, name)
        return
    validate_cells(scene, name)
    n_uav = int(scene.meta.get("uavs", 0))
    if n_uav < 1:
        raise FileFormatError(f"{name} holds an empty run (no UAV): nothing to view")
    for k in range(n_uav):
        need_array(scene, name, f"uav{k}_rows", 4)
    need_array(scene, name, "gv_track", 3)
    need_array(scene, name, "deadline_track", 5)
