"""The force problem of a grasp and tool pose: what the hand must hold, and each constraint's
critical load scale ``s*`` (issue 20).

The tool is in equilibrium under its weight, the work wrench of the level scaled by ``s``
(what the part resists the motion with, :class:`~tooluse.model.action.ActionReference`), the
part's reactions (the task's ``wrench.reaction``: a bilateral set, contacts with friction) and
the hand's wrench, carried by the pads within the grasp model's cones
(:class:`~tooluse.statics.socp.Hand`) and by the arm within its torque limits. ``s*`` is the
largest scale for which such a distribution exists (:mod:`tooluse.statics.socp`):

* C0 / ``stable``: the grasp alone (the arm rigid), :func:`grasp_scales`;
* C2: the torques alone (the hand rigid), :func:`torque_solutions`;
* jointly: one distribution inside the pads' cones and the torque limits.

``s* >= 1`` holds. With ``reaction: none`` (:func:`without_reaction`: the thesis's model)
the hand's wrench is determined, ``-(weight + s work)``, and the thesis's grasp models have
closed forms (:mod:`tooluse.statics.closed`); the patch model is the cone program either way.

Frames: contact axes (the end-effector frame: origin between the pads, y along the pad
normal) about the contact origin; N, N·m.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.constraints.wrenches import grasp_wrenches, pad_width
from tooluse.errors import ToolUseError
from tooluse.model.action import ActionReference
from tooluse.model.problem import Problem
from tooluse.model.timing import peak_motions, segment_motions
from tooluse.model.values import Grasp
from tooluse.spec.reaction import reaction_columns
from tooluse.spec.resolve import LoadedTask
from tooluse.statics import closed
from tooluse.statics.socp import Block, Hand, Solution, Torque, contact_basis, solve

__all__ = ["LOAD_MODELS", "Loads", "grasp_scales", "hand_of", "load_model", "loads",
           "statics", "torque_ratios", "torque_scales", "torque_solutions", "without_reaction"]

Array = NDArray[np.float64]

LOAD_MODELS = ("thesis", "statics")
"""``thesis``: the whole wrench on the hand (``reaction: none``); ``statics``: the part
reacts what its ``reaction`` allows, the hand holds the rest."""


def load_model(loaded: LoadedTask) -> str:
    """``statics`` when the task declares a reaction, else ``thesis``."""
    return "thesis" if loaded.task.wrench.reaction is None else "statics"


def without_reaction(loaded: LoadedTask) -> LoadedTask:
    """A copy of ``loaded`` with ``reaction: none``: the thesis's model, the whole wrench on
    the hand (recorded in its plans as ``loads: thesis``)."""
    if loaded.task.wrench.reaction is None:
        return loaded
    wrench = loaded.task.wrench.model_copy(update={"reaction": None})
    task = loaded.task.model_copy(update={"wrench": wrench})
    return dataclasses.replace(loaded, task=task, reaction_removed=True)


@dataclass(frozen=True)
class Loads:
    """The force problem's wrenches at K hand poses (contact axes about the contact origin):
    ``fixed`` (K, 6) the tool's weight, ``work`` (K, 6) the level's work wrench at scale 1,
    ``reactions`` (K, 6, nr) the reaction columns in ``blocks``."""

    fixed: Array
    work: Array
    reactions: Array
    blocks: tuple[Block, ...]


def _to_contact(T_world_ee: Array, point_world: Array, cols_world: Array) -> Array:
    """Unit wrenches ``cols_world`` (K, 6, c) in world axes about ``point_world`` (K, 3) as
    wrenches in the contact axes of ``T_world_ee`` (K, 4, 4) about its origin."""
    f, m = cols_world[:, :3], cols_world[:, 3:]
    r = (point_world - T_world_ee[:, :3, 3])[:, :, None]  # (K, 3, 1)
    m = m + np.cross(r, f, axis=1)
    Rt = np.swapaxes(T_world_ee[:, :3, :3], 1, 2)
    return np.concatenate([Rt @ f, Rt @ m], axis=1)


def loads(loaded: LoadedTask, action: ActionReference, T_world_ee: Array,
          waypoints: NDArray[np.intp] | None = None) -> Loads:
    """The :class:`Loads` with the hand at ``T_world_ee`` (K, 4, 4) at ``waypoints`` (K,)
    (default: one pose per waypoint, in order)."""
    T = np.asarray(T_world_ee, dtype=float).reshape(-1, 4, 4)
    K = len(T)
    wp = np.arange(K) if waypoints is None else np.asarray(waypoints)
    own, task = grasp_wrenches(loaded, action, T, split=True, waypoints=wp)
    reaction = loaded.task.wrench.reaction
    if reaction is None:
        return Loads(own, task, np.zeros((K, 6, 0)), ())
    S = action.T_world_start
    rolling = any(c.point == "rolling" for c in reaction.contacts)
    path = loaded.task.tool_path.contacts() if rolling else None  # type: ignore[union-attr]
    at = wp if rolling else wp[:1]  # fixed points: one set serves every waypoint
    pts = np.empty((len(at), len(reaction.contacts), 3))  # (w, c, 3)
    for j, c in enumerate(reaction.contacts):
        pts[:, j] = path[at] if c.point == "rolling" else c.point  # type: ignore[index]
    C, blocks = reaction_columns(reaction, pts)  # (w, 6, nr), start axes
    W = np.concatenate([S[:3, :3] @ C[:, :3], S[:3, :3] @ C[:, 3:]], axis=1)  # world axes
    W = np.broadcast_to(W, (K, *W.shape[1:]))
    R = _to_contact(T, np.broadcast_to(S[:3, 3], (K, 3)), W)
    return Loads(own, task, R, tuple(Block(*b) for b in blocks))  # type: ignore[arg-type]


def hand_of(loaded: LoadedTask, action: ActionReference, model: str | None = None) -> Hand:
    """The :class:`Hand` of the robot's gripper for ``action``'s grasp under ``model``
    (default: the robot's ``friction_model``); ``soft_fingers`` has no cone form."""
    g = loaded.robot.gripper
    kind = model or g.friction_model
    if kind == "soft_fingers":
        raise ToolUseError(
            f"{loaded.robot_file}: gripper.friction_model soft_fingers fixes the pads' torsion "
            "split by their normal forces, so it cannot share a load with the part's reaction "
            f"({loaded.task_file}: wrench.reaction); use patches, one_pad or two_pads, or plan "
            "with the thesis's loads (tooluse plan --loads thesis)")
    return Hand(kind, float(g.grip_force_n), float(loaded.friction_coefficient()),  # type: ignore[arg-type]
                float(g.pad_radius_m), pad_width(loaded, action.T_ee_tool))


def grasp_scales(loaded: LoadedTask, action: ActionReference, T_world_ee: Array,
                 model: str | None = None, waypoints: ArrayLike | None = None) -> Array:
    """C0's critical load scale ``s*`` (K,) at each hand pose of ``T_world_ee`` (K, 4, 4) at
    ``waypoints`` (K,) (default: one pose per waypoint), the grasp alone, under ``model`` (default:
    the robot's): closed forms for the thesis's models with ``reaction: none``, else the cone
    program."""
    m = model or loaded.robot.gripper.friction_model
    ld = loads(loaded, action, T_world_ee, None if waypoints is None else np.asarray(waypoints))
    if loaded.task.wrench.reaction is None and m in closed.MODELS:
        g = loaded.robot.gripper
        return closed.grasp_scale(m, ld.fixed, ld.work, float(g.grip_force_n),
                                  float(loaded.friction_coefficient()), float(g.pad_radius_m),
                                  pad_width(loaded, action.T_ee_tool))
    return solve("scale", hand_of(loaded, action, m), ld.fixed, ld.work, ld.reactions,
                 ld.blocks).value


def torque_solutions(loaded: LoadedTask, action: ActionReference, kinematics: object,
                     ee_link: str, Q: Array, waypoints: NDArray[np.intp], lim: Array,
                     arm_gravity: bool, question: str, grasp: bool,
                     model: str | None = None) -> tuple[Solution, Array]:
    """The force problem at configurations ``Q`` (K, n) of ``waypoints`` (K,), the hand
    where ``Q`` puts it: ``question`` ``"scale"`` (``s*``) or ``"ratio"`` (the least
    worst-joint torque ratio at s = 1), with the pads' cones (``grasp``, the joint problem)
    or the hand rigid (C2). Also the joint torques of each solution's distribution (K, n)
    (NaN where none exists)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    T = kinematics.fk(Q, ee_link)  # type: ignore[attr-defined]
    ld = loads(loaded, action, T, waypoints)
    J = kinematics.jacobian(Q, ee_link, frame="local")  # type: ignore[attr-defined]
    A = np.swapaxes(J, 1, 2)  # (K, n, 6): tau = tau0 + J^T w_hand (contact axes)
    tau0 = kinematics.static_torques(Q, (), arm_gravity=arm_gravity)  # type: ignore[attr-defined]
    hand = hand_of(loaded, action, model) if grasp else Hand("rigid")
    sol = solve(question, hand, ld.fixed, ld.work, ld.reactions, ld.blocks,  # type: ignore[arg-type]
                Torque(A, tau0, lim))
    w_hand = np.einsum("ij,kj->ki", hand.wrench_map(), sol.hand)
    tau = tau0 + np.einsum("kij,kj->ki", A, w_hand)
    return sol, tau


def statics(problem: Problem) -> bool:
    """Whether the problem's loads are by statics (its task declares a reaction)."""
    return problem.loaded.task.wrench.reaction is not None


def _arm(problem: Problem, grasp: Grasp) -> tuple[object, str, Array, bool]:
    """The arm's kinematic model with the hand closed on ``grasp`` (the fingers' masses where
    they hold the handle), its end effector, torque limits and whether its weight counts."""
    w = problem.world
    with w.holding(grasp.T_ee_tool):
        kin = w.kinematics
    return (kin, w.ee_link, np.asarray(w.torque_limits, dtype=float),
            bool(problem.params.include_arm_gravity))


def torque_ratios(problem: Problem, grasp: Grasp, action: ActionReference, Q: Array,
                  waypoints: NDArray[np.intp], cones: bool, margin: Array | None = None
                  ) -> Array:
    """``|tau_j| / lim_j`` (K, n) at configurations ``Q`` (K, n) of ``waypoints`` (K,) under
    the distribution of the load that keeps the worst joint lowest (at scale 1), with the
    pads' cones (``cones``: the joint problem) or the hand rigid (C2); infinite rows where
    no distribution exists. With ``reaction: none`` the distribution is the only one:
    :meth:`Problem.torque_ratios` (and, with ``cones``, infinite where C0's grasp model
    fails at that waypoint's reference pose).

    With ``margin`` (K, n) N·m (:func:`inertial_margin`) the ratio is
    ``(|tau_j| + margin_j) / lim_j``: exact for ``reaction: none``; with a reaction the
    distribution is still the one best for the static torques, so a configuration another
    distribution would fit may be refused (conservative, never the other way)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    wp = np.asarray(waypoints)
    if not statics(problem):
        ratios = np.atleast_2d(problem.torque_ratios(grasp, Q, action.actions[wp][:, :3, 3],
                                                     action.wrenches[wp]))
        if cones:
            ok = _grasp_holds(problem, action, wp)
            ratios = np.where(ok[:, None], ratios, np.inf)
    else:
        kin, link, lim, gravity = _arm(problem, grasp)
        sol, tau = torque_solutions(problem.loaded, action, kin, link, Q, wp, lim, gravity,
                                    "ratio", cones)
        ratios = np.where(np.isfinite(sol.value)[:, None], np.abs(tau) / lim, np.inf)
    if margin is not None:
        ratios = ratios + margin / np.asarray(problem.world.torque_limits, dtype=float)
    return ratios


def inertial_margin(problem: Problem, grasp: Grasp, Q: Array,
                    motions: tuple[Array, Array] | None = None) -> Array:
    """The inertial torques (m, n) N·m the execution's timing law may ask at each
    configuration of the joint path ``Q`` (m, n), the tool held at ``grasp``: per joint the
    largest ``|M(q_i) qdd + C(q_i, qd) qd|`` over ``motions``, pairs of accelerations and
    velocities ((m, s, n) rad/s² and rad/s, the same instant), by default the timing law's
    (:func:`~tooluse.model.timing.peak_motions`: starting, stopping and cruising along the
    segments either side of ``q_i`` at :data:`~tooluse.model.timing.ACCEL_RAD_S2` and
    :data:`~tooluse.model.timing.SPEED_RAD_S`, and a blend's turn); ``M`` the arm's inertia
    with the tool (:meth:`World.mass_matrix`, the URDF's inertial parameters) and ``C qd`` its
    velocity products (:meth:`World.velocity_torques`). Both matter: in one screw plan at
    4 x hard (s0/validate/screw_driving/torque_on/0017, replayed at bf2a02e) both simulators
    held joint 6 at 0.859 of its limit at zero acceleration where the static torque was
    0.843: the velocity products, 0.016, make up the rest to 1e-4."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    acc, vel = peak_motions(Q) if motions is None else (np.asarray(motions[0]),
                                                        np.asarray(motions[1]))
    w = problem.world
    with w.holding(grasp.T_ee_tool):
        M = w.mass_matrix(Q)  # (m, n, n)
        h = w.velocity_torques(Q, vel)  # (m, s, n)
    return np.abs(np.einsum("kij,ksj->ksi", M, acc) + h).max(axis=1)


def edge_torque_ratios(problem: Problem, grasp: Grasp, action: ActionReference, Q: Array,
                       cones: bool) -> Array:
    """The torque ratios (m - 1, n) at the midpoint of each straight joint segment of the
    action path ``Q`` (m, n), with the inertial torques of that segment's motion
    (:func:`inertial_margin` of :func:`~tooluse.model.timing.segment_motions`): the larger
    under the loads of the segment's two waypoints, each applied where the execution applies
    it (:func:`tooluse.sim.loads.part_load`): that waypoint's wrench (its profile factor) at
    the action frame where the midpoint puts it. The static torques along a straight joint
    motion need not be largest at its ends (a fault between two waypoints that both pass was
    measured in ``validate``); the midpoint is one more sample, the farthest from both, not a
    bound. With a reaction (statics) the midpoint takes the waypoint's load as it is."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if len(Q) < 2:
        return np.zeros((0, Q.shape[1]))
    mid = 0.5 * (Q[:-1] + Q[1:])
    margin = inertial_margin(problem, grasp, mid, segment_motions(Q))
    k = np.arange(len(mid))
    if statics(problem):
        return np.maximum(torque_ratios(problem, grasp, action, mid, k, cones, margin),
                          torque_ratios(problem, grasp, action, mid, k + 1, cones, margin))
    w = problem.world
    with w.holding(grasp.T_ee_tool):
        T_action = w.fk(mid) @ action.T_ee_action  # (m - 1, 4, 4)
    lim = np.asarray(w.torque_limits, dtype=float)
    ratios = [problem.torque_ratios(grasp, mid, T_action[:, :3, 3], action.work(T_action, end))
              for end in (k, k + 1)]
    out = np.maximum(*ratios) + margin / lim
    if cones:  # C0's grasp model at either end's reference, as at the waypoints
        ok = _grasp_holds(problem, action, k) & _grasp_holds(problem, action, k + 1)
        out = np.where(ok[:, None], out, np.inf)
    return out


def torque_scales(problem: Problem, grasp: Grasp, action: ActionReference, Q: Array,
                  waypoints: NDArray[np.intp], cones: bool) -> Array:
    """The critical load scale ``s*`` (K,) at configurations ``Q`` (K, n) of ``waypoints``:
    the torques alone (C2) or, with ``cones``, jointly with the grasp."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    wp = np.asarray(waypoints)
    if not statics(problem):
        w = problem.world
        lim = np.asarray(w.torque_limits, dtype=float)
        with w.holding(grasp.T_ee_tool):
            pts = action.actions[wp][:, :3, 3]
            gravity = problem.params.include_arm_gravity
            t0 = np.atleast_2d(w.static_torques(Q, pts, np.zeros((len(wp), 6)), gravity))
            t1 = np.atleast_2d(w.static_torques(Q, pts, action.wrenches[wp], gravity))
        s = closed.torque_scale(t0, t1 - t0, lim)
        if cones:
            s = np.minimum(s, grasp_scales(problem.loaded, action, action.reference)[wp])
        return s
    kin, link, lim, gravity = _arm(problem, grasp)
    sol, _ = torque_solutions(problem.loaded, action, kin, link, Q, wp, lim, gravity, "scale",
                              cones)
    return sol.value


def _grasp_holds(problem: Problem, action: ActionReference, wp: NDArray[np.intp]) -> Array:
    return grasp_scales(problem.loaded, action, action.reference)[wp] >= 1.0


def force_plan(problem: Problem, grasp: Grasp, action: ActionReference, Q: Array
               ) -> dict[str, object]:
    """What a plan's action relies on at each of its configurations ``Q`` (m, n), one per
    waypoint: the distribution of the load at scale 1 that loads the pads least in their
    cones' units with the joints within their limits (``"least"`` of
    :func:`~tooluse.statics.socp.solve`: the controller's feed-forward), and each
    constraint's critical load scale there. A dict as plan.json's ``force_plan``
    (:class:`~tooluse.engine.plan_file.ForcePlan`); wrenches on the tool in the contact axes
    about the contact origin (N, N·m), torques N·m."""
    loaded = problem.loaded
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    m = len(Q)
    wp = np.arange(m)
    g = loaded.robot.gripper
    model = g.friction_model
    kin, link, lim, gravity = _arm(problem, grasp)
    scales = {"C0": grasp_scales(loaded, action, action.reference),
              "C2": torque_scales(problem, grasp, action, Q, wp, cones=False),
              "joint": torque_scales(problem, grasp, action, Q, wp, cones=True)}
    T = kin.fk(Q, link)  # type: ignore[attr-defined]
    ld = loads(loaded, action, T, wp)
    J = kin.jacobian(Q, link, frame="local")  # type: ignore[attr-defined]
    A = np.swapaxes(J, 1, 2)
    tau0 = kin.static_torques(Q, (), arm_gravity=gravity)  # type: ignore[attr-defined]
    cone = model in ("patches", "one_pad", "two_pads")
    hand = hand_of(loaded, action) if cone else Hand("rigid")
    # the pads in their cones and the joints within their limits; where no such distribution
    # exists (a plan made without the checks), the least hand wrench within the limits, and
    # else the least at all: what the plan's configurations would have to hold
    tries = [(hand, Torque(A, tau0, lim)), (Hand("rigid"), Torque(A, tau0, lim)),
             (Hand("rigid"), None)]
    if not statics(problem):  # the hand's wrench is the load's: only its split is sought
        tries = [(hand, None), (Hand("rigid"), None)] if cone else [(Hand("rigid"), None)]
    w_hand = np.full((m, 6), np.nan)
    pad_vars = np.full((m, 12), np.nan)
    react = np.zeros((m, ld.reactions.shape[2]))
    todo = np.ones(m, dtype=bool)
    for h, torque in tries:
        if not todo.any():
            break
        k = np.flatnonzero(todo)
        sol = solve("least", h, ld.fixed[k], ld.work[k], ld.reactions[k], ld.blocks,
                    None if torque is None else Torque(A[k], tau0[k], lim))
        ok = np.isfinite(sol.value)
        w_hand[k[ok]] = sol.hand[ok] @ h.wrench_map().T
        react[k[ok]] = sol.reactions[ok]
        if h.kind == "patches":
            pad_vars[k[ok]] = sol.hand[ok]
        todo[k[ok]] = False
    tau = tau0 + np.einsum("kij,kj->ki", A, w_hand)
    pads = pad_vars.reshape(m, 2, 6) if model == "patches" else None
    reaction = loaded.task.wrench.reaction
    axes: list[str] = []
    if reaction is not None and reaction.bilateral is not None:
        axes = [f"f_{a}" for a in reaction.bilateral.forces] + \
            [f"m_{a}" for a in reaction.bilateral.moments]

    def reactions(r: Array) -> dict[str, object]:
        """The reaction variables as the part's wrenches: the bilateral set's components and
        each contact's force (start axes)."""
        out: dict[str, object] = {"bilateral": r[:len(axes)].tolist(), "contacts": {}}
        col = len(axes)
        for c in reaction.contacts if reaction is not None else ():
            out["contacts"][c.name] = (contact_basis(c.normal) @ r[col:col + 3]).tolist()  # type: ignore[index]
            col += 3
        return out

    rows = []
    for i in range(m):
        ok = bool(np.all(np.isfinite(w_hand[i])))
        held = pads is not None and bool(np.all(np.isfinite(pads[i])))
        rows.append({
            "hand_wrench": w_hand[i].tolist() if ok else None,
            "pads": pads[i].tolist() if held else None,
            "reactions": reactions(react[i]) if ok else None,
            "joint_torques": tau[i].tolist() if ok else None,
            "weight": ld.fixed[i].tolist(), "work": ld.work[i].tolist(),
            "critical_scale": {k: float(v[i]) for k, v in scales.items()}})
    return {"grasp_model": model, "load_model": load_model(loaded),
            "grip_force_n": float(g.grip_force_n), "mu": float(loaded.friction_coefficient()),
            "pad_radius_m": float(g.pad_radius_m),
            "pad_width_m": pad_width(loaded, action.T_ee_tool),
            "torque_limits": lim.tolist(), "bilateral_axes": axes, "waypoints": rows}
