"""Example 4: selective coverage (ch. 5) — buildings, an RRT* route, hidden regions, OPTW graph.

    .venv/bin/python examples/4_selective_graph.py

The same as ``aheadcover selective world --obstacles 40 --seed 7 --out world_example4.geojson``
then ``aheadcover selective graph --world world_example4.geojson --cell 10 --out
graph_example4.json``, through the library.
"""

from aheadcover.routes.rrtstar import RRTStarOptions, plan_route
from aheadcover.selective.environment import random_environment
from aheadcover.selective.pipeline import SelectiveParams, build_selective_graph

env = random_environment(40, seed=7)                      # buildings of the thesis's worlds
route = plan_route(env, RRTStarOptions(seed=7)).route     # RRT* from start to finish (5.5)
env = env.with_route(route)
env.save("world_example4.geojson")
print(f"world: {env.n_obstacles} buildings, route {route.length_m:.0f} m")

res = build_selective_graph(env, SelectiveParams(cell_m=10.0))  # the thesis's w, d, f, speeds
res.graph.save_json("graph_example4.json")
s = res.summary()
print(f"{s['hidden_cells']} hidden cells ({s['hidden_area_m2']:.0f} m²), {s['sweep_lines']} sweep "
      f"lines -> OPTW graph of {s['vertices']} vertices and {s['edges']} edges")
