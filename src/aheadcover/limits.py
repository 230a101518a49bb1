"""Limits on the sizes a run may ask for, in one place (docs/quality.md, "Limits").

Every limit is physical or practical, never a guess at what a machine holds: a team flies one
lane of the corridor each, and more than :data:`MAX_UAVS` lanes of one corridor is no plan;
worlds beyond :data:`MAX_OBSTACLES` obstacles take minutes to place by rejection; a sweep
holds its list of trials in memory; threads and workers beyond :data:`MAX_WORKERS` only
oversubscribe a machine; numpy's and OMPL's generators take 32-bit seeds.
"""

from __future__ import annotations

#: Largest random seed (numpy's and OMPL's generators take 32-bit seeds).
MAX_SEED = 2**32 - 1
#: Largest team of UAVs (one lane each).
MAX_UAVS = 100
#: Largest number of random obstacles in a generated world.
MAX_OBSTACLES = 1000
#: Largest number of frames of an animation.
MAX_FRAMES = 10_000
#: Largest number of trials of one sweep or reproduction.
MAX_TRIALS = 100_000
#: Largest number of solver threads or worker processes.
MAX_WORKERS = 256
#: Finest speed tolerance of a minimum-speed search [m/s]: 0.1 mm/s, far below what any
#: autopilot holds (a tolerance of 1e-300 looped for ever).
MIN_TOLERANCE_MPS = 1e-4
#: Coarsest speed tolerance [m/s].
MAX_TOLERANCE_MPS = 100.0
#: Most bisection steps of a minimum-speed search: 2^-40 of the starting bracket, below
#: MIN_TOLERANCE_MPS for any bracket under 100 km/s.
MAX_BISECTION_STEPS = 40
#: Most pieces a path may be split into for rasterising or simulating (each holds a sweep
#: polygon of about 1 KB): a 100 km route at 10 m width needs about 10 000. `route random
#: --max-curvature 1e6` made a route that asked for 25-109 GiB.
MAX_SPLIT_PIECES = 500_000

#: Ranges of the CLI's number options, ``name: (smallest, largest)``, in the option's unit (m,
#: m/s, s, degrees). Values beyond them are no physical problem (a corridor 10^308 m wide, a
#: cell of 10^-300 m, 10^-300 frames a second) and only overflowed or divided by zero.
OPTION_RANGES: dict[str, tuple[float, float]] = {
    "width": (0.1, 1e5),  # m: a corridor up to 100 km wide
    "footprint": (1e-3, 1e5),  # m
    "cell": (1e-3, 1e4),  # m: the memory check then decides what fits
    "gv-speed": (1e-3, 1e3),  # m/s
    "uav-speed": (1e-3, 1e4),  # m/s
    "max-speed": (1e-3, 1e4),  # m/s
    "turn-radius": (1e-3, 1e5),  # m
    "rho": (1e-3, 1e5),  # m
    "radius": (1e-2, 1e7),  # m: route arcs
    "start-radius": (1e-2, 1e7),
    "end-radius": (1e-2, 1e7),
    "length": (1e-3, 1e7),  # m: MAX_ROUTE_LENGTH_M
    "d": (1e-3, 1e7),  # m
    "d-map": (0.0, 1e7),  # m
    "lookahead": (0.0, 1e7),  # m
    "lead-in": (0.0, 1e7),  # m
    "startup-delay": (0.0, 1e7),  # s
    "tracking-error": (0.0, 1e5),  # m
    "step": (1e-2, 1e4),  # m: visibility sampling
    "max-chord-error": (1e-6, 1e4),  # m
    "altitude": (0.1, 1e5),  # m
    "hfov": (1e-3, 179.9),  # degrees
    "vfov": (1e-3, 179.9),  # degrees
    "turn-deg": (1e-3, 3600.0),  # degrees
    "fps": (0.1, 240.0),  # frames per second
    "frames": (1.0, 1e4),
    "time-limit": (1e-3, 1e7),  # s (116 days)
    "solver-time-limit": (1e-3, 1e7),  # s
    "gv-max-speed": (1e-3, 1e3),  # m/s, as gv-speed
    "max-range": (1.0, 1e6),  # m: a UAV link of up to 1000 km
    "fix-rate": (1e-3, 100.0),  # Hz: GNSS receivers report at most tens of fixes a second
    "gps-noise": (0.0, 1e3),  # m
    "drop-fixes": (0.0, 0.99),  # share of the fixes
}
#: Range of a number option not in OPTION_RANGES.
DEFAULT_OPTION_RANGE = (0.0, 1e9)
#: Most customers of an OPTW benchmark file: the pre-solve and solvers hold several n x n
#: float matrices (1.9 GB peak measured at 6000 customers, about 53 bytes per vertex pair).
MAX_OPTW_CUSTOMERS = 10_000
