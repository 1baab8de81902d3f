"""Collision-free motions that constraints and path variables share: the space a segment is
checked in, the grasp configuration with its retreat, and free paths between configurations.

:func:`segment_space` is the one definition of "free" for a stretch of a path: the arm's joint
space with the World's clearance (whatever the hand holds), the stretch's allowed contacts,
``clearance_m`` kept, edges certified; planners and the ``collision_free`` check both use it,
so a planned path passes its check by construction.

:func:`grasp_configuration` is the configuration named ``grasp``: a collision-free IK solution
of the grasp G on the tool at rest (hand open, the grasp stage's contacts allowed) whose
straight retreat of ``grasp_approach_m`` along the hand's -z is collision-free without IK
branch jumps. :func:`free_path` plans BiRRT with shortcutting between two configurations.
Both are memoised by the content of what they depend on and seeded by it, so C3 and the
transit to the grasp share one plan, and the re-check finds the same one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.seeds import content_key, content_rng
from tooluse.model.values import Grasp
from tooluse.planners.birrt import PlanResult, birrt
from tooluse.planners.cartesian import MAX_JOINT_STEP, cartesian_path, straight_line
from tooluse.planners.space import Space
from tooluse.world.ik.local import nearest_solution
from tooluse.world.spaces import configuration_space

__all__ = ["GRASP_IK_SOLUTIONS", "GraspConfiguration", "free_path", "grasp_configuration",
           "segment_space"]

Array = NDArray[np.float64]
Pairs = tuple[tuple[str, str], ...]

GRASP_IK_SOLUTIONS = 8
"""IK solutions of the grasp on the resting tool tried for a collision-free one."""


def segment_space(problem: Problem, allowed: Pairs, collision: bool = True) -> Space:
    """The joint space a stretch of a path is planned and checked in: the World's clearance
    with ``allowed`` contacts (and the robot's own allowed pairs, the fingers on a held
    handle), at least ``clearance_m`` everywhere, edges certified (build it inside the
    ``World.holding`` block of the stretch: what the hand holds is part of it).
    ``collision=False`` (no ``collision_free`` listed for the variable) gives a space where
    nothing collides."""
    world = problem.world
    if collision:
        return configuration_space(world, allowed, min_clearance=problem.params.clearance_m)
    return Space(world.lower.copy(), world.upper.copy(), lambda q: False)


@dataclass(frozen=True)
class GraspConfiguration:
    """The configuration named ``grasp`` for a grasp, or why there is none.

    ``q`` (n,) holds the hand at G on the resting tool; ``retreat`` (k, n) runs from ``q`` to
    the pre-grasp ``grasp_approach_m`` back along the hand's -z; ``allowed`` are the contacts
    both were checked with (the grasp stage's)."""

    ok: bool
    reason: str
    q: Array | None
    retreat: Array | None
    allowed: Pairs
    detail: dict[str, Any] = field(default_factory=dict)


def grasp_configuration(problem: Problem, assignment: Assignment) -> GraspConfiguration:
    """The grasp configuration of the assignment's grasp (memoised by the grasp)."""
    G = assignment.grasp
    return assignment.memoised(("grasp_configuration", G.key),
                               lambda: _grasp_configuration(problem, G))


def _grasp_configuration(problem: Problem, G: Grasp) -> GraspConfiguration:
    world, params = problem.world, problem.params
    allowed = problem.graph.the("grasp").allowed
    rng = content_rng("grasp_configuration", G.key)
    with world.resting():
        space = segment_space(problem, allowed)
        T_grasp = world.T_world_tool_rest @ G.T_tool_ee
        result = problem.ik.solve(T_grasp, rng, max_solutions=GRASP_IK_SOLUTIONS)
        space.prefetch(result.solutions)  # every solution's bound in one call
        free = [q for q in result.solutions if not space.collides(q)]
        detail = {"grasp_ik_solutions": len(result.solutions), "collision_free_ik": len(free)}

        def fail(reason: str) -> GraspConfiguration:
            return GraspConfiguration(False, reason, None, None, allowed, detail)

        if not result.ok:
            why = f" ({result.reason})" if result.reason else ""
            return fail(f"no IK solution for the grasp on the resting tool{why}")
        if not free:
            hits = world.contacts(result.solutions[0], allowed)
            what = f", e.g. {hits[0]}" if hits else ""
            return fail(f"all {len(result.solutions)} IK solutions of the grasp on the resting "
                        f"tool collide{what}")
        back = T_grasp[:3, :3] @ np.array([0.0, 0.0, -params.grasp_approach_m])
        nearest = nearest_solution(problem.ik, rng, MAX_JOINT_STEP)
        reasons = []
        for q in free:
            r = cartesian_path(q, straight_line(T_grasp, back), nearest, space, world.fk)
            if r.ok and r.path is not None:
                return GraspConfiguration(True, "", np.array(r.path[0]), np.array(r.path),
                                          allowed, detail)
            reasons.append(r.reason)
    return fail(f"no collision-free retreat of {params.grasp_approach_m:g} m along the hand's "
                f"-z from any of {len(free)} grasp configurations ({reasons[0]})")


def free_path(problem: Problem, assignment: Assignment, q_from: Array, q_to: Array,
              grasp: Grasp | None, allowed: Pairs, collision: bool = True,
              rng: np.random.Generator | None = None) -> PlanResult:
    """BiRRT with shortcutting from ``q_from`` to ``q_to`` (thesis appendix), the tool held at
    ``grasp`` (None: resting, hand open), ``allowed`` contacts, with the task's budgets
    (``birrt_max_iterations``, ``birrt_timeout_s``, ``shortcut_timeout_s``) and step;
    memoised by all of these and seeded by them. With ``rng``, one run drawing from it, not
    memoised (the planner run again, as §6.3 does)."""
    key = ("free", content_key(np.asarray(q_from), np.asarray(q_to)),
           grasp.key if grasp is not None else None, allowed, collision)

    def plan() -> PlanResult:
        params, world = problem.params, problem.world
        with world.holding(grasp.T_ee_tool if grasp is not None else None):
            space = segment_space(problem, allowed, collision)
            return birrt(q_from, space, rng if rng is not None else content_rng(*key),
                         goals=[q_to], step=params.birrt_step_rad,
                         timeout_s=params.birrt_timeout_s,
                         shortcut_s=params.shortcut_timeout_s,
                         goal_sample_probability=params.goal_sample_probability,
                         max_iterations=params.birrt_max_iterations)

    return plan() if rng is not None else assignment.memoised(key, plan)
