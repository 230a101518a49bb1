"""Example 4: selective coverage (ch. 5) — buildings, an RRT* route, hidden regions, OPTW graph.

    .venv/bin/python examples/4_selective_graph.py
"""

from aheadcover.selective.pipeline import graph_command, world_command

world = world_command(obstacles=40, seed=7, out="world_example4.geojson")
print(f"world: {world['obstacles']} buildings, route {world['route_length_m']:.0f} m")
g = graph_command("world_example4.geojson", "graph_example4.json", cell=10.0)
print(f"{g['hidden_cells']} hidden cells ({g['hidden_area_m2']:.0f} m²), {g['sweep_lines']} sweep "
      f"lines -> OPTW graph of {g['vertices']} vertices and {g['edges']} edges")
