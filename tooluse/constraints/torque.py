"""``torque``: at every waypoint configuration of the action path the joint torques are within
their limits (thesis §4.3-4.4), under the waypoint's task wrench and gravity on the arm (unless
the task's ``include_arm_gravity`` is false) and on the held tool, with the inertial torques
of the execution's motion along the path (``M qdd + C qd``) kept in reserve (the task's
``dynamic_margin``, on unless false: :func:`~tooluse.constraints.forces.inertial_margin`), then
also at each segment's midpoint (:func:`~tooluse.constraints.forces.edge_torque_ratios`) and
within :data:`~tooluse.model.timing.SATURATION_RATIO` of the limits, where the simulators call
a motor saturated, less :data:`~tooluse.model.timing.MODEL_RESERVE` for what the model leaves
out;
the path follower's vertex filter, which sees one configuration and not its path, checks the
static torques alone, a necessary condition, so with the margin the engine checks each action
it draws (:meth:`Torque.enforced_by_planner`). With a reaction
(statics), one distribution of the load between the part, the pads (inside their cones) and the arm
(within its limits) must exist: :func:`~tooluse.constraints.forces.torque_ratios` with the
cones; with ``reaction: none`` the thesis's check,
:meth:`~tooluse.model.problem.Problem.torque_ratios`."""

from __future__ import annotations

import numpy as np

from tooluse.constraints.base import Builtin, VertexFilter
from tooluse.constraints.forces import (
    edge_torque_ratios,
    inertial_margin,
    statics,
    torque_ratios,
)
from tooluse.constraints.verdict import Verdict
from tooluse.model.action import action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.timing import MODEL_RESERVE, SATURATION_RATIO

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
        dynamic = problem.params.dynamic_margin
        grasp, cones = assignment.grasp, statics(problem)
        margin = inertial_margin(problem, grasp, path.q) if dynamic else None
        ratios = torque_ratios(problem, grasp, action, path.q, np.arange(len(path)),
                               cones=cones, margin=margin)
        m = len(path)
        if dynamic:  # and each segment's midpoint, with the segment's acceleration
            ratios = np.vstack([ratios, edge_torque_ratios(problem, grasp, action, path.q,
                                                           cones)])
        bound = SATURATION_RATIO - MODEL_RESERVE if dynamic else 1.0
        peak = ratios.max(axis=0)
        i, j = np.unravel_index(int(np.argmax(ratios)), ratios.shape)
        where = f"waypoint {i}" if i < m else f"between waypoints {i - m} and {i - m + 1}"
        detail = {"peak_ratio_per_joint": peak.tolist(), "max_ratio": float(ratios[i, j]),
                  "worst_waypoint": int(i if i < m else i - m), "worst_joint": int(j)}
        if not np.isfinite(ratios[i, j]):
            return Verdict(self.name, False, f"{variable}: at {where} no distribution of "
                           "the load holds the grasp within the torque limits", detail | {
                               "max_ratio": None, "peak_ratio_per_joint": None})
        if ratios[i, j] > bound:
            name = problem.loaded.robot.arm_joints[j]
            return Verdict(self.name, False, f"{variable}: joint {j + 1} ({name}) at "
                           f"{ratios[i, j]:.3f} x its limit at {where}"
                           + (f" (the bound: {bound:g}, where a motor saturates less "
                              "the model's reserve)"
                              if dynamic else ""), detail)
        return Verdict(self.name, True, "", detail)

    @staticmethod
    def enforced_by_planner(problem: Problem) -> bool:
        """The path follower keeps only configurations within the static limits (the vertex
        filter); with the dynamic margin that is a necessary condition only (the margin and
        the midpoints depend on the path), so the engine checks the drawn action."""
        return not problem.params.dynamic_margin

    def vertex_filter(self, problem: Problem, assignment: Assignment,
                      variable: str) -> VertexFilter:
        """``"torque"`` when configuration ``q`` at waypoint ``i`` exceeds a limit."""
        action = action_reference(problem, assignment)
        grasp = assignment.grasp
        joint = statics(problem)

        def torque(q: np.ndarray, i: int) -> str:
            ratio = torque_ratios(problem, grasp, action, q[None], np.array([i]), cones=joint)
            return "torque" if not np.all(ratio <= 1.0) else ""

        def batch(Q: np.ndarray, i: int) -> list[str]:
            ratio = torque_ratios(problem, grasp, action, Q, np.full(len(Q), i), cones=joint)
            return ["" if np.all(r <= 1.0) else "torque" for r in ratio]

        torque.joint = joint  # type: ignore[attr-defined]
        torque.batch = batch  # type: ignore[attr-defined]
        return torque
