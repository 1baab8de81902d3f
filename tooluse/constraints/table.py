"""One table of IK solutions per waypoint of a (G, T), shared by C1, C2 and xi_a.

C1 and C2 (:mod:`tooluse.constraints.feasibility`) need IK at every waypoint of the
end-effector path, and the path follower of the adaptive engine needs it again for its layers.
A :class:`WaypointTable` solves each waypoint once, when first asked, keeping up to
``max_solutions`` solutions with their torque ratios (worst joint of ``|tau| / tau_lim`` under
the waypoint's wrench, the part reacting what it can and the hand rigid:
:func:`~tooluse.constraints.forces.torque_ratios`) and, on request, which of them pass
a set of the action's vertex filters. Waypoint ``i`` draws its randomness from its own stream
``[seed, i]``, and :func:`ik_table` seeds the table by the grasp and tool pose it is of, so
its contents depend on nothing but (G, T): not on which check asked first, nor on the engine.

Poses are 4x4 world frames, joint values rad, torques N·m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tooluse.constraints.base import VertexFilter
from tooluse.constraints.forces import torque_ratios
from tooluse.model.action import ActionReference, action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.seeds import content_seed
from tooluse.model.values import Grasp

__all__ = ["C2_IK_SOLUTIONS", "WaypointSolutions", "WaypointTable", "ik_table"]

Array = NDArray[np.float64]

C2_IK_SOLUTIONS = 8
"""IK solutions kept per waypoint (the best of them is the one C2 judges)."""


@dataclass
class WaypointSolutions:
    """IK at one waypoint: ``solutions`` (k, n), their worst-joint torque ratios ``ratio`` (k,)
    and worst joints ``joint`` (k,), the IK failure ``reason`` when k = 0, and the solutions
    passing each asked-for set of vertex filters (by the filters' names), best ratio first."""

    solutions: Array
    ratio: Array
    joint: NDArray[np.intp]
    reason: str
    passing: dict[tuple[str, ...], Array] = field(default_factory=dict)


class WaypointTable:
    """Lazily filled IK solutions and torque ratios per waypoint of ``action``, the tool held
    at ``grasp``; ``seed`` (int) roots the per-waypoint random streams."""

    def __init__(self, problem: Problem, grasp: Grasp, action: ActionReference, seed: int,
                 max_solutions: int = C2_IK_SOLUTIONS) -> None:
        self.problem, self.grasp, self.action = problem, grasp, action
        self.seed = seed
        self.max_solutions = max_solutions
        self.rows: dict[int, WaypointSolutions] = {}
        self._source: WaypointTable | None = None  # whose IK solutions this table reuses

    def __len__(self) -> int:
        return len(self.action.reference)

    def row(self, i: int) -> WaypointSolutions:
        """Waypoint ``i``'s solutions and torque ratios (solved on first access)."""
        found = self.rows.get(i)
        if found is not None:
            return found
        Q, reason = self._ik(i)
        found = self.rows[i] = self._solutions(i, Q, reason)
        return found

    def _ik(self, i: int) -> tuple[Array, str]:
        """Waypoint ``i``'s IK solutions (k, n) and the failure reason: the source table's
        when this one reuses another's, else solved from the waypoint's own stream."""
        if self._source is not None:
            src = self._source.row(i)
            return src.solutions, src.reason
        p = self.problem
        result = p.ik.solve(self.action.reference[i], np.random.default_rng([self.seed, i]),
                            max_solutions=self.max_solutions)
        return np.asarray(result.solutions, dtype=float).reshape(-1, p.world.lower.size), \
            result.reason

    def fill(self) -> list[WaypointSolutions]:
        """Every waypoint's row: the IK of those not yet solved, then their torque ratios in
        one batch of the force problem (the same numbers as :meth:`row`, one call)."""
        todo = [i for i in range(len(self)) if i not in self.rows]
        if todo:
            solved = [(i, *self._ik(i)) for i in todo]
            Q = np.concatenate([q for _, q, _ in solved])
            wp = np.concatenate([np.full(len(q), i) for i, q, _ in solved])
            ratios = torque_ratios(self.problem, self.grasp, self.action, Q, wp, cones=False) \
                if len(Q) else np.zeros((0, self.problem.world.lower.size))
            for i, q, reason in solved:
                self.rows[i] = self._solutions(i, q, reason, ratios[wp == i])
        return [self.rows[i] for i in range(len(self))]

    def _solutions(self, i: int, Q: Array, reason: str,
                   ratios: Array | None = None) -> WaypointSolutions:
        """The worst-joint torque ratios of configurations ``Q`` (k, n) at waypoint ``i``."""
        if len(Q):
            if ratios is None:
                ratios = torque_ratios(self.problem, self.grasp, self.action, Q,
                                       np.full(len(Q), i), cones=False)
            joint = np.argmax(ratios, axis=1)
            ratio = ratios[np.arange(len(Q)), joint]
        else:
            ratio, joint = np.zeros(0), np.zeros(0, dtype=np.intp)
        return WaypointSolutions(Q, ratio, joint, reason)

    def under(self, action: ActionReference) -> WaypointTable:
        """This table's IK solutions under the wrenches of ``action`` (the same grasp and
        reference path at another wrench: another level, or a scaled one). A waypoint's
        torque ratios are computed for ``action`` when first asked; its IK is this table's
        (solved here once, whichever table asks first)."""
        other = WaypointTable(self.problem, self.grasp, action, self.seed, self.max_solutions)
        other._source = self
        return other

    def first_failure(self, torque: bool) -> int | None:
        """The first waypoint with no IK solution (with ``torque``: no torque-feasible one),
        solving waypoints in order until then; None when every waypoint has one."""
        with self.problem.world.holding(self.grasp.T_ee_tool):
            for i in range(len(self)):
                row = self.row(i)
                if not len(row.solutions) or (torque and not np.any(row.ratio <= 1.0)):
                    return i
        return None

    def passing(self, i: int, filters: dict[str, VertexFilter]) -> Array:
        """The solutions of waypoint ``i`` that every filter accepts (``"torque"`` is read from
        the table's own ratios, computed by the same function; a torque filter marked
        ``joint``, the part's reaction shared with the pads' cones, runs as well), best ratio
        first. The filters run in their order on the solutions the earlier ones left; one
        with a ``batch`` attribute (``(Q (k, n), i) -> reasons``) judges them in one call."""
        row = self.row(i)
        key = tuple(sorted(filters))
        found = row.passing.get(key)
        if found is None:
            order = [k for k in np.argsort(row.ratio, kind="stable")
                     if not ("torque" in filters and row.ratio[k] > 1.0)]
            Q = row.solutions[order]
            ok = np.ones(len(Q), dtype=bool)
            with self.problem.world.holding(self.grasp.T_ee_tool):
                for name, f in filters.items():
                    left = np.flatnonzero(ok)
                    if not len(left):
                        break
                    if name == "torque" and not getattr(f, "joint", False):
                        continue
                    batch = getattr(f, "batch", None)
                    reasons = batch(Q[left], i) if batch is not None else [
                        f(q, i) for q in Q[left]]
                    ok[left] = [r == "" for r in reasons]
            found = row.passing[key] = Q[ok].reshape(-1, row.solutions.shape[1])
        return found

    def first_blocked(self, filters: dict[str, VertexFilter]) -> int | None:
        """The first waypoint none of whose solutions passes ``filters``, or None."""
        with self.problem.world.holding(self.grasp.T_ee_tool):
            return next((i for i in range(len(self)) if not len(self.passing(i, filters))),
                        None)


def ik_table(problem: Problem, assignment: Assignment) -> WaypointTable:
    """The table of the assignment's grasp and tool pose (memoised; seeded by their content)."""
    G, T = assignment.grasp, assignment.tool_pose
    return assignment.memoised(
        ("ik_table", G.key, T.key, problem.level),
        lambda: WaypointTable(problem, G, action_reference(problem, assignment),
                              content_seed("ik_table", G.key, T.key)))
