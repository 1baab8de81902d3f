"""C3, reachability (thesis Table 6.1): the robot can get the hand to G on the resting tool.

The grasp configuration exists (:func:`~tooluse.constraints.motion.grasp_configuration`: a
collision-free IK solution of G on the resting tool with a collision-free straight retreat),
and BiRRT connects the robot's start configuration to its pre-grasp within
``birrt_timeout_s`` (hand open, no contact allowed: a free motion). The plan is memoised, so
the free part of a transit from the start to the grasp is this path.
"""

from __future__ import annotations

import numpy as np

from tooluse.constraints.base import Builtin
from tooluse.constraints.motion import free_path, grasp_configuration
from tooluse.constraints.verdict import Verdict
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem

__all__ = ["C3"]


class C3(Builtin):
    """C3: the grasp is reachable from the robot's start configuration."""

    name = "C3"

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:
        gc = grasp_configuration(problem, assignment)
        detail = dict(gc.detail)
        if not gc.ok or gc.retreat is None:
            return Verdict(self.name, False, gc.reason, detail)
        q0 = np.asarray(problem.loaded.robot.start_configuration, dtype=float)
        plan = free_path(problem, assignment, q0, gc.retreat[-1], None, ())
        detail.update(transit_nodes=int(plan.nodes), transit_iterations=int(plan.iterations))
        if not plan.ok:
            return Verdict(self.name, False, f"no transit path from the start configuration to "
                           f"the pre-grasp within {problem.params.birrt_timeout_s:g} s "
                           f"({plan.reason})", detail)
        return Verdict(self.name, True, "", detail)
