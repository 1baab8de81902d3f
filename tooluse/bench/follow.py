"""``tooluse bench follow``: force-aware path following on the built-in tasks.

For each task, a grasp G and tool start pose T are drawn from the task's seed until every
waypoint of the end-effector path xi_T(T) G has a collision-free IK solution with the tool held;
then the layered-graph planner runs ``runs`` times (each with its own seed) with the torque
filter at the task's default wrench level and the act stage's allowed contacts.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tooluse.constraints.wrench import motor_torques, task_wrench_world
from tooluse.engine.samplers import sample_grasp, sample_tool_start
from tooluse.engine.stages import stage_contacts
from tooluse.errors import ToolUseError
from tooluse.geometry.se3 import invert
from tooluse.planners.layered import FollowResult, follow_path
from tooluse.spec.resolve import LoadedTask, load_task
from tooluse.world.ik import make_ik_solver
from tooluse.world.world import World

__all__ = ["ActionProblem", "action_problem", "follow_action", "run_follow_bench"]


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


def follow_action(world: World, problem: ActionProblem, rng: np.random.Generator,
                  include_gravity: bool = True) -> FollowResult:
    """Run the layered-graph planner on ``problem`` with the torque and collision filters."""
    loaded = problem.loaded
    params = loaded.task.planner
    act = next(v.name for v in loaded.task.skeleton.variables if v.kind == "action")
    allowed = stage_contacts(loaded, act)
    ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    limits = world.torque_limits
    world.attach_tool(problem.T_ee_tool)

    def ik_fn(T: np.ndarray, r: np.random.Generator, seed: np.ndarray | None,
              k: int) -> np.ndarray:
        return ik.solve(T, r, seed=seed, max_solutions=k).solutions

    def valid_fn(q: np.ndarray, i: int) -> str:
        tau = motor_torques(world, q, problem.actions[i][:3, 3], problem.wrenches[i],
                            include_gravity and params.include_arm_gravity)
        if np.any(np.abs(tau) > limits):
            return "torque"
        return "collision" if world.in_collision(q, allowed) else ""

    def edge_fn(qa: np.ndarray, qb: np.ndarray, i: int) -> str:
        steps = max(1, int(np.ceil(np.max(np.abs(qb - qa)) / params.collision_resolution_rad)))
        for s in range(1, steps):
            if world.in_collision(qa + (qb - qa) * s / steps, allowed):
                return "collision"
        return ""

    return follow_path(problem.reference, ik_fn=ik_fn, fk_fn=world.fk, valid_fn=valid_fn,
                       edge_fn=edge_fn, rng=rng, k=params.ik_solutions_per_layer,
                       tolerance_m=params.frechet_tolerance_m, max_joint_step=0.5)


def action_problem(loaded: LoadedTask, world: World, rng: np.random.Generator,
                   attempts: int = 300) -> ActionProblem:
    """A (G, T) whose every waypoint has a collision-free, torque-feasible IK solution."""
    ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    act = next(v.name for v in loaded.task.skeleton.variables if v.kind == "action")
    allowed = stage_contacts(loaded, act)
    for _ in range(attempts):
        grasp = sample_grasp(loaded, rng)
        problem = ActionProblem(loaded, grasp.T_ee_tool, sample_tool_start(loaded, rng))
        world.attach_tool(problem.T_ee_tool)
        ok = True
        for T, T_action, w in zip(problem.reference, problem.actions, problem.wrenches,
                                  strict=True):
            sols = ik.solve(T, rng, max_solutions=8).solutions
            if not any(np.all(np.abs(motor_torques(world, q, T_action[:3, 3], w))
                              <= world.torque_limits) and not world.in_collision(q, allowed)
                       for q in sols):
                ok = False
                break
        world.place_tool(world.T_world_tool_rest)
        if ok:
            return problem
    raise ToolUseError(f"{loaded.task.name}: no (G, T) with feasible IK along the tool path in "
                       f"{attempts} samples")


def run_follow_bench(tasks: Sequence[Path], runs: int, seed: int,
                     progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Path following ``runs`` times per task on one feasible (G, T) each."""
    rows = []
    for t_index, task_file in enumerate(tasks):
        loaded = load_task(task_file)
        with World(loaded) as world:
            problem = action_problem(loaded, world, np.random.default_rng([seed, t_index]))
            results = []
            for r in range(runs):
                t0 = time.perf_counter()
                res = follow_action(world, problem, np.random.default_rng([seed, t_index, r]))
                results.append((res, time.perf_counter() - t0))
                if progress:
                    progress(loaded.task.name)
            world.place_tool(world.T_world_tool_rest)
        ok = [(res, dt) for res, dt in results if res.ok]
        kept = np.array([[lay.kept for lay in res.layers] for res, _ in results], dtype=float)
        rows.append({
            "name": loaded.task.name, "planner": "layered", "runs": runs,
            "success_rate": len(ok) / runs,
            "median_seconds": float(np.median([dt for _, dt in results])),
            "median_frechet_m": float(np.median([res.frechet_m for res, _ in ok]))
            if ok else float("nan"),
            "max_frechet_m": float(max(res.frechet_m for res, _ in ok)) if ok else float("nan"),
            "tolerance_m": loaded.task.planner.frechet_tolerance_m,
            "wrench_level": problem.level, "waypoints": len(problem.reference),
            "mean_kept_per_layer": kept.mean(axis=0).round(2).tolist(),
            "failures": sorted({res.reason for res, _ in results if not res.ok}),
        })
    return {"runs": runs, "seed": seed, "problems": rows}
