"""The thesis's settings used as defaults, in one place (issue 17, review §8.4).

Each chapter of the thesis runs its simulations with one set of parameters; the library's
defaults are those, named here and imported wherever a signature or a command-line option
needs one, so that a default is written once. Values with their sources:

* chapter 3 (Tables 3.1, 3.2; Fig. 3.6–3.8): ``w = 400 m``, ``f = 100 m``, ``v_gv = 5 m/s``;
* chapter 4 (ch. 4.4, Fig. 4.1–4.4): ``d_map = 500 m``, ``w = 300 m`` for the simulations and
  ``200 m`` for the figures of the deadline set, ``f = 100 m``, ``v_gv = 5.66 m/s``,
  ``ρ = 20 m`` (unstated in the thesis; ``docs/thesis-notes.md``, chapter 4);
* chapter 5 (Table 5.1, Fig. 5.6–5.11): ``w = 200 m``, ``d = 300 m``, ``f = 25 m``,
  ``V_gv = 1 m/s``, ``V_uav = 5 m/s``, a Dubins radius of 1 m, 1000 s for the solver.
"""

from __future__ import annotations

# ---------------------------------------------------------------- chapter 3: known route
#: Where the demo and ``aheadcover init`` put their routes on Earth (lat, lon [deg], alt [m]):
#: PX4 SITL's default home, so a demo mission opens in QGroundControl next to a simulated UAV.
#: Only for outputs a map tool reads (WGS84 GeoJSON, the view); nothing is planned differently.
DEMO_ORIGIN = (47.397742, 8.545594, 488.0)

#: Corridor width of Tables 3.1/3.2 [m].
KNOWN_WIDTH_M = 400.0
#: Camera footprint of Tables 3.1/3.2 [m].
KNOWN_FOOTPRINT_M = 100.0
#: GV speed of Tables 3.1/3.2 [m/s].
KNOWN_GV_SPEED_MPS = 5.0

# ---------------------------------------------------------------- chapter 4: unknown route
#: Map distance ``d_map`` of ch. 4 [m].
PREDICTIVE_D_MAP_M = 500.0
#: Corridor width of ch. 4.4's simulations [m].
PREDICTIVE_WIDTH_M = 300.0
#: Deadline width of Fig. 4.1/4.2 and of ch. 4.3's worked example [m].
DEADLINE_WIDTH_M = 200.0
#: Camera footprint of ch. 4.4 [m].
PREDICTIVE_FOOTPRINT_M = 100.0
#: GV speed of ch. 4.4 [m/s].
PREDICTIVE_GV_SPEED_MPS = 5.66
#: GV turning radius ρ [m] (unstated in the thesis; 20 m reproduces its worked example).
PREDICTIVE_RHO_M = 20.0

# ---------------------------------------------------------------- chapter 5: selective coverage
#: Corridor width ``w`` of Table 5.1 [m].
SELECTIVE_WIDTH_M = 200.0
#: Distance ``d`` the GV's sensor sees ahead [m].
SELECTIVE_D_M = 300.0
#: Camera footprint at the minimum altitude [m].
SELECTIVE_FOOTPRINT_M = 25.0
#: GV speed ``V_gv`` [m/s].
SELECTIVE_GV_SPEED_MPS = 1.0
#: UAV speed ``V_uav`` [m/s].
SELECTIVE_UAV_SPEED_MPS = 5.0
#: Dubins turning radius of the UAV's transits [m] (§2.2).
SELECTIVE_TURN_RADIUS_M = 1.0
#: Time limit of the OPTW solves [s].
SELECTIVE_TIME_LIMIT_S = 1000.0
#: Raster cell of the selective pipeline [m] (the project's choice: ``f/5``).
SELECTIVE_CELL_M = 5.0
#: Spacing of the GV positions at which visibility is sampled [m] (the project's choice).
SELECTIVE_STEP_M = 5.0
