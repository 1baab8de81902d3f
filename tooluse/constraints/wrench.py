"""Task wrenches in the world and the joint torques that hold them (thesis §4.3).

Sign convention: a task wrench is what the part exerts on the tool, ``[f, m]`` (N, N·m) at the
action frame origin. With the robot at rest the motors must supply

    tau = g(q) - J_p(q)^T w_ext

where ``g(q)`` holds the arm (and the held tool) against gravity, ``J_p`` is the geometric
Jacobian of the hand at the point ``p`` where ``w_ext`` acts (world axes), and ``w_ext`` is the
external wrench on the robot in world axes about ``p``. The thesis's check (eq. 4.2) uses
``J^T w`` alone; ``include_gravity=False`` gives that.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tooluse.spec.resolve import LoadedTask
from tooluse.world.world import World

__all__ = ["motor_torques", "task_wrench_world"]

Array = NDArray[np.float64]


def task_wrench_world(loaded: LoadedTask, level: str, T_world_start: Array,
                      T_world_action: Array) -> Array:
    """The task wrench of ``level`` in world axes, about the action frame origin (6,).

    ``T_world_start`` is the action frame at the start of the path (the axes of
    ``expressed_in: start``), ``T_world_action`` its pose at this waypoint (``action``).
    """
    spec = loaded.task.wrench
    w = np.asarray(spec.levels[level].wrench, dtype=float)
    R = (T_world_start if spec.expressed_in == "start" else T_world_action)[:3, :3]
    return np.concatenate([R @ w[:3], R @ w[3:]])


def motor_torques(world: World, q: Array, point_world: Array, wrench_world: Array,
                  include_gravity: bool = True) -> Array:
    """Joint torques (N·m) holding ``q`` ((n,) or (N, n)) against ``wrench_world`` ((6,) or
    (N, 6)) acting on the hand at ``point_world`` ((3,) or (N, 3); both world frame) and, by
    default, gravity on the arm and the held tool: (n,) or (N, n)."""
    return world.kinematics.static_torques(
        q, world.payloads(), link=world.ee_link, point_world=point_world,
        wrench_world=wrench_world, include_gravity=include_gravity)
