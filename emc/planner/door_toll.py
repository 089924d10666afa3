"""What a plan through a doorway seen shut, not yet asked to open, is worth.

Any doorway may open when the robot asks in front of it, or stay shut. Going there is a bet:
if it opens, the robot saved the way round; if not, it pays the way to the door, the wait,
and the way round from there. With `open_chance` p the expected cost of the route through
the door exceeds its cost when open by

    toll = ask_cost + (1 - p) * (D_round(u) - D_through(u))

where u is the doorway's near side (the node the robot reaches first), D_through(u) its
cost to the goal through the doorway and D_round(u) without it. The toll depends on the
doorway and the goal only, not on where the robot is, so Dijkstra with the toll on the
doorway's links picks the route of least expected cost: a door seen shut at the end of a
short detour is gone round at once, one with no way round is always asked.
"""
from __future__ import annotations

import numpy as np

from emc.planner.graph import Graph


def door_toll(graph: Graph, door: int, goal_node: int, open_chance: float, ask_cost: float) -> float:
    """Extra metres a plan through `door` (an index into graph.roadmap.doors) to goal_node
    costs: asking (`ask_cost`: stopping, the wait, starting again) plus, should the door stay
    shut, the share (1 - open_chance) of the way round from its near side. No way round: only
    the asking (there is nothing else to do)."""
    links = graph.links[graph.roadmap.door_links.get(int(door), [])]
    if len(links) == 0:
        return float(ask_cost)
    saved = graph.toll.pop(int(door), None)
    try:
        through = graph.distances_to(goal_node)
        around = graph.distances_to(goal_node, without_doors=(int(door),))
    finally:
        if saved is not None:
            graph.toll[int(door)] = saved
    near = np.where(through[links[:, 0]] >= through[links[:, 1]], links[:, 0], links[:, 1])
    with np.errstate(invalid="ignore"):       # inf - inf: neither side reaches the goal
        detour = around[near] - through[near]
    detour = detour[np.isfinite(detour)]
    worst = max(0.0, float(detour.max())) if len(detour) else 0.0
    return float(ask_cost) + (1.0 - float(open_chance)) * worst
