"""Plain, slow reference implementations used to check the fast ones on small cases."""

from __future__ import annotations

import numpy as np

from aheadcover.geometry.path import ArcPath, advance
from aheadcover.plans.plan import Plan


def reference_cover_times(plan, x, y, footprint_m, orientation="heading", dt_s=None):
    """First time each point is inside the footprint, by sampling the plan in time.

    Samples every ``dt_s`` (default: 0.05 m of flight) and at every piece's ends;
    returns the first sample time at which each point is inside the footprint
    (``inf`` if never). Per-sample loop over all points: slow, obviously correct.
    """
    v = plan.speed_mps
    dt = dt_s if dt_s is not None else 0.05 / v
    half = 0.5 * footprint_m + 1e-9
    times = [np.arange(st, st + ln / v, dt)
             for st, ln in zip(plan.start_time_s, plan.path.length, strict=True)]
    ends = plan.start_time_s + plan.path.length / v
    t = np.unique(np.concatenate([*times, plan.start_time_s, ends]))
    out = np.full(x.shape, np.inf)
    ends_pose = plan.path.piece_ends()
    for tk in t:
        # the piece being flown (or just finished: then the UAV hovers with its end heading)
        i = int(np.clip(np.searchsorted(plan.start_time_s, tk, side="right") - 1, 0,
                        plan.path.n_pieces - 1))
        local = min(max(tk - plan.start_time_s[i], 0.0) * v, plan.path.length[i])
        pth = plan.path
        poses = [advance(pth.x0[i], pth.y0[i], pth.heading0[i], pth.curvature[i], local)]
        if i > 0 and abs(tk - plan.start_time_s[i]) < 1e-12:
            poses.append(tuple(ends_pose[i - 1]))  # corner instant: old heading too
        for px, py, h in poses:
            dx, dy = x - px, y - py
            if orientation == "heading":
                a = dx * np.cos(h) + dy * np.sin(h)
                b = -dx * np.sin(h) + dy * np.cos(h)
            else:
                a, b = dx, dy
            inside = (np.abs(a) <= half) & (np.abs(b) <= half) & np.isinf(out)
            out[inside] = tk
    return out


def reference_sweep(route, width_m, x, y, ds_m=0.01):
    """First arc length whose normal segment passes within ``ds`` of each point (brute force)."""
    s = np.arange(0.0, route.length_m + ds_m, ds_m)
    s[-1] = min(s[-1], route.length_m)
    p, t, n = route.frame(s)
    out = np.full(x.shape, np.inf)
    for k in range(s.size):
        dx, dy = x - p[k, 0], y - p[k, 1]
        along = dx * t[k, 0] + dy * t[k, 1]
        lat = dx * n[k, 0] + dy * n[k, 1]
        hit = (np.abs(along) <= 0.5 * ds_m * (1 + np.abs(lat) * 2 / width_m) + 1e-12) & (
            np.abs(lat) <= 0.5 * width_m) & np.isinf(out)
        out[hit] = s[k]
    return out


def random_plan(rng: np.random.Generator, speed: float) -> Plan:
    """Lines and arcs (some tighter than f/2, like Dubins turns) with corners and waits."""
    segs, labels, earliest = [], [], []
    x, y, h = 0.0, 0.0, rng.uniform(-np.pi, np.pi)
    t = 0.0
    for _ in range(6):
        k = rng.choice([0.0, rng.uniform(-0.05, 0.05), rng.choice([-1, 1]) / rng.uniform(5, 40)])
        ln = rng.uniform(5.0, 120.0)
        seg = ArcPath.from_lengths_curvatures([ln], [k], (x, y, h))
        segs.append(seg)
        labels.append("transit")
        t += ln / speed + rng.choice([0.0, rng.uniform(0, 5)])
        earliest.append(t - ln / speed)
        x, y, h = seg.end_pose()
        h += rng.choice([0.0, rng.uniform(-2, 2)])  # corner
    return Plan.from_segments(segs, labels, speed, earliest)
