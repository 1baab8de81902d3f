"""C1 kinematic feasibility (thesis §4.2) and C2 force feasibility (§4.3) of a grasp G and a
tool start pose T, checked waypoint by waypoint on the end-effector path xi_a = xi_T(T) G.

Both are the thesis's heuristics, read from the pair's
:class:`~tooluse.constraints.table.WaypointTable`: every waypoint of the reference needs an IK
solution within the joint limits (C1), one whose motor torques ``tau = g(q) - J_p^T w`` stay
within the torque limits (C2). Collisions are not checked here and continuity is left to the
path follower (§4.4). Whether they hold for G over up to ``n_tool_poses`` tool poses is the
engine's business (thesis §6.1): the constraint judges one (G, T).
"""

from __future__ import annotations

import numpy as np

from tooluse.constraints.base import Builtin
from tooluse.constraints.table import WaypointTable, ik_table
from tooluse.constraints.verdict import Verdict
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem

__all__ = ["C1", "C2", "c1_from_table", "c2_from_table"]


def _no_ik(constraint: str, i: int, m: int, reason: str) -> Verdict:
    why = f" ({reason})" if reason else ""
    return Verdict(constraint, False, f"no IK solution at waypoint {i} of {m}{why}",
                   {"waypoints": m, "failing_waypoint": i})


def c1_from_table(table: WaypointTable) -> Verdict:
    """C1: every waypoint has an IK solution. Detail: ``waypoints``; on failure
    ``failing_waypoint`` (index)."""
    m = len(table)
    bad = table.first_failure(torque=False)
    if bad is not None:
        return _no_ik("C1", bad, m, table.row(bad).reason)
    return Verdict("C1", True, "", {"waypoints": m})


def c2_from_table(table: WaypointTable) -> Verdict:
    """C2: every waypoint has an IK solution within the torque limits (the best of up to
    ``table.max_solutions`` is judged by its worst joint ``max_i |tau_i| / tau_lim_i``).

    Detail: ``waypoints``, ``max_torque_ratio`` (over waypoints, of the best solution's ratio,
    when passing); on failure ``failing_waypoint``, ``torque_ratio`` (the smallest worst-joint
    ratio found there, absent when no IK solution exists) and ``joint`` (its worst joint, index
    in the arm's joint order)."""
    m = len(table)
    bad = table.first_failure(torque=True)
    if bad is not None:
        row = table.row(bad)
        if not len(row.solutions):
            return _no_ik("C2", bad, m, row.reason)
        k = int(np.argmin(row.ratio))
        ratio, joint = float(row.ratio[k]), int(row.joint[k])
        world = table.problem.world
        name = world.loaded.robot.arm_joints[joint]
        limit = float(np.asarray(world.torque_limits, dtype=float)[joint])
        return Verdict(
            "C2", False,
            f"torque limit exceeded at waypoint {bad} of {m}: the best of {len(row.solutions)} "
            f"IK solutions loads joint {joint + 1} ({name}) to {ratio:.2f} x its limit "
            f"{limit:g} N·m",
            {"waypoints": m, "failing_waypoint": bad, "torque_ratio": ratio, "joint": joint})
    worst = max(float(np.min(table.row(i).ratio)) for i in range(m))
    return Verdict("C2", True, "", {"waypoints": m, "max_torque_ratio": worst})


class C1(Builtin):
    """C1: every waypoint of the end-effector path has an IK solution."""

    name = "C1"

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:
        return c1_from_table(ik_table(problem, assignment))


class C2(Builtin):
    """C2: every waypoint has an IK solution within the torque limits."""

    name = "C2"

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:
        return c2_from_table(ik_table(problem, assignment))
