"""Animated GIF of a run: the vehicle, the deadline, the UAV footprint and the cells.

Cells turn covered (dark) or expired (light) as time passes. Frames are drawn with matplotlib
(Agg) and written with Pillow.
"""

from __future__ import annotations

import io
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch, Polygon
from PIL import Image

from aheadcover.errors import ParameterError, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.io.atomic import replace_from_temp, write_bytes_atomic
from aheadcover.limits import MAX_FRAMES
from aheadcover.plans.plan import Plan
from aheadcover.plotting.coverage import COVERED, EXPIRED, PLAN, ROUTE
from aheadcover.plotting.style import block_max
from aheadcover.simulation.simulate import CoverageResult, cell_states_at

PENDING = "#eeeeee"
GV = "#009E73"
DEADLINE = "#D55E00"


def frame_states(result: CoverageResult, t: float) -> np.ndarray:
    """State of every cell at time ``t``: 0 seen (in time) by then, 1 expired unseen, 2 neither."""
    return cell_states_at(result.cover_time_s, result.raster.expiry_s, t)


def _write_mp4(images: list[Image.Image], path: Path, fps: float) -> None:
    """Pipe RGB frames to ffmpeg (H.264, yuv420p) into a temporary file, then rename it.

    An ffmpeg failure or an interruption leaves an existing ``path`` untouched and no
    temporary file behind (:func:`~aheadcover.io.atomic.replace_from_temp`).
    """
    w, h = images[0].size

    def encode(tmp: Path) -> None:
        cmd = ["ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
               "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-", "-vf",
               "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", "-f", "mp4", str(tmp)]
        proc = subprocess.run(cmd, input=b"".join(im.tobytes() for im in images),
                              capture_output=True, check=False)
        if proc.returncode != 0:
            msg = proc.stderr.decode(errors="replace").strip().splitlines()
            raise ParameterError(f"ffmpeg failed: {msg[-1] if msg else proc.returncode}")

    replace_from_temp(path, encode, suffix=".mp4")


