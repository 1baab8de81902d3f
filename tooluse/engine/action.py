"""Planning xi_a: force-aware path following of the tool path with the torque and collision
filters, and finding a (G, T) whose every waypoint is feasible."""

from __future__ import annotations

import numpy as np

from tooluse.constraints.action import ActionProblem
from tooluse.constraints.table import WaypointTable
from tooluse.constraints.wrench import motor_torques
from tooluse.engine.samplers import sample_grasp, sample_tool_start
from tooluse.engine.stages import stage_contacts
from tooluse.errors import ToolUseError
from tooluse.planners.layered import FollowResult, follow_path
from tooluse.spec.resolve import LoadedTask
from tooluse.world.ik import IKSolver, make_ik_solver
from tooluse.world.spaces import configuration_space
from tooluse.world.world import World

__all__ = ["action_problem", "follow_action"]


def follow_action(world: World, problem: ActionProblem, rng: np.random.Generator,
                  include_gravity: bool = True, table: WaypointTable | None = None,
                  ik: IKSolver | None = None) -> FollowResult:
    """Run the layered-graph planner on ``problem`` with the torque and collision filters.

    With a ``table`` of the same (G, T) (built with the action stage's allowed contacts), each
    layer's unseeded IK solutions are the table's torque-feasible, collision-free ones, already
    known to pass the filters, instead of a new IK call. ``ik`` defaults to a new ``fast``
    solver for the world's end effector (an engine passes its problem's)."""
    loaded = problem.loaded
    params = loaded.task.planner
    act = next(v.name for v in loaded.task.skeleton.variables if v.kind == "action")
    allowed = stage_contacts(loaded, act)
    ik = ik or make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    limits = world.torque_limits
    world.attach_tool(problem.T_ee_tool)
    layer_of = {T.tobytes(): i for i, T in enumerate(problem.reference)}
    known: set[tuple[int, bytes]] = set()

    def ik_fn(T: np.ndarray, r: np.random.Generator, seed: np.ndarray | None,
              k: int) -> np.ndarray:
        if table is not None and seed is None:
            i = layer_of[np.asarray(T).tobytes()]
            Q = table.free_solutions(i)[:k]
            known.update((i, q.tobytes()) for q in Q)
            return Q
        return ik.solve(T, r, seed=seed, max_solutions=k).solutions

    def valid_fn(q: np.ndarray, i: int) -> str:
        if (i, q.tobytes()) in known:
            return ""
        tau = motor_torques(world, q, problem.actions[i][:3, 3], problem.wrenches[i],
                            include_gravity and params.include_arm_gravity)
        if np.any(np.abs(tau) > limits):
            return "torque"
        return "collision" if world.in_collision(q, allowed) else ""

    space = configuration_space(world, allowed, resolution=params.collision_resolution_rad)

    def edge_fn(qa: np.ndarray, qb: np.ndarray, i: int) -> str:
        # the end configurations passed valid_fn already: check the interior
        return "" if space.edge_free(qa, qb, check_end=False) else "collision"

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
