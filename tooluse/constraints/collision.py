"""``collision_free``: a path touches nothing but what its segments allow.

Every configuration of the path and every edge between consecutive configurations, checked
at the configurations :meth:`Space.edge_free` visits (every ``collision_resolution_rad``,
max-norm, the same points whichever way the edge is walked), each segment in its own state:
the tool held at the plan's grasp or resting in its holder, and the segment's allowed
contacts. The planners check the same points in the same spaces
(:func:`~tooluse.constraints.motion.segment_space`), so a planned path passes by construction
and a path changed afterwards does not.
"""

from __future__ import annotations

import itertools

import numpy as np

from tooluse.constraints.base import Builtin, EdgeFilter, VertexFilter
from tooluse.constraints.motion import segment_space
from tooluse.constraints.verdict import Verdict
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.values import JointPath

__all__ = ["CollisionFree"]


class CollisionFree(Builtin):
    """``collision_free`` on an action, transit or transfer path."""

    name = "collision_free"
    planned = True  # the path's planner keeps only what the check accepts

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:
        path: JointPath = assignment[variable]
        world = problem.world
        configurations = edges = 0
        for seg in path.segments:
            grasp = assignment.grasp.T_ee_tool if seg.held else None
            with world.holding(grasp):
                space = segment_space(problem, seg.allowed)
                Q = path.stretch(seg)
                configurations += 1
                bad: tuple[int, np.ndarray] | None = None
                if space.collides(Q[0]):
                    bad = (seg.start, Q[0])
                else:
                    for k, (a, b) in enumerate(itertools.pairwise(Q)):
                        edges += 1
                        configurations += 1
                        if not space.edge_free(a, b):
                            bad = (seg.start + k, _first_hit(space, a, b))
                            break
                if bad is not None:
                    index, q = bad
                    hits = world.contacts(q, seg.allowed)
                    what = str(hits[0]) if hits else "a contact"
                    return Verdict(self.name, False, f"{variable}: {what} on the segment "
                                   f"'{seg.label}' at configuration {index} of {len(path)}",
                                   {"segment": seg.label, "configuration": index,
                                    "contacts": [str(h) for h in hits[:5]],
                                    "depth_m": -min((h.distance for h in hits), default=0.0)})
        return Verdict(self.name, True, "", {"configurations": configurations, "edges": edges})

    def vertex_filter(self, problem: Problem, assignment: Assignment,
                      variable: str) -> VertexFilter:
        """For the action (tool held): ``"collision"`` when ``q`` touches what its stage does
        not allow."""
        space = segment_space(problem, problem.graph[variable].allowed)
        return lambda q, i: "collision" if space.collides(q) else ""

    def edge_filter(self, problem: Problem, assignment: Assignment,
                    variable: str) -> EdgeFilter:
        """For the action: ``"collision"`` when the interior of the edge collides (its ends are
        the vertices, checked by the vertex filter)."""
        space = segment_space(problem, problem.graph[variable].allowed)
        return lambda a, b, i: "" if space.edge_free(a, b, check_end=False) else "collision"


def _first_hit(space, a: np.ndarray, b: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The first configuration from ``a`` toward ``b`` (at the edge's check points) that
    collides."""
    for q in space.edge_points(a, b):
        if space.collision_fn(q):
            return q
    return b
