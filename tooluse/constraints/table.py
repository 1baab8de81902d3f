"""One table of IK solutions per waypoint of a (G, T), shared by C1, C2 and xi_a.

C1 and C2 (:mod:`tooluse.constraints.feasibility`) each solve IK at every waypoint of the
end-effector path, and the path-following planner solves it again for its layers. A
:class:`WaypointTable` solves each waypoint once, when first asked, keeping up to
``max_solutions`` solutions with their torque ratios (worst joint of ``|tau| / tau_lim`` under
the waypoint's wrench, arm gravity included when the task says so) and, on request, whether
each is collision-free; :func:`c1_from_table` and :func:`c2_from_table` give the verdicts of C1
and C2 from it, with the same reasons and details as the plain functions. Waypoint ``i`` draws
its randomness from its own stream (``[seed, TABLE_STREAM, i]``, apart from any ``[seed, k]``
stream of the engine), so the table's contents do not depend on which check asked first.

Poses are 4x4 world frames, joint values rad, torques N·m.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tooluse.constraints.action import ActionProblem
from tooluse.constraints.feasibility import (
    C2_IK_SOLUTIONS,
    no_ik_verdict,
    torque_verdict,
    worst_joint_ratios,
)
from tooluse.constraints.verdict import Verdict
from tooluse.world.ik import IKSolver
from tooluse.world.world import World

__all__ = ["TABLE_STREAM", "WaypointSolutions", "WaypointTable", "c1_from_table",
           "c2_from_table"]

Array = NDArray[np.float64]

TABLE_STREAM = 7
"""The middle word of the waypoint streams ``[seed, TABLE_STREAM, i]``."""


@dataclass
class WaypointSolutions:
    """IK at one waypoint: ``solutions`` (k, n), their worst-joint torque ratios ``ratio`` (k,)
    and worst joints ``joint`` (k,), the IK failure ``reason`` when k = 0, and, once asked for,
    ``free`` (j, n): the torque-feasible, collision-free solutions, best ratio first."""

    solutions: Array
    ratio: Array
    joint: NDArray[np.intp]
    reason: str
    free: Array | None = None



class WaypointTable:
    """Lazily filled IK solutions, torque ratios and collision flags per waypoint of ``action``.

    ``seed`` (int) roots the per-waypoint random streams; ``allowed`` are the contacts the
    action's stage allows (for :meth:`free_solutions`).
    """

    def __init__(self, world: World, action: ActionProblem, ik: IKSolver, seed: int,
                 include_gravity: bool = True, allowed: Iterable[tuple[str, str]] = (),
                 max_solutions: int = C2_IK_SOLUTIONS) -> None:
        self.world, self.action, self.ik = world, action, ik
        self.seed = seed
        self.gravity = include_gravity and action.loaded.task.planner.include_arm_gravity
        self.allowed = tuple(allowed)
        self.max_solutions = max_solutions
        self.rows: dict[int, WaypointSolutions] = {}

    def __len__(self) -> int:
        return len(self.action.reference)

    @contextmanager
    def _holding(self) -> Iterator[None]:
        """The tool attached at the grasp for the duration (gravity and collisions need it);
        afterwards back as it was. Free when the world already holds it so (the path follower
        asking from inside its own attachment, or one call inside another)."""
        w = self.world
        held = w.T_ee_tool
        if held is not None and np.array_equal(held, self.action.T_ee_tool):
            yield
            return
        w.attach_tool(self.action.T_ee_tool)
        try:
            yield
        finally:
            if held is not None:
                w.attach_tool(held)
            else:
                w.place_tool(w.T_world_tool_rest)

    def row(self, i: int) -> WaypointSolutions:
        """Waypoint ``i``'s solutions and torque ratios (solved on first access)."""
        found = self.rows.get(i)
        if found is not None:
            return found
        with self._holding():
            rng = np.random.default_rng([self.seed, TABLE_STREAM, i])
            result = self.ik.solve(self.action.reference[i], rng,
                                   max_solutions=self.max_solutions)
            Q = np.asarray(result.solutions, dtype=float).reshape(-1, self.world.lower.size)
            ratio, joint = worst_joint_ratios(self.world, Q, self.action.actions[i][:3, 3],
                                              self.action.wrenches[i], self.gravity)
        found = self.rows[i] = WaypointSolutions(Q, ratio, joint, result.reason)
        return found

    def rows_until_failure(self, ok: str) -> tuple[int, WaypointSolutions] | None:
        """Solve waypoints in order until one fails ``ok`` (``"ik"``: has a solution,
        ``"torque"``: has a torque-feasible one); that waypoint and its row, else None."""
        with self._holding():
            for i in range(len(self)):
                row = self.row(i)
                if not len(row.solutions) or (ok == "torque" and not np.any(row.ratio <= 1.0)):
                    return i, row
        return None

    def free_solutions(self, i: int) -> Array:
        """The torque-feasible, collision-free solutions of waypoint ``i`` (tool held, the
        stage's contacts allowed), best torque ratio first."""
        row = self.row(i)
        if row.free is None:
            with self._holding():
                order = np.argsort(row.ratio, kind="stable")
                row.free = np.asarray(
                    [row.solutions[k] for k in order if row.ratio[k] <= 1.0
                     and not self.world.in_collision(row.solutions[k], self.allowed)]
                ).reshape(-1, self.world.lower.size)
        return row.free

    def first_blocked(self) -> int | None:
        """The first waypoint with no torque-feasible, collision-free solution, or None."""
        with self._holding():
            for i in range(len(self)):
                if not len(self.free_solutions(i)):
                    return i
        return None


def c1_from_table(table: WaypointTable) -> Verdict:
    """C1 (every waypoint has an IK solution) from the table; reasons and details as
    :func:`~tooluse.constraints.feasibility.c1_kinematic`."""
    t0 = time.perf_counter()
    m = len(table)
    bad = table.rows_until_failure("ik")
    if bad is not None:
        return no_ik_verdict("C1", bad[0], m, bad[1].reason, t0)
    return Verdict("C1", True, "", {"waypoints": m}, time.perf_counter() - t0)


def c2_from_table(table: WaypointTable) -> Verdict:
    """C2 (every waypoint has a torque-feasible IK solution) from the table; reasons and
    details as :func:`~tooluse.constraints.feasibility.c2_force`."""
    t0 = time.perf_counter()
    m = len(table)
    bad = table.rows_until_failure("torque")
    if bad is not None:
        i, row = bad
        if not len(row.solutions):
            return no_ik_verdict("C2", i, m, row.reason, t0)
        k = int(np.argmin(row.ratio))
        return torque_verdict(table.world, i, m, len(row.solutions), int(row.joint[k]),
                              float(row.ratio[k]), t0)
    worst = max(float(np.min(table.rows[i].ratio)) for i in range(m))
    return Verdict("C2", True, "", {"waypoints": m, "max_torque_ratio": worst},
                   time.perf_counter() - t0)
