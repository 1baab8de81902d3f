"""C0, grasp stability (thesis §4.1): the pads' ellipsoidal limit surface holds the tool.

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

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.constraints.action import ActionProblem
from tooluse.constraints.verdict import Verdict
from tooluse.spec.resolve import LoadedTask

__all__ = ["GRAVITY", "c0_stable", "contact_wrenches", "limit_surface_value",
           "wrench_about"]

Array = NDArray[np.float64]
GRAVITY = np.array([0.0, 0.0, -9.81])  # m/s^2, world frame


def limit_surface_value(w_contact: ArrayLike, N: float, mu: float, r: float,
                        model: str = "one_pad") -> float:
    """The ellipsoid value ``f_x^2/(mu N')^2 + f_z^2/(mu N')^2 + m_y^2/(k mu N')^2``.

    ``w_contact`` is ``[f, m]`` (N, N·m) in contact axes about the contact origin; ``N`` the grip
    force (N), ``mu`` the friction coefficient, ``r`` the pad radius (m), ``k = 0.6 r``.
    ``model`` ``one_pad`` takes ``N' = N`` (eq. 4.1), ``two_pads`` ``N' = 2 N``. The grasp is
    stable iff the value is < 1.
    """
    if model not in ("one_pad", "two_pads"):
        raise ValueError(f"model: expected 'one_pad' or 'two_pads', got {model!r}")
    w = np.asarray(w_contact, dtype=float)
    n_eff = N * (2.0 if model == "two_pads" else 1.0)
    cap_f = mu * n_eff
    cap_m = 0.6 * r * mu * n_eff
    return float((w[0] ** 2 + w[2] ** 2) / cap_f ** 2 + w[4] ** 2 / cap_m ** 2)


def wrench_about(force: Array, moment: Array, point: Array, origin: Array) -> Array:
    """The wrench ``[f, m]`` acting at ``point`` moved to ``origin`` (same axes):
    ``f`` unchanged, ``m + (point - origin) x f``."""
    return np.concatenate([force, moment + np.cross(point - origin, force)])


def contact_wrenches(loaded: LoadedTask, problem: ActionProblem) -> Array:
    """External wrench on the tool at each waypoint, in contact axes about the contact origin
    (m, 6): the tool's weight at its COM plus the task wrench at the action point."""
    mass = loaded.tool.mass
    com_tool = np.array([*mass.com_m, 1.0])
    weight = mass.mass_kg * GRAVITY
    out = []
    for T_ee, T_act, w in zip(problem.reference, problem.actions, problem.wrenches,
                              strict=True):
        o = T_ee[:3, 3]
        T_world_tool = T_ee @ problem.T_ee_tool
        com_world = (T_world_tool @ com_tool)[:3]
        w_world = wrench_about(np.asarray(w[:3]), np.asarray(w[3:]), T_act[:3, 3], o) + \
            wrench_about(weight, np.zeros(3), com_world, o)
        R = T_ee[:3, :3]
        out.append(np.concatenate([R.T @ w_world[:3], R.T @ w_world[3:]]))
    return np.array(out)


def c0_stable(loaded: LoadedTask, problem: ActionProblem) -> Verdict:
    """C0: at every waypoint of ``problem`` the limit surface holds the tool (value < 1).

    Detail: ``max_value`` (worst ellipsoid value), ``worst_waypoint``, ``margin = 1 -
    max_value``, and the grip parameters used.
    """
    t0 = time.perf_counter()
    g = loaded.robot.gripper
    mu = loaded.friction_coefficient()
    values = [limit_surface_value(w, g.grip_force_n, mu, g.pad_radius_m, g.friction_model)
              for w in contact_wrenches(loaded, problem)]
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
    return Verdict("C0", ok, reason, detail, time.perf_counter() - t0)
