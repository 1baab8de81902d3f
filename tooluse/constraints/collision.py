"""``collision_free``: a path keeps its clearance from everything its segments do not allow.

Every configuration of the path and every edge between consecutive configurations, certified
(:class:`~tooluse.planners.space.Space`: nothing can pass between two checks), each segment
in its own state: the tool held at the plan's grasp or resting in its holder, and the
segment's allowed contacts, ``clearance_m`` kept. The planners plan in the same spaces
(:func:`~tooluse.constraints.motion.segment_space`), so a planned path passes by
construction and a path changed afterwards does not.
"""

from __future__ import annotations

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
                bad: tuple[int, np.ndarray, str] | None = None
                if space.collides(Q[0]):
                    bad = (seg.start, Q[0], "collision")
                else:  # every edge of the stretch at once (batched where the space batches)
                    for k, hit in enumerate(space.blocked_edges(Q[:-1], Q[1:])):
                        edges += 1
                        configurations += 1
                        if hit is not None:
                            bad = (seg.start + k, *hit)
                            break
                if bad is not None:
                    index, q, why = bad
                    hits = world.contacts(q, seg.allowed, tolerance=-problem.params.clearance_m)
                    what = str(hits[0]) if hits else "a contact"
                    depth = -min((h.distance for h in hits), default=0.0)
                    if why == "uncertified":
                        what = f"an edge not certified in {space.max_checks} checks (near {what})"
                    return Verdict(self.name, False, f"{variable}: {what} on the segment "
                                   f"'{seg.label}' at edge {index} of {len(path) - 1}",
                                   {"segment": seg.label, "edge": index, "why": why,
                                    "contacts": [str(h) for h in hits[:5]],
                                    "depth_m": depth})
        return Verdict(self.name, True, "", {"configurations": configurations, "edges": edges,
                                             "clearance_m": problem.params.clearance_m})

    def vertex_filter(self, problem: Problem, assignment: Assignment,
                      variable: str) -> VertexFilter:
        """For the action (tool held): ``"collision"`` when ``q`` penetrates what its stage
        does not allow (the fast check; the edge filter certifies the vertices it joins);
        its ``batch`` judges many at once (the bound's shortcut, then the fast check where it
        does not clear them)."""
        space = self._space(problem, assignment, variable)

        def collision(q: np.ndarray, i: int) -> str:
            return "collision" if space.collides_fast(q) else ""

        def batch(Q: np.ndarray, i: int) -> list[str]:  # the bound's shortcut over all at once
            return ["collision" if hit else "" for hit in space.collisions_fast(Q)]

        collision.batch = batch  # type: ignore[attr-defined]
        return collision

    def edge_filter(self, problem: Problem, assignment: Assignment,
                    variable: str) -> EdgeFilter:
        """For the action: ``"collision"`` unless the edge and its ends are certified free."""
        space = self._space(problem, assignment, variable)
        return lambda a, b, i: "" if space.edge_free(a, b) else "collision"

    @staticmethod
    def _space(problem: Problem, assignment: Assignment, variable: str):  # type: ignore[no-untyped-def]
        """One space for the action's filters (its clearances computed once), tool held."""
        key = ("action_space", assignment.grasp.key, variable)
        with problem.world.holding(assignment.grasp.T_ee_tool):
            return assignment.memoised(
                key, lambda: segment_space(problem, problem.graph[variable].allowed))
