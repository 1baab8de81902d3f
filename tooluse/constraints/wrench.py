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

from tooluse.geometry.se3 import invert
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
    """Joint torques (N·m) holding ``q`` against ``wrench_world`` acting at ``point_world``
    (both world frame) and, by default, gravity on the arm and the held tool."""
    T_ee = world.fk(q)
    point_ee = (invert(T_ee) @ np.append(point_world, 1.0))[:3]
    J = world.kinematics.jacobian(q, world.ee_link, point=point_ee)
    tau = -J.T @ np.asarray(wrench_world, dtype=float)
    if include_gravity:
        tau = tau + world.gravity_torques(q)
    return tau
