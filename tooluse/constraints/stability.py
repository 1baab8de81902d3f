"""C0 and ``stable``, grasp stability (thesis §4.1): the pads' ellipsoidal limit surface holds
the tool, along the reference tool path (C0, on the grasp and tool pose) or at the
configurations of the action path (``stable``).

Frames: the contact frame is the end-effector frame (``panda_grasptarget``): origin between
the pads, y along the pad normal (the closing direction), x and z in the pad plane. A
frictional patch contact with normal force ``n`` resists the tangential forces ``t_x, t_z``
up to ``mu n`` and the torsion ``m_y`` about the pad normal up to ``k mu n``, ``k = 0.6 r``
(:data:`TORSION_PER_RADIUS`). The grasp models (``gripper.friction_model``,
:data:`~tooluse.spec.robot.GRASP_MODELS`) say which patches carry what
(:func:`patch_loads`): ``one_pad`` (thesis eq. 4.1) and ``two_pads`` one patch with all of
``f_x, f_z, m_y`` and ``n = N'``, ``N`` or ``2 N`` (:func:`normal_force`); ``f_y``, ``m_x`` and
``m_z`` do not enter them, as in the thesis. ``soft_fingers``: two patches the handle's width
apart, so ``f_y`` shifts normal force between them and ``m_x, m_z`` are couples of their
friction forces: all six components enter.

Sign: the external wrench on the tool (its weight plus the task wrench the part exerts on it)
must be balanced by the hand, which supplies its negative. The limit surface is symmetric
(even in every component), so we evaluate it on the external wrench directly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.constraints.base import Builtin, VertexFilter
from tooluse.constraints.forces import grasp_scales, load_model
from tooluse.constraints.verdict import Verdict
from tooluse.constraints.wrenches import GRAVITY, grasp_wrenches, pad_width
from tooluse.model.action import ActionReference, action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.spec.resolve import LoadedTask
from tooluse.spec.robot import GRASP_MODELS
from tooluse.statics.socp import TORSION_PER_RADIUS

__all__ = ["C0", "GRAVITY", "MODELS", "TORSION_PER_RADIUS", "Stable", "c0_stable", "c0_values",
           "grasp_wrenches", "limit_surface_value", "limit_surface_verdict", "model_values",
           "normal_force", "patch_loads", "surface_points", "surface_values"]

Array = NDArray[np.float64]
MODELS = tuple(m for m in GRASP_MODELS if m != "patches")
"""The grasp models judged on a limit surface of the hand's wrench (the thesis's and its
variants); ``patches`` is judged by its critical load scale only
(:mod:`tooluse.constraints.forces`)."""


def normal_force(N: float, model: str) -> float:
    """``N'``, the normal force of the one patch of ``one_pad`` (``N``, thesis eq. 4.1) or
    ``two_pads`` (``2 N``: each of the two pads presses with the grip force ``N``)."""
    return N * (2.0 if model == "two_pads" else 1.0)


def patch_loads(w_contact: ArrayLike, N: float, model: str,
                width_m: float | None = None) -> list[tuple[float, float, float, float]]:
    """What each patch contact of ``model`` must carry of the external wrench ``w_contact``
    (``[f, m]``, N and N·m, contact axes about the contact origin), with grip force ``N``:
    ``(t_x, t_z, m_y, n)``, its tangential forces, its torsion and its normal force.

    ``one_pad``, ``two_pads``: one patch, ``(f_x, f_z, m_y, N')``. ``soft_fingers``: two
    patches at ``y = +-width_m / 2`` (the handle's width between the pads): normal forces
    ``N +- f_y / 2``, tangential forces ``f_x / 2 -+ m_z / d`` and ``f_z / 2 +- m_x / d``, the
    torsion ``m_y`` split in proportion to the normal forces."""
    if model not in MODELS:
        raise ValueError(f"model: expected one of {', '.join(MODELS)}, got {model!r}")
    w = np.asarray(w_contact, dtype=float)
    if model != "soft_fingers":
        return [(w[0], w[2], w[4], normal_force(N, model))]
    if width_m is None or not width_m > 0:
        raise ValueError("soft_fingers needs the handle's width between the pads (m)")
    n1, n2 = N + 0.5 * w[1], N - 0.5 * w[1]
    d = width_m
    t1 = (0.5 * w[0] - w[5] / d, 0.5 * w[2] + w[3] / d)
    t2 = (0.5 * w[0] + w[5] / d, 0.5 * w[2] - w[3] / d)
    return [(tx, tz, w[4] * n / (n1 + n2), n) for (tx, tz), n in ((t1, n1), (t2, n2))]


def limit_surface_value(w_contact: ArrayLike, N: float, mu: float, r: float,
                        model: str = "one_pad", width_m: float | None = None) -> float:
    """How far the external wrench ``w_contact`` (``[f, m]``, N and N·m, contact axes about the
    contact origin) is from making the grasp slip: < 1 holds, >= 1 slips. ``N`` the grip force
    (N), ``mu`` the friction coefficient, ``r`` the pad radius (m), ``width_m`` the handle's
    width between the pads (``soft_fingers``).

    The largest over the patches of :func:`patch_loads` of the ellipsoid
    ``(t_x^2 + t_z^2)/(mu n)^2 + m_y^2/(k mu n)^2``, ``k = 0.6 r``; infinite when a patch lifts
    off (``n <= 0``). For ``one_pad`` that is eq. 4.1; with ``f_y = m_x = m_z = 0``
    ``soft_fingers`` equals ``two_pads``."""
    patches = patch_loads(w_contact, N, model, width_m)
    k = TORSION_PER_RADIUS * r
    if model != "soft_fingers":
        ((fx, fz, my, n_eff),) = patches
        cap_f, cap_m = mu * n_eff, k * mu * n_eff
        return float((fx ** 2 + fz ** 2) / cap_f ** 2 + my ** 2 / cap_m ** 2)
    if min(n for *_, n in patches) <= 0.0:
        return math.inf  # the push along the pad normal lifts one pad off
    return float(max((tx * tx + tz * tz) / (mu * n) ** 2 + m_share**2 / (k * mu * n) ** 2
                     for tx, tz, m_share, n in patches))


def surface_points(w_contact: ArrayLike, N: float, mu: float, r: float, model: str = "one_pad",
                   width_m: float | None = None) -> Array:
    """The wrench as each patch of ``model`` carries it, in that patch's limit-surface units
    ``(t_x / mu n, t_z / mu n, m_y / k mu n)`` ((p, 3), one row per patch; a patch that lifts
    off is a row of infinities): inside the unit sphere it holds, and the largest squared norm
    is :func:`limit_surface_value`. What the limit-surface diagram draws."""
    k = TORSION_PER_RADIUS * r
    return np.array([(tx / (mu * n), tz / (mu * n), m / (k * mu * n)) if n > 0 else
                     (math.inf,) * 3 for tx, tz, m, n in patch_loads(w_contact, N, model,
                                                                     width_m)])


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
    """C0: at every waypoint of the reference of ``action`` the grasp holds the tool:
    :func:`grasp_verdict` at the reference poses."""
    return grasp_verdict("C0", loaded, action, action.reference)


def grasp_verdict(name: str, loaded: LoadedTask, action: ActionReference,
                  T_world_ee: Array, waypoints: ArrayLike | None = None) -> Verdict:
    """Whether the grasp holds the tool with the hand at each pose of ``T_world_ee`` (k, 4, 4)
    at ``waypoints`` (k,) of ``action`` (default: one pose per waypoint), under the robot's
    grasp model and the task's load model.

    The thesis's models with ``reaction: none`` judge the hand's wrench on the limit surface
    (:func:`limit_surface_verdict`: value < 1); otherwise the force problem's critical load
    scale ``s* >= 1`` (:func:`tooluse.constraints.forces.grasp_scales`). Detail: besides the
    limit surface's, ``critical_scale`` (the least ``s*`` over the waypoints) and
    ``load_model``."""
    g = loaded.robot.gripper
    scales = grasp_scales(loaded, action, T_world_ee, waypoints=waypoints)
    s_min = float(np.min(scales))
    loads = load_model(loaded)
    if _limit_surface(loaded):
        v = limit_surface_verdict(name, loaded, grasp_wrenches(
            loaded, action, T_world_ee, waypoints=waypoints), pad_width(loaded, action.T_ee_tool))
        return Verdict(v.constraint, v.ok, v.reason, {**v.detail, "critical_scale": s_min,
                                                      "load_model": loads})
    worst = int(np.argmin(scales))
    ok = s_min >= 1.0
    mu = loaded.friction_coefficient()
    reason = "" if ok else (
        f"the grasp slips: it holds {s_min:.3f} x the level's work wrench at waypoint {worst} "
        f"of {len(scales)} (grip {g.grip_force_n:g} N, mu {mu:g}, pad radius "
        f"{g.pad_radius_m:g} m, {g.friction_model}, loads by {loads})")
    return Verdict(name, ok, reason, {
        "critical_scale": s_min, "worst_waypoint": worst, "margin": s_min - 1.0,
        "grip_force_n": float(g.grip_force_n), "mu": float(mu),
        "pad_radius_m": float(g.pad_radius_m), "friction_model": g.friction_model,
        "load_model": loads})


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
        return grasp_verdict(self.name, problem.loaded, action, problem.world.fk(path.q))

    def vertex_filter(self, problem: Problem, assignment: Assignment,
                      variable: str) -> VertexFilter:
        action = action_reference(problem, assignment)

        def stable(q: np.ndarray, i: int) -> str:
            T = problem.world.fk(q)[None]
            return "" if grasp_verdict(self.name, problem.loaded, action, T, [i]).ok \
                else "stable"

        def batch(Q: np.ndarray, i: int) -> list[str]:
            T = problem.world.fk(Q)
            return ["" if grasp_verdict(self.name, problem.loaded, action, T[k:k + 1], [i]).ok
                    else "stable" for k in range(len(Q))] if _limit_surface(problem.loaded) \
                else ["" if s >= 1.0 else "stable" for s in grasp_scales(
                    problem.loaded, action, T, waypoints=np.full(len(Q), i))]

        stable.batch = batch  # type: ignore[attr-defined]
        return stable


def _limit_surface(loaded: LoadedTask) -> bool:
    """Whether the grasp is judged on the limit surface (the thesis's models, its loads)."""
    return load_model(loaded) == "thesis" and loaded.robot.gripper.friction_model in MODELS

