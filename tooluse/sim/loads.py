"""What the part exerts on the tool during the action, in any simulator: the one load an
execution applies (:func:`part_load`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tooluse.engine.plan_file import PlanFile
from tooluse.model.action import ActionReference

__all__ = ["part_load"]

Array = NDArray[np.float64]


def part_load(plan: PlanFile | None, action: ActionReference, T_action: Array,
              T_ee: Array) -> tuple[Array, Array]:
    """What the part exerts on the tool now (``[f, m]``, world axes, N and N·m) and where
    (world, m), the action frame at ``T_action`` and the hand at ``T_ee`` (4x4, world): the
    level's work times its profile factor at the action's nearest waypoint, at the action
    frame; for a plan by statics, the part's whole wrench the force plan relies on there
    (work and reactions: ``-(weight + hand)``, given in the end-effector axes), at the hand
    (the part is not simulated as a mechanism: it supplies what the plan says it does)."""
    i = int(np.argmin(np.linalg.norm(action.actions[:, :3, 3] - T_action[:3, 3], axis=1)))
    fp = plan.force_plan if plan is not None else None
    if fp is not None and fp.load_model == "statics" and fp.waypoints[i].hand_wrench is not None:
        row = fp.waypoints[i]
        part = -(np.asarray(row.weight) + np.asarray(row.hand_wrench))
        R = T_ee[:3, :3]
        return np.concatenate([R @ part[:3], R @ part[3:]]), T_ee[:3, 3]
    return action.work(T_action, i), T_action[:3, 3]
