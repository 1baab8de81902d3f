"""The action of a (G, T) assignment: the end-effector reference of xi_a and its wrenches."""

from __future__ import annotations

import numpy as np

from tooluse.constraints.wrench import task_wrench_world
from tooluse.geometry.se3 import invert
from tooluse.spec.resolve import LoadedTask

__all__ = ["ActionProblem"]


class ActionProblem:
    """The end-effector reference of xi_a for a grasp and tool start pose, with its wrenches."""

    def __init__(self, loaded: LoadedTask, T_ee_tool: np.ndarray, T_world_tool: np.ndarray,
                 level: str | None = None) -> None:
        self.loaded = loaded
        self.T_ee_tool = T_ee_tool
        self.level = level or loaded.task.wrench.default
        ts = loaded.task.tool_start
        T_tool_action = loaded.tool.action_frames[ts.action_frame].pose.matrix()
        self.T_world_start = T_world_tool @ T_tool_action
        self.actions = self.T_world_start @ loaded.task.tool_path.poses()  # (m, 4, 4)
        self.reference = self.actions @ invert(T_tool_action) @ invert(T_ee_tool)
        self.wrenches = np.stack([task_wrench_world(loaded, self.level, self.T_world_start, T)
                                  for T in self.actions])
