"""The wrench on the held tool as the grasp sees it: its weight and the task's wrench in the
contact axes (the end-effector frame: origin between the pads, y along the pad normal) about
the contact origin, and the handle's width between the pads."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.model.action import ActionReference
from tooluse.spec.resolve import LoadedTask
from tooluse.world.poses import grip_width

__all__ = ["GRAVITY", "grasp_wrenches", "pad_width"]

Array = NDArray[np.float64]
GRAVITY = np.array([0.0, 0.0, -9.81])  # m/s^2, world frame


def _cross(a: Array, b: Array) -> Array:
    """Row-wise cross products of (k, 3) arrays (``np.cross`` costs more for small ones)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def grasp_wrenches(loaded: LoadedTask, action: ActionReference, T_world_ee: Array,
                   split: bool = False, waypoints: ArrayLike | None = None) -> Array:
    """The external wrench on the tool in contact axes about the contact origin (k, 6), with
    the hand at each pose of ``T_world_ee`` ((4, 4) or (k, 4, 4)) holding the tool at the grasp of
    ``action``: the tool's weight at its centre of mass plus the task wrench of the action's level
    at the action frame the hand carries (:meth:`ActionReference.task_wrench`, in the axes the
    task's ``expressed_in`` says), times the level's profile factor at ``waypoints`` (k,) (default:
    one pose per waypoint in order, or else the first's). Moments are moved to the contact origin:
    ``m + r x f``. With ``split``, the weight's and the task's parts apart, (2, k, 6).

    C0 evaluates it at the reference poses of the hand, ``stable`` where the action path's
    configurations put the hand."""
    T_ee = np.asarray(T_world_ee, dtype=float).reshape(-1, 4, 4)
    R_t = np.swapaxes(T_ee[:, :3, :3], 1, 2)  # world -> contact axes
    mass = loaded.tool.mass
    C = action.T_ee_action
    com_ee = (action.T_ee_tool @ np.array([*mass.com_m, 1.0]))[:3]
    w = action.task_wrench(T_ee @ C)  # world axes: (6,) fixed in the world, else (k, 6)
    if w.ndim == 1:
        f_task, m_task = R_t @ w[:3], R_t @ w[3:]
    else:
        f_task = np.einsum("kij,kj->ki", R_t, w[:, :3])
        m_task = np.einsum("kij,kj->ki", R_t, w[:, 3:])
    if waypoints is not None:
        factor = action.profile[np.asarray(waypoints)]
    else:
        factor = action.profile if len(T_ee) == len(action.profile) else action.profile[:1]
    f_task, m_task = f_task * factor[:, None], m_task * factor[:, None]
    weight = R_t @ (mass.mass_kg * GRAVITY)
    task = np.concatenate([np.broadcast_to(f_task, weight.shape),
                           m_task + _cross(C[:3, 3], f_task)], axis=1)
    own = np.concatenate([weight, _cross(com_ee, weight)], axis=1)
    return np.stack([own, task]) if split else own + task


def pad_width(loaded: LoadedTask, T_ee_tool: Array) -> float:
    """The handle's width between the pads for grasp ``T_ee_tool`` (m)."""
    handle = loaded.tool.handle
    return grip_width(handle.pose.matrix(), handle.size_m, T_ee_tool)
