"""C0 and ``stable``, grasp stability (thesis §4.1): the pads' ellipsoidal limit surface holds
the tool, along the reference tool path (C0, on the grasp and tool pose) or at the
configurations of the action path (``stable``).

Frames: the contact frame is the end-effector frame (``panda_grasptarget``): origin between
the pads, y along the pad normal (the closing direction), x and z in the pad plane. The
frictional patch contact resists tangential forces ``f_x, f_z`` up to ``mu N'`` and the torsion
``m_y`` about the pad normal up to ``k mu N'`` with ``k = 0.6 r``; ``N' = N`` (``one_pad``,
thesis eq. 4.1) or ``2 N`` (``two_pads``). ``f_y`` is taken by the normal force and ``m_x, m_z``
by the pads' pressure distribution, so they do not enter (as in the thesis).

Sign: the external wrench on the tool (its weight plus the task wrench the part exerts on it)
must be balanced by the hand, which supplies its negative. The limit surface is symmetric
(even in every component), so we evaluate it on the external wrench directly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.constraints.base import Builtin, VertexFilter
from tooluse.constraints.verdict import Verdict
from tooluse.model.action import ActionReference, action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.spec.resolve import LoadedTask
from tooluse.world.poses import grip_width

__all__ = ["C0", "GRAVITY", "MODELS", "Stable", "c0_stable", "c0_values", "grasp_wrenches",
           "limit_surface_value", "limit_surface_verdict", "model_values", "surface_values"]

Array = NDArray[np.float64]
GRAVITY = np.array([0.0, 0.0, -9.81])  # m/s^2, world frame
MODELS = ("one_pad", "two_pads", "soft_fingers")
"""The grasp models a robot spec's ``gripper.friction_model`` may name."""


def limit_surface_value(w_contact: ArrayLike, N: float, mu: float, r: float,
                        model: str = "one_pad", width_m: float | None = None) -> float:
    """How far the external wrench ``w_contact`` (``[f, m]``, N and N·m, contact axes about the
    contact origin) is from making the grasp slip: < 1 holds, >= 1 slips. ``N`` the grip force
    (N), ``mu`` the friction coefficient, ``r`` the pad radius (m), ``k = 0.6 r``.

    ``one_pad`` (eq. 4.1) and ``two_pads`` (``N' = 2 N``):
    ``f_x^2/(mu N')^2 + f_z^2/(mu N')^2 + m_y^2/(k mu N')^2``; ``f_y``, ``m_x``, ``m_z`` do not
    enter. ``soft_fingers``: two patches at ``y = +-width_m / 2`` (the handle's width between
    the pads), each an ellipsoidal limit surface of its own normal force. ``f_y`` shifts the
    normal forces to ``N +- f_y / 2``; the tangential forces split as ``f_x / 2 -+ m_z / d`` and
    ``f_z / 2 +- m_x / d`` (the moments about the in-plane axes are couples of the two patches'
    friction forces); the torsion ``m_y`` splits in proportion to the normal forces; the value
    is the larger of the two patches'. With ``f_y = m_x = m_z = 0`` it equals ``two_pads``.
    """
    if model not in MODELS:
        raise ValueError(f"model: expected 'one_pad', 'two_pads' or 'soft_fingers', got {model!r}")
    w = np.asarray(w_contact, dtype=float)
    if model == "soft_fingers":
        if width_m is None or not width_m > 0:
            raise ValueError("soft_fingers needs the handle's width between the pads (m)")
        n1, n2 = N + 0.5 * w[1], N - 0.5 * w[1]
        if min(n1, n2) <= 0.0:
            return math.inf  # the push along the pad normal lifts one pad off
        d = width_m
        t1 = (0.5 * w[0] - w[5] / d, 0.5 * w[2] + w[3] / d)
        t2 = (0.5 * w[0] + w[5] / d, 0.5 * w[2] - w[3] / d)
        value = 0.0
        for (tx, tz), n in ((t1, n1), (t2, n2)):
            m_share = w[4] * n / (n1 + n2)
            value = max(value, (tx * tx + tz * tz) / (mu * n) ** 2
                        + m_share**2 / (0.6 * r * mu * n) ** 2)
        return float(value)
    n_eff = N * (2.0 if model == "two_pads" else 1.0)
    cap_f = mu * n_eff
    cap_m = 0.6 * r * mu * n_eff
    return float((w[0] ** 2 + w[2] ** 2) / cap_f ** 2 + w[4] ** 2 / cap_m ** 2)


