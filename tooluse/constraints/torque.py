"""``torque``: at every waypoint configuration of the action path the joint torques are within
their limits (thesis §4.3-4.4), under the waypoint's task wrench and gravity on the arm (unless
the task's ``include_arm_gravity`` is false) and on the held tool, from
:meth:`~tooluse.model.problem.Problem.torque_ratios`."""

from __future__ import annotations

import numpy as np

from tooluse.constraints.base import Builtin, VertexFilter
from tooluse.constraints.verdict import Verdict
from tooluse.model.action import action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem

__all__ = ["Torque"]


class Torque(Builtin):
    """``torque`` on the action path (one configuration per waypoint of the tool path)."""

    name = "torque"

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:
        path = assignment[variable]
        action = action_reference(problem, assignment)
        if len(path) != len(action):
            return Verdict(self.name, False, f"{variable}: {len(path)} configurations for "
                           f"{len(action)} waypoints", {})
        ratios = np.atleast_2d(problem.torque_ratios(
            assignment.grasp, path.q, action.actions[:, :3, 3], action.wrenches))
        peak = ratios.max(axis=0)
        i, j = np.unravel_index(int(np.argmax(ratios)), ratios.shape)
        detail = {"peak_ratio_per_joint": peak.tolist(), "max_ratio": float(ratios[i, j]),
                  "worst_waypoint": int(i), "worst_joint": int(j)}
        if ratios[i, j] > 1.0:
            name = problem.loaded.robot.arm_joints[j]
            return Verdict(self.name, False, f"{variable}: joint {j + 1} ({name}) at "
                           f"{ratios[i, j]:.2f} x its limit at waypoint {i}", detail)
        return Verdict(self.name, True, "", detail)

    def vertex_filter(self, problem: Problem, assignment: Assignment,
                      variable: str) -> VertexFilter:
        """``"torque"`` when configuration ``q`` at waypoint ``i`` exceeds a limit."""
        action = action_reference(problem, assignment)
        grasp = assignment.grasp

        def torque(q: np.ndarray, i: int) -> str:
            ratio = problem.torque_ratios(grasp, q, action.actions[i][:3, 3], action.wrenches[i])
            return "torque" if np.any(ratio > 1.0) else ""

        return torque
