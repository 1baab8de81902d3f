"""The action of a (G, T) pair: the end-effector reference of xi_a and its wrenches.

For a grasp G (``T_ee_tool``) and a tool start pose T (``T_world_tool``), the tool path xi_T (poses
of the action frame relative to its start) becomes the world poses of the action frame ``actions``
(m, 4, 4), of the hand ``reference = actions @ T_action_ee`` (m, 4, 4) with ``T_action_ee =
T_action_tool @ T_tool_ee``, and the task wrench at each waypoint ``wrenches`` (m, 6): what the part
exerts on the tool, ``[f, m]`` in world axes about the action frame origin (N, N·m), the level's
wrench times its ``profile`` factor there. The tool path is a path of the action frame: its
deviation is measured there (``fk(q) @ T_ee_action``), IK is solved for the hand pose.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from tooluse.geometry.se3 import invert
from tooluse.spec.resolve import LoadedTask

if TYPE_CHECKING:
    from tooluse.model.assignment import Assignment
    from tooluse.model.problem import Problem

__all__ = ["ActionReference", "action_reference", "task_wrench_world"]

Array = NDArray[np.float64]


def task_wrench_world(loaded: LoadedTask, level: str, T_world_start: Array,
                      T_world_action: Array) -> Array:
    """The task wrench of ``level`` in world axes, about the action frame origin: the one
    place the task's ``expressed_in`` is read.

    ``T_world_start`` is the action frame at the start of the path (the axes of
    ``expressed_in: start``, fixed in the world), ``T_world_action`` its pose now ((4, 4) or
    (k, 4, 4): the axes of ``action``, which move with it). Shape (6,) when the axes are the
    start's, else (6,) or (k, 6) as ``T_world_action``.
    """
    spec = loaded.task.wrench
    w = np.asarray(spec.levels[level].wrench, dtype=float)
    R = (T_world_start if spec.expressed_in == "start" else T_world_action)[..., :3, :3]
    return np.concatenate([R @ w[:3], R @ w[3:]], axis=-1)


class ActionReference:
    """The end-effector reference of xi_a for a grasp and tool start pose, with its wrenches."""

    def __init__(self, loaded: LoadedTask, T_ee_tool: Array, T_world_tool: Array,
                 level: str | None = None) -> None:
        self.loaded = loaded
        self.T_ee_tool = np.asarray(T_ee_tool, dtype=float)
        self.level = loaded.task.wrench.default if level is None else level
        ts = loaded.task.tool_start
        T_tool_action = loaded.tool.action_frames[ts.action_frame].pose.matrix()
        self.T_world_start = np.asarray(T_world_tool, dtype=float) @ T_tool_action
        self.actions = self.T_world_start @ loaded.task.tool_path.poses()  # (m, 4, 4)
        self.T_ee_action = self.T_ee_tool @ T_tool_action  # (4, 4) action frame in the hand
        self.T_action_ee = invert(self.T_ee_action)
        self.reference = self.actions @ self.T_action_ee
        profile = loaded.task.wrench.levels[self.level].profile
        self.profile = np.ones(len(self.actions)) if profile is None else np.asarray(
            profile, dtype=float)
        """The level's factor at each waypoint (m,) (``profile``; 1 when it has none)."""
        self.wrenches = np.stack([self.task_wrench(T) for T in self.actions]) \
            * self.profile[:, None]

    def task_wrench(self, T_world_action: Array) -> Array:
        """The task wrench of this level in world axes about the action frame's origin, the
        action frame at ``T_world_action`` ((4, 4) or (k, 4, 4)): :func:`task_wrench_world`,
        (6,) when it is fixed in the world (``expressed_in: start``), else one per pose."""
        return task_wrench_world(self.loaded, self.level, self.T_world_start, T_world_action)

    def work(self, T_world_action: Array, waypoints: Array) -> Array:
        """The part's work on the tool with the action frame at ``T_world_action`` ((4, 4) or
        (k, 4, 4)), at the load of ``waypoints`` (index or (k,) indices): the level's wrench
        there times its profile factor, world axes about the action frame's origin, (6,) or
        (k, 6). The one load the executions apply (:func:`tooluse.sim.loads.part_load`) and
        the torque check's midpoints assume."""
        f = np.asarray(self.profile)[waypoints]
        return np.asarray(self.task_wrench(T_world_action)) * np.asarray(f)[..., None]

    def __len__(self) -> int:
        return len(self.reference)


def action_reference(problem: Problem, assignment: Assignment) -> ActionReference:
    """The :class:`ActionReference` of the assignment's grasp and tool pose at the problem's
    wrench level (memoised)."""
    G, T = assignment.grasp, assignment.tool_pose
    return assignment.memoised(("action", G.key, T.key, problem.level), lambda: ActionReference(
        problem.loaded, G.T_ee_tool, T.T_world_tool, problem.level))