def animation_suffix(path: str | Path) -> str:
    """``.gif`` or ``.mp4`` from ``path``; anything else is a :class:`ParameterError`.

    Checked by the CLI before any planning, and here before any drawing.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ParameterError(f"cannot write an animation as {suffix or 'a file without a suffix'} "
                             f"({path}); use .gif or .mp4")
    return suffix


def check_frames_memory(frames: int, pixels: float, bytes_per_pixel: int) -> None:
    """Refuse an animation whose frames, all held until written, would not fit the memory limit.

    A GIF frame holds 1 byte a pixel, an MP4 frame 3.
    """
    from aheadcover.resources import check_memory

    per = pixels * bytes_per_pixel + 4096
    check_memory(f"an animation of {frames:,} frames", frames * per,
                 f"{frames:,} frames of {pixels:,.0f} pixels",
                 "use fewer --frames or raise --max-memory")


def _deadline_ends(corridor: Corridor, t: float,
                   deadline_m: Callable[[float], float] | None) -> np.ndarray:
    if deadline_m is None:
        return corridor.deadline(t)
    s = min(max(float(deadline_m(t)), 0.0), corridor.length_m)
    p, _, n = corridor.route.frame(s)
    h = 0.5 * corridor.width_m
    return np.stack([p + h * n, p - h * n])


def _gv_at(corridor: Corridor, t: float,
           gv_xy: Callable[[float], tuple[float, float] | None] | None
           ) -> tuple[float, float] | None:
    if gv_xy is not None:
        return gv_xy(t)
    s_gv = float(corridor.gv_s(t))
    if s_gv < 0:
        return None
    x, y = corridor.route.position(s_gv)
    return float(x), float(y)


def animate_coverage(result: CoverageResult, path: str | Path, frames: int = 80,
                     fps: float = 12.0, dpi: int = 80, width_in: float = 7.0,
                     deadline_m: Callable[[float], float] | None = None,
                     gv_xy: Callable[[float], tuple[float, float] | None] | None = None) -> int:
    """Write a GIF (or an MP4 when ``path`` ends in .mp4 and ffmpeg is installed) of the run.

    ``deadline_m(t)`` and ``gv_xy(t)`` place the deadline (its arc length [m]) and the vehicle
    (a point, or None before it appears) at time ``t`` [s]; default the corridor's schedule
    (a live replay passes the actual ones). Returns the number of frames.
    """
    n = int(check_positive("frames", frames))
    if not 1 <= n <= MAX_FRAMES:
        raise ParameterError(f"frames must be a whole number in 1..{MAX_FRAMES}, got {frames!r}")
    check_positive("fps", fps)
    suffix = animation_suffix(path)
    mp4 = suffix == ".mp4"
    if mp4 and shutil.which("ffmpeg") is None:
        raise ParameterError("writing MP4 needs ffmpeg on the PATH; write a .gif instead")
    ras = result.raster
    g = ras.grid
    corridor = ras.corridor
    plan = result.plan
    if not isinstance(plan, Plan):
        raise ParameterError("animations show one UAV; simulate a single plan")
    t_end = max(corridor.end_time_s, min(plan.end_time_s, 2 * corridor.end_time_s))
    times = np.linspace(0.0, t_end, n)
    aspect = (g.ny / max(g.nx, 1))
    height_in = float(np.clip(width_in * aspect, 3, 9)) + 0.5
    check_frames_memory(n, width_in * dpi * height_in * dpi, 3 if mp4 else 1)
    fig, ax = plt.subplots(figsize=(width_in, height_in), dpi=dpi, constrained_layout=True)
    img = np.full(g.size, -1, dtype=np.int8)
    img[ras.flat] = 2
    small, k = block_max(img.reshape(g.ny, g.nx))
    extent = (g.x0, g.x0 + small.shape[1] * k * g.cell_m, g.y0, g.y0 + small.shape[0] * k * g.cell_m)
    im = ax.imshow(np.ma.masked_less(small, 0), origin="lower", extent=extent,
                   cmap=ListedColormap([COVERED, EXPIRED, PENDING]), vmin=0, vmax=2,
                   interpolation="nearest")
    route_pts = corridor.route.sample(max(1.0, corridor.length_m / 2000))
    ax.plot(route_pts[:, 0], route_pts[:, 1], color=ROUTE, lw=0.6)
    rows = plan.sample(max(1.0, plan.distance_m / 20000))
    (trail,) = ax.plot([], [], color=PLAN, lw=0.8)
    (deadline,) = ax.plot([], [], color=DEADLINE, lw=2.0)
    (gv,) = ax.plot([], [], marker="o", color=GV, ms=6, ls="none")
    foot = Polygon(np.zeros((4, 2)), closed=True, fill=False, ec=PLAN, lw=1.5)
    ax.add_patch(foot)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend(handles=[Patch(color=COVERED, label="seen in time"),
                       Patch(color=EXPIRED, label="expired"),
                       Patch(color=PENDING, label="not yet due"),
                       Patch(color=DEADLINE, label="deadline"), Patch(color=GV, label="vehicle"),
                       Patch(color=PLAN, label="UAV, footprint")], loc="best", fontsize=7)
    title = ax.set_title("")
    half = 0.5 * result.footprint_m
    corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=float) * half
    images = []
    for t in times:
        img[ras.flat] = frame_states(result, float(t))
        im.set_data(np.ma.masked_less(block_max(img.reshape(g.ny, g.nx))[0], 0))
        k = np.searchsorted(rows[:, 0], t, side="right")
        trail.set_data(rows[:k, 1], rows[:k, 2])
        d = _deadline_ends(corridor, float(t), deadline_m)
        deadline.set_data(d[:, 0], d[:, 1])
        where = _gv_at(corridor, float(t), gv_xy)
        gv.set_data(*([[where[0]], [where[1]]] if where is not None else [[], []]))
        x, y, h = (float(v) for v in plan.pose_at(float(t)))
        if result.orientation == "heading":
            c, s = np.cos(h), np.sin(h)
            pts = corners @ np.array([[c, s], [-s, c]])
        else:
            pts = corners
        foot.set_xy(pts + np.array([x, y]))
        done = np.mean(img[ras.flat] == 0)
        title.set_text(f"t = {t:6.1f} s   seen in time so far: {100 * done:5.1f} % of the corridor")
        fig.canvas.draw()
        buf = np.asarray(fig.canvas.buffer_rgba())[:, :, :3]  # type: ignore[attr-defined]
        if mp4:
            images.append(Image.fromarray(buf.copy()))
        else:
            images.append(Image.fromarray(buf).convert("P", palette=Image.Palette.ADAPTIVE,
                                                       colors=64))
    plt.close(fig)
    if mp4:
        _write_mp4(images, Path(path), fps)
        return len(images)
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0, optimize=False)
    write_bytes_atomic(path, out.getvalue())
    return len(images)
