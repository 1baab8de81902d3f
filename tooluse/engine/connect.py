"""Planning the skeleton's path variables (xi_g, xi_m, xi_p) between named configurations.

A path between two named configurations is: a straight task-space segment leaving the first
(out of the grasp along the hand's -z when the hand is empty, up out of the holder with the
tool held, back off the part along the action frame's z), a BiRRT path through free space, and
the straight segment entering the second. Named configurations: ``start`` (the robot spec's),
``grasp`` (hand at G on the tool in its holder), ``action_start`` and ``action_end`` (the ends of
xi_a).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.engine.problem import Node, Problem
from tooluse.planners.birrt import birrt, shortcut
from tooluse.planners.cartesian import MAX_JOINT_STEP, cartesian_path, straight_line
from tooluse.planners.space import Space
from tooluse.world.ik.base import nearest_solution
from tooluse.world.spaces import configuration_space

__all__ = ["PathResult", "configuration", "plan_path", "segment"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PathResult:
    """A planned path variable, or why it failed; ``seconds`` of planning.

    ``free`` is the part between the straight segments (k, n), from the end of the segment
    leaving the start to the end of the segment entering the goal; ``reused`` tells whether
    it came from a hint rather than BiRRT."""

    ok: bool
    reason: str
    path: Array | None
    seconds: float
    free: Array | None = None
    reused: bool = False


def configuration(values: dict[str, Any], name: str) -> Array:
    """The joint configuration called ``name`` in the current assignment."""
    if name == "start":
        return values["q_start"]
    if name == "grasp":
        return values["q_grasp"]
    if name == "action_start":
        return values["xi_a"][0]
    if name == "action_end":
        return values["xi_a"][-1]
    raise KeyError(name)


def segment(problem: Problem, node: Node, name: str, q: Array, held: bool,
             values: dict[str, Any], rng: np.random.Generator) -> tuple[Array | None, str]:
    """The straight motion leaving configuration ``name`` at ``q``: (k, n) from q, or None."""
    world, loaded = problem.world, problem.loaded
    params = loaded.task.planner
    T_ee = world.fk(q)
    if name == "start":
        return q[None], ""
    if name == "grasp" and not held:
        offset = T_ee[:3, :3] @ np.array([0.0, 0.0, -params.grasp_approach_m])
        allowed: tuple[tuple[str, str], ...] = ()
    elif name == "grasp":
        offset = np.array([0.0, 0.0, loaded.scene.tool_rest.lift_m])
        allowed = (("tool", loaded.scene.tool_rest.fixture),)
    else:  # off the part along the action frame's z
        T_action = values["action"].actions[0 if name == "action_start" else -1]
        offset = T_action[:3, :3] @ np.array([0.0, 0.0, params.tool_approach_m])
        allowed = node.allowed
    space = configuration_space(world, allowed, resolution=params.collision_resolution_rad)
    nearest = nearest_solution(problem.ik, rng, MAX_JOINT_STEP)
    r = cartesian_path(q, straight_line(T_ee, offset), nearest, space)
    return (r.path, "") if r.ok else (None, f"straight motion out of {name}: {r.reason}")


def _via_hint(a: Array, b: Array, hint: Array, space: Space) -> Array | None:
    """``a``, then the configurations of ``hint`` (k, n), then ``b``, when every edge of that
    chain is free (hint's own edges included: its stage may allow other contacts); else
    None."""
    chain = np.vstack([a[None], hint, b[None]])
    keep = [chain[0]]
    for q in chain[1:]:
        if float(np.max(np.abs(q - keep[-1]))) > 1e-12:
            keep.append(q)
    if any(not space.edge_free(x, y) for x, y in itertools.pairwise(keep)):
        return None
    return np.asarray(keep)


def plan_path(problem: Problem, node: Node, values: dict[str, Any],
              rng: np.random.Generator, hint: Array | None = None) -> PathResult:
    """Plan ``node`` (a transit or transfer variable) for the current assignment ``values``.

    ``hint`` (k, n) is a free-space path to try before BiRRT, e.g. an earlier path of the
    plan reversed: when the straight connection of the two segments collides and the chain
    (end of the leaving segment, hint, end of the entering segment) is free, the chain is the
    free part, shortened like a BiRRT path (Algorithm 3)."""
    t0 = time.perf_counter()
    world, loaded = problem.world, problem.loaded
    params = loaded.task.planner
    held = node.kind == "transfer"
    q_a, q_b = configuration(values, node.start), configuration(values, node.end)
    world.place_tool(world.T_world_tool_rest)
    world.set_configuration(q_a)
    if held:
        world.attach_tool(values["G"].T_ee_tool)
    try:
        out, why = segment(problem, node, node.start, q_a, held, values, rng)
        into, why_b = segment(problem, node, node.end, q_b, held, values, rng)
        if out is None or into is None:
            return PathResult(False, why or why_b, None, time.perf_counter() - t0)
        space = configuration_space(world, node.allowed, resolution=params.collision_resolution_rad)
        if hint is not None and not space.edge_free(out[-1], into[-1]):  # BiRRT's first try
            free = _via_hint(out[-1], into[-1], hint, space)
            if free is not None:
                free = shortcut(free, space, rng, params.shortcut_timeout_s)
                path = np.vstack([out, free[1:], into[::-1][1:]])
                return PathResult(True, "", path, time.perf_counter() - t0, free=free,
                                  reused=True)
        r = birrt(out[-1], space, rng, goals=[into[-1]], step=params.birrt_step_rad,
                  timeout_s=params.birrt_timeout_s, shortcut_s=params.shortcut_timeout_s,
                  goal_sample_probability=params.goal_sample_probability)
        if not r.ok:
            return PathResult(False, f"BiRRT: {r.reason}", None, time.perf_counter() - t0)
        path = np.vstack([out, r.path[1:], into[::-1][1:]])
        return PathResult(True, "", path, time.perf_counter() - t0, free=r.path)
    finally:
        world.place_tool(world.T_world_tool_rest)
