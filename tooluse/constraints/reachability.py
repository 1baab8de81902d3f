"""C3, reachability (thesis Table 6.1): the robot can get the hand to G on the resting tool.

Three parts, in order: a collision-free IK solution of the grasp at the tool in its holder
(hand open, tool resting, the grasp stage's allowed contacts); the straight retreat from it
along the hand's -z by ``grasp_approach_m`` (the approach, reversed) is collision-free
without IK branch jumps; BiRRT connects the robot's start configuration to that pre-grasp
within ``birrt_timeout_s``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from tooluse.constraints.verdict import Verdict
from tooluse.engine.samplers import Grasp
from tooluse.engine.stages import stage_contacts
from tooluse.planners.birrt import birrt
from tooluse.planners.cartesian import MAX_JOINT_STEP, cartesian_path, straight_line
from tooluse.spec.resolve import LoadedTask
from tooluse.world.ik import IKSolver
from tooluse.world.ik.base import nearest_solution
from tooluse.world.spaces import configuration_space
from tooluse.world.world import World

__all__ = ["c3_reachable"]

GRASP_IK_SOLUTIONS = 8


def _grasp_contacts(loaded: LoadedTask) -> list[tuple[str, str]]:
    grasp = next((v.name for v in loaded.task.skeleton.variables if v.kind == "grasp"), None)
    try:
        return stage_contacts(loaded, grasp) if grasp else []
    except KeyError:
        return []


def c3_reachable(world: World, loaded: LoadedTask, grasp: Grasp, ik: IKSolver,
                 rng: np.random.Generator) -> tuple[Verdict, dict[str, Any] | None]:
    """C3 for ``grasp``; on success also the motions for the engine to reuse:
    ``q_grasp`` (n,), ``q_pregrasp`` (n,), ``transit_path`` (k, n) from the start configuration
    to the pre-grasp, ``approach_path`` (j, n) from the pre-grasp to the grasp (rad).

    The world is left with the tool resting in its holder and the arm where it was.
    Detail: ``grasp_ik_solutions``, ``collision_free_ik``; ``transit_seconds`` and
    ``transit_nodes`` when BiRRT ran.
    """
    t0 = time.perf_counter()
    params = loaded.task.planner
    allowed = _grasp_contacts(loaded)
    q_before = world.q.copy()
    held = world.T_ee_tool
    world.place_tool(world.T_world_tool_rest)
    detail: dict[str, Any] = {}

    def verdict(ok: bool, reason: str) -> Verdict:
        return Verdict("C3", ok, reason, detail, time.perf_counter() - t0)

    try:
        T_grasp = world.T_world_tool_rest @ grasp.T_tool_ee
        result = ik.solve(T_grasp, rng, max_solutions=GRASP_IK_SOLUTIONS)
        free = [q for q in result.solutions if not world.in_collision(q, allowed)]
        detail.update(grasp_ik_solutions=len(result.solutions), collision_free_ik=len(free))
        if not result.ok:
            why = f" ({result.reason})" if result.reason else ""
            return verdict(False, f"no IK solution for the grasp on the resting tool{why}"), None
        if not free:
            hits = world.contacts(result.solutions[0], allowed)
            what = f", e.g. {hits[0]}" if hits else ""
            return verdict(False, f"all {len(result.solutions)} IK solutions of the grasp on the "
                           f"resting tool collide{what}"), None
        space = configuration_space(world, allowed, resolution=params.collision_resolution_rad)
        back = T_grasp[:3, :3] @ np.array([0.0, 0.0, -params.grasp_approach_m])
        nearest = nearest_solution(ik, rng, MAX_JOINT_STEP)

        retreat = None
        reasons = []
        for q in free:
            r = cartesian_path(q, straight_line(T_grasp, back), nearest, space)
            if r.ok:
                retreat = r
                break
            reasons.append(r.reason)
        if retreat is None or retreat.path is None:
            return verdict(False, f"no collision-free retreat of {params.grasp_approach_m:g} m "
                           f"along the hand's -z from any of {len(free)} grasp configurations "
                           f"({reasons[0]})"), None
        q_grasp, q_pre = retreat.path[0], retreat.path[-1]
        q0 = np.asarray(loaded.robot.start_configuration, dtype=float)
        plan = birrt(q0, space, rng, goals=[q_pre], step=params.birrt_step_rad,
                     timeout_s=params.birrt_timeout_s, shortcut_s=params.shortcut_timeout_s,
                     goal_sample_probability=params.goal_sample_probability)
        detail.update(transit_seconds=float(plan.plan_seconds), transit_nodes=int(plan.nodes))
        if not plan.ok or plan.path is None:
            return verdict(False, f"no transit path from the start configuration to the "
                           f"pre-grasp within {params.birrt_timeout_s:g} s ({plan.reason})"), None
        motions = {"q_grasp": np.array(q_grasp), "q_pregrasp": np.array(q_pre),
                   "transit_path": np.array(plan.path),
                   "approach_path": np.array(retreat.path[::-1])}
        return verdict(True, ""), motions
    finally:
        world.place_tool(world.T_world_tool_rest)
        world.set_configuration(q_before)
        if held is not None:
            world.attach_tool(held)
