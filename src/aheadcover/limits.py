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