def _cross(a: Array, b: Array) -> Array:
    """Row-wise cross products of (k, 3) arrays (``np.cross`` costs more for small ones)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def grasp_wrenches(loaded: LoadedTask, action: ActionReference, T_world_ee: Array) -> Array:
    """The external wrench on the tool in contact axes about the contact origin (k, 6), with
    the hand at each pose of ``T_world_ee`` ((4, 4) or (k, 4, 4)) holding the tool at the
    grasp of ``action``: the tool's weight at its centre of mass plus the task wrench of the
    action's level at the action frame (carried by the hand; its axes those of the action
    frame at the start pose, or of the moving action frame, as the task's ``expressed_in``
    says). Moments are moved to the contact origin: ``m + r x f``.

    C0 evaluates it at the reference poses of the hand, ``stable`` where the action path's
    configurations put the hand."""
    T_ee = np.asarray(T_world_ee, dtype=float).reshape(-1, 4, 4)
    R_t = np.swapaxes(T_ee[:, :3, :3], 1, 2)  # world -> contact axes
    ts, mass = loaded.task.tool_start, loaded.tool.mass
    C = action.T_ee_tool @ loaded.tool.action_frames[ts.action_frame].pose.matrix()
    com_ee = (action.T_ee_tool @ np.array([*mass.com_m, 1.0]))[:3]
    w = np.asarray(loaded.task.wrench.levels[action.level].wrench, dtype=float)
    if loaded.task.wrench.expressed_in == "start":
        R0 = action.T_world_start[:3, :3]
        f_task = R_t @ (R0 @ w[:3])
        m_task = R_t @ (R0 @ w[3:])
    else:  # in the action frame, which the hand carries: fixed in contact axes
        f_task = np.broadcast_to(C[:3, :3] @ w[:3], (len(T_ee), 3))
        m_task = np.broadcast_to(C[:3, :3] @ w[3:], (len(T_ee), 3))
    weight = R_t @ (mass.mass_kg * GRAVITY)
    force = f_task + weight
    moment = m_task + _cross(C[:3, 3], f_task) + _cross(com_ee, weight)
    return np.concatenate([force, moment], axis=1)


def pad_width(loaded: LoadedTask, T_ee_tool: Array) -> float:
    """The handle's width between the pads for grasp ``T_ee_tool`` (m)."""
    handle = loaded.tool.handle
    return grip_width(handle.pose.matrix(), handle.size_m, T_ee_tool)


def surface_values(loaded: LoadedTask, w_contact: Array, width_m: float | None,
                   model: str | None = None) -> list[float]:
    """The limit-surface value of each contact wrench of ``w_contact`` (m, 6) under the
    robot's grip and ``model`` (default: the robot spec's ``friction_model``)."""
    g = loaded.robot.gripper
    mu = loaded.friction_coefficient()
    m = model or g.friction_model
    return [limit_surface_value(w, g.grip_force_n, mu, g.pad_radius_m, m, width_m)
            for w in np.atleast_2d(w_contact)]


def limit_surface_verdict(name: str, loaded: LoadedTask, w_contact: Array,
                          width_m: float | None = None) -> Verdict:
    """The verdict of the limit surface on contact wrenches ``w_contact`` (m, 6), one per
    waypoint: it holds when every value is < 1.

    Detail: ``max_value`` (worst ellipsoid value), ``worst_waypoint``, ``margin = 1 -
    max_value``, and the grip parameters used."""
    g = loaded.robot.gripper
    mu = loaded.friction_coefficient()
    values = surface_values(loaded, w_contact, width_m)
    worst = int(np.argmax(values))
    vmax = float(values[worst])
    ok = vmax < 1.0
    reason = "" if ok else (
        f"the grasp slips: limit-surface value {vmax:.3f} >= 1 at waypoint {worst} of "
        f"{len(values)} (grip {g.grip_force_n:g} N, mu {mu:g}, pad radius {g.pad_radius_m:g} m, "
        f"{g.friction_model})")
    detail = {"max_value": vmax, "worst_waypoint": worst, "margin": 1.0 - vmax,
              "grip_force_n": float(g.grip_force_n), "mu": float(mu),
              "pad_radius_m": float(g.pad_radius_m), "friction_model": g.friction_model}
    return Verdict(name, ok, reason, detail)


def model_values(loaded: LoadedTask, action: ActionReference, T_world_ee: Array,
                 models: tuple[str, ...] = MODELS) -> dict[str, float]:
    """The worst limit-surface value (< 1 holds) of the external wrench on the tool of
    ``action``'s grasp and level, the hand at each pose of ``T_world_ee`` ((4, 4) or
    (k, 4, 4)), under each grasp model of ``models``, whatever the robot spec chose."""
    width = pad_width(loaded, action.T_ee_tool)
    W = grasp_wrenches(loaded, action, T_world_ee)
    return {m: max(surface_values(loaded, W, width, m)) for m in models}


def c0_values(loaded: LoadedTask, action: ActionReference,
              models: tuple[str, ...] = MODELS) -> dict[str, float]:
    """What C0 would find (its worst value along the reference of ``action``) under each
    grasp model of ``models``: e.g. the thesis's eq. 4.1 (``one_pad``) beside the robot's."""
    return model_values(loaded, action, action.reference, models)


def c0_stable(loaded: LoadedTask, action: ActionReference) -> Verdict:
    """C0: at every waypoint of the reference of ``action`` the limit surface holds the tool
    (value < 1); detail as :func:`limit_surface_verdict`."""
    return limit_surface_verdict("C0", loaded, grasp_wrenches(loaded, action, action.reference),
                                 pad_width(loaded, action.T_ee_tool))


class C0(Builtin):
    """C0: the grasp holds along the reference tool path (eq. 4.1)."""

    name = "C0"

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:
        return c0_stable(problem.loaded, action_reference(problem, assignment))


class Stable(Builtin):
    """``stable``: the grasp holds at every configuration of the action path, the hand where
    the configuration puts it."""

    name = "stable"

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:
        path = assignment[variable]
        action = action_reference(problem, assignment)
        return limit_surface_verdict(self.name, problem.loaded, grasp_wrenches(
            problem.loaded, action, problem.world.fk(path.q)),
            pad_width(problem.loaded, action.T_ee_tool))

    def vertex_filter(self, problem: Problem, assignment: Assignment,
                      variable: str) -> VertexFilter:
        action = action_reference(problem, assignment)
        width = pad_width(problem.loaded, action.T_ee_tool)

        def stable(q: np.ndarray, i: int) -> str:
            w = grasp_wrenches(problem.loaded, action, problem.world.fk(q))
            return "" if surface_values(problem.loaded, w, width)[0] < 1.0 else "stable"

        return stable
