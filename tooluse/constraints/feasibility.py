"""C1 kinematic feasibility (thesis §4.2) and C2 force feasibility (§4.3) of a grasp G and a
tool start pose T, checked waypoint by waypoint on the end-effector path xi_a = xi_T(T) G.

Both are the thesis's heuristics: every waypoint of ``problem.reference`` (world poses of the
end-effector frame, 4x4) needs an IK solution within the joint limits (C1), one whose motor
torques ``tau = g(q) - J_p^T w`` stay within the torque limits (C2). Collisions are not
checked here and continuity is left to the path-following planner (§4.4).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from tooluse.constraints.action import ActionProblem
from tooluse.constraints.verdict import Verdict, with_detail
from tooluse.constraints.wrench import motor_torques
from tooluse.engine.samplers import Grasp, sample_tool_start
from tooluse.spec.resolve import LoadedTask
from tooluse.world.ik import IKSolver
from tooluse.world.world import World

__all__ = ["c1_kinematic", "c2_force", "for_any_tool_pose", "no_ik_verdict", "torque_verdict",
           "worst_joint_ratios"]

C2_IK_SOLUTIONS = 8


def no_ik_verdict(constraint: str, i: int, m: int, reason: str, t0: float) -> Verdict:
    """The failing verdict of C1 or C2 when waypoint ``i`` of ``m`` has no IK solution."""
    why = f" ({reason})" if reason else ""
    return Verdict(constraint, False, f"no IK solution at waypoint {i} of {m}{why}",
                   {"waypoints": m, "failing_waypoint": i}, time.perf_counter() - t0)


def torque_verdict(world: World, i: int, m: int, solutions: int, joint: int, ratio: float,
                   t0: float) -> Verdict:
    """The failing C2 verdict when the best of ``solutions`` IK solutions at waypoint ``i``
    loads ``joint`` (index in the arm's joint order) to ``ratio`` times its limit."""
    name = world.loaded.robot.arm_joints[joint]
    limit = float(np.asarray(world.torque_limits, dtype=float)[joint])
    return Verdict(
        "C2", False,
        f"torque limit exceeded at waypoint {i} of {m}: the best of {solutions} IK solutions "
        f"loads joint {joint + 1} ({name}) to {ratio:.2f} x its limit {limit:g} N·m",
        {"waypoints": m, "failing_waypoint": i, "torque_ratio": ratio, "joint": joint},
        time.perf_counter() - t0)


def worst_joint_ratios(world: World, Q: np.ndarray, point_world: np.ndarray,
                       wrench_world: np.ndarray, include_gravity: bool
                       ) -> tuple[np.ndarray, np.ndarray]:
    """For configurations ``Q`` (k, n): each one's worst ``|tau_i| / tau_lim_i`` (k,) and that
    joint (k,), under ``wrench_world`` (6,) at ``point_world`` (3,) (world frame) and, with
    ``include_gravity``, gravity on the arm and the held tool."""
    Q = np.asarray(Q, dtype=float).reshape(-1, world.lower.size)
    if not len(Q):
        return np.zeros(0), np.zeros(0, dtype=np.intp)
    tau = motor_torques(world, Q, point_world, wrench_world, include_gravity=include_gravity)
    ratios = np.abs(np.atleast_2d(tau)) / np.asarray(world.torque_limits, dtype=float)
    joint = np.argmax(ratios, axis=1)
    return ratios[np.arange(len(Q)), joint], joint


def c1_kinematic(world: World, problem: ActionProblem, ik: IKSolver,
                 rng: np.random.Generator) -> Verdict:
    """C1: every waypoint of ``problem.reference`` has an IK solution within the joint limits.

    Detail: ``waypoints``; on failure ``failing_waypoint`` (index).
    """
    t0 = time.perf_counter()
    m = len(problem.reference)
    seed = None
    for i, T in enumerate(problem.reference):
        result = ik.solve(T, rng, seed=seed, max_solutions=1)
        if not result.ok:
            return no_ik_verdict("C1", i, m, result.reason, t0)
        seed = result.solutions[0]
    return Verdict("C1", True, "", {"waypoints": m}, time.perf_counter() - t0)


def c2_force(world: World, problem: ActionProblem, ik: IKSolver, rng: np.random.Generator,
             include_gravity: bool = True) -> Verdict:
    """C2: every waypoint has an IK solution whose motor torques are within the limits.

    The torques hold the waypoint's task wrench (world axes, at the action frame origin) and,
    when ``include_gravity`` and the task's ``include_arm_gravity`` both hold, gravity on the
    arm and on the tool, attached at ``problem.T_ee_tool`` during the check (afterwards the tool
    is back where it was: re-attached if it was held, else resting in its holder). Up to
    :data:`C2_IK_SOLUTIONS` IK solutions are tried per waypoint; the score of one is its worst
    joint ratio ``max_i |tau_i| / tau_lim_i`` and it passes when that is <= 1.

    Detail: ``waypoints``, ``max_torque_ratio`` (over waypoints, of the best solution's ratio,
    when passing); on failure ``failing_waypoint``, ``torque_ratio`` (the smallest worst-joint
    ratio found there, absent when no IK solution exists) and ``joint`` (its worst joint, index
    in the arm's joint order).
    """
    t0 = time.perf_counter()
    gravity = include_gravity and problem.loaded.task.planner.include_arm_gravity
    m = len(problem.reference)
    held = world.T_ee_tool
    world.attach_tool(problem.T_ee_tool)
    try:
        worst_ok = 0.0
        for i, (T, T_act, w) in enumerate(zip(problem.reference, problem.actions,
                                              problem.wrenches, strict=True)):
            result = ik.solve(T, rng, max_solutions=C2_IK_SOLUTIONS)
            if not result.ok:
                return no_ik_verdict("C2", i, m, result.reason, t0)
            ratio, joint = worst_joint_ratios(world, result.solutions, T_act[:3, 3], w, gravity)
            k = int(np.argmin(ratio))
            best_ratio, best_joint = float(ratio[k]), int(joint[k])
            if best_ratio > 1.0:
                return torque_verdict(world, i, m, len(result.solutions), best_joint,
                                      best_ratio, t0)
            worst_ok = max(worst_ok, best_ratio)
        return Verdict("C2", True, "", {"waypoints": m, "max_torque_ratio": worst_ok},
                       time.perf_counter() - t0)
    finally:
        if held is not None:
            world.attach_tool(held)
        else:
            world.place_tool(world.T_world_tool_rest)


def for_any_tool_pose(check: Callable[[ActionProblem], Verdict], loaded: LoadedTask,
                      grasp: Grasp, rng: np.random.Generator,
                      n_tool_poses: int) -> tuple[Verdict, ActionProblem | None]:
    """Thesis §6.1: C1/C2 hold for G when they hold for any of up to ``n_tool_poses`` sampled
    tool start poses T. ``check(problem)`` evaluates one (G, T), e.g.
    ``lambda p: c2_force(world, p, ik, rng)``.

    Returns the first passing verdict and its problem, else the last failing verdict and None;
    the verdict's detail gets ``tool_pose_samples`` (how many T were tried) and its
    ``seconds`` the time over all of them.
    """
    if n_tool_poses < 1:
        raise ValueError(f"n_tool_poses: expected >= 1, got {n_tool_poses}")
    t0 = time.perf_counter()
    verdict: Verdict | None = None
    for n in range(1, n_tool_poses + 1):
        problem = ActionProblem(loaded, grasp.T_ee_tool, sample_tool_start(loaded, rng))
        verdict = check(problem)
        if verdict.ok:
            return with_detail(verdict, time.perf_counter() - t0, tool_pose_samples=n), problem
    assert verdict is not None
    return with_detail(verdict, time.perf_counter() - t0, tool_pose_samples=n_tool_poses), None
