"""Drawing the path variables (transit, transfer) between named configurations.

A path from configuration ``a`` to ``b`` is three segments: the straight motion leaving ``a``,
a free path (BiRRT with shortcutting, or a hint: an earlier path reversed), and the straight
motion entering ``b`` (the one leaving ``b``, reversed). Named configurations: ``start`` (the
robot spec's; no straight motion), ``grasp`` (the hand at G on the resting tool: the
:func:`~tooluse.constraints.motion.grasp_configuration`), ``action_start`` and ``action_end``
(the ends of the action path). The straight motions:

- hand empty, at ``grasp``: the retreat along the hand's -z by ``grasp_approach_m`` (checked
  with the grasp stage's contacts allowed);
- tool held, at ``grasp``: the lift out of the holder by ``tool_rest.lift_m`` along world z
  (the tool may touch its holder);
- at ``action_start``/``action_end``: off the part along the action frame's z by
  ``tool_approach_m`` (the path's stage contacts allowed).

The free segment allows no contact: a stage's contacts hold on the straight motions onto and
off the part (and on the action), the tool's holder on the lift and the lowering, the grasp
stage's contacts on the retreat from and the approach to the grasp. Collisions are checked
only when the skeleton lists ``collision_free`` for the path; every segment is then planned
in the space the ``collision_free`` check checks it in
(:func:`~tooluse.constraints.motion.segment_space`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tooluse.constraints.motion import free_path, grasp_configuration, segment_space
from tooluse.engine.action import ACTION_LABEL, Drawn
from tooluse.model.assignment import Assignment
from tooluse.model.graph import VariableNode
from tooluse.model.problem import Problem
from tooluse.model.seeds import content_key, content_rng
from tooluse.model.values import JointPath
from tooluse.planners.birrt import shorten
from tooluse.planners.cartesian import MAX_JOINT_STEP, cartesian_path, straight_line
from tooluse.planners.space import Space
from tooluse.world.ik.local import nearest_solution

__all__ = ["FREE_LABEL", "Leg", "configuration", "expected_segments", "leg", "leg_contacts",
           "plan_path"]

Array = NDArray[np.float64]
Pairs = tuple[tuple[str, str], ...]
FREE_LABEL = "free space"
"""The label of a path's free segment."""
Leg = tuple[Array, bool, Pairs, str, str]
"""A straight motion out of a configuration: (q (k, n) from it, held, allowed, what it does
leaving, what it does entering (walked backwards))."""


def configuration(problem: Problem, assignment: Assignment, name: str) -> tuple[Array | None,
                                                                               str]:
    """The joint configuration called ``name`` in ``assignment``, or None and why not."""
    if name == "start":
        return np.asarray(problem.loaded.robot.start_configuration, dtype=float), ""
    if name == "grasp":
        gc = grasp_configuration(problem, assignment)
        return (gc.q, "") if gc.ok else (None, f"no grasp configuration: {gc.reason}")
    if name in ("action_start", "action_end"):
        path = assignment.action
        return (path.first if name == "action_start" else path.last), ""
    raise KeyError(name)


def leg_contacts(problem: Problem, node: VariableNode, name: str,
                 held: bool) -> tuple[Pairs, str, str] | None:
    """What the spec allows on the straight motion at configuration ``name`` of path
    ``node`` and what it does: ``(allowed contacts, label leaving, label entering)``; None at
    ``start`` (no straight motion). The one statement of these rules: the planner builds its
    segments from it and the re-check compares a plan's segments with it."""
    if name == "start":
        return None
    if name == "grasp" and not held:
        return problem.graph.the("grasp").allowed, "retreat from the grasp", "approach the grasp"
    if name == "grasp":
        return ((("tool", problem.loaded.scene.tool_rest.fixture),), "lift out of the holder",
                "lower into the holder")
    at = name.removeprefix("action_")
    return (node.allowed, f"off the part at the {at} of the action",
            f"onto the part at the {at} of the action")


def expected_segments(problem: Problem, node: VariableNode
                      ) -> list[tuple[str, bool, Pairs, str]]:
    """``(kind, held, allowed contacts, label)`` of each segment of path ``node``, in order,
    as the spec makes them (the action: one segment)."""
    if node.kind == "action":
        return [("action", True, node.allowed, ACTION_LABEL)]
    held = node.kind == "transfer"
    assert node.start is not None and node.end is not None
    out: list[tuple[str, bool, Pairs, str]] = []
    first = leg_contacts(problem, node, node.start, held)
    if first is not None:
        out.append(("straight", held, first[0], first[1]))
    out.append(("free", held, (), FREE_LABEL))
    last = leg_contacts(problem, node, node.end, held)
    if last is not None:
        out.append(("straight", held, last[0], last[2]))
    return out


def leg(problem: Problem, assignment: Assignment, node: VariableNode, name: str, q: Array,
        held: bool) -> tuple[Leg | None, str]:
    """The straight motion leaving configuration ``name`` at ``q`` for path ``node``, or None
    and why not (memoised by what it depends on)."""
    rules = leg_contacts(problem, node, name, held)
    if rules is None:
        return (q[None], held, (), "start", "start"), ""
    allowed, *labels = rules
    if name == "grasp" and not held:
        gc = grasp_configuration(problem, assignment)
        if not gc.ok or gc.retreat is None:
            return None, f"no grasp configuration: {gc.reason}"
        return (gc.retreat, False, allowed, *labels), ""
    collision = "collision_free" in node.constraints
    loaded, params, world = problem.loaded, problem.params, problem.world
    if name == "grasp":
        offset = np.array([0.0, 0.0, loaded.scene.tool_rest.lift_m])
    else:
        T_ee = world.fk(q)
        T_act = T_ee @ assignment.grasp.T_ee_tool @ loaded.tool.action_frames[
            loaded.task.tool_start.action_frame].pose.matrix()
        offset = T_act[:3, :3] @ np.array([0.0, 0.0, params.tool_approach_m])
    key = ("leg", name, content_key(q), assignment.grasp.key, allowed, collision)

    def plan() -> tuple[Leg | None, str]:
        with world.holding(assignment.grasp.T_ee_tool):
            space = segment_space(problem, allowed, collision)
            nearest = nearest_solution(problem.ik, content_rng(*key), MAX_JOINT_STEP)
            r = cartesian_path(q, straight_line(world.fk(q), offset), nearest, space, world.fk)
        if not r.ok or r.path is None:
            return None, f"{labels[0]}: {r.reason}"
        return (r.path, True, allowed, labels[0], labels[1]), ""

    return assignment.memoised(key, plan)


def _via_hint(a: Array, b: Array, hint: Array, space: Space) -> Array | None:
    """``a``, then the configurations of ``hint`` (k, n), then ``b``, when every edge of that
    chain passes the fast checks (hint's own edges included); else None. The caller
    certifies what it keeps."""
    chain = np.vstack([a[None], hint, b[None]])
    keep = [chain[0]]
    for q in chain[1:]:
        if float(np.max(np.abs(q - keep[-1]))) > 1e-12:
            keep.append(q)
    K = np.asarray(keep)
    if space.free_prefix_fast(K[:-1], K[1:]) < len(K) - 1:  # the chain's edges at once
        return None
    return K


def plan_path(problem: Problem, assignment: Assignment, variable: str,
              hint: Array | None = None, rng: np.random.Generator | None = None) -> Drawn:
    """Plan the path ``variable`` (a transit or transfer) for ``assignment``.

    ``hint`` (k, n) is a free path to try before BiRRT, e.g. an earlier path of the plan
    reversed: when the straight connection of the two straight motions collides and the chain
    (end of the leaving motion, hint, end of the entering motion) is free, the chain is the
    free part, shortened like a BiRRT path (Algorithm 3). ``rng``: BiRRT runs afresh drawing
    from it (not memoised; a benchmark's repeated runs), the hint not tried."""
    node = problem.graph[variable]
    held = node.kind == "transfer"
    ends = []
    for name in (node.start, node.end):
        assert name is not None
        q, why = configuration(problem, assignment, name)
        if q is None:
            return Drawn(None, why)
        one, why = leg(problem, assignment, node, name, q, held)
        if one is None:
            return Drawn(None, why)
        ends.append(one)
    (out, _, out_allowed, out_label, _), (into, _, in_allowed, _, in_label) = ends
    grasp = assignment.grasp if held else None
    collision = "collision_free" in node.constraints
    free, reused = None, False
    if hint is not None and rng is None:
        with problem.world.holding(grasp.T_ee_tool if grasp is not None else None):
            space = segment_space(problem, (), collision)
            if not space.edge_free_fast(out[-1], into[-1]):  # else BiRRT's straight line
                chain = _via_hint(out[-1], into[-1], hint, space)
                if chain is not None:
                    rng = content_rng("hint", chain)
                    free, _ = shorten(chain, space, rng, problem.params.shortcut_timeout_s)
                    reused = free is not None
    if free is None:
        r = free_path(problem, assignment, out[-1], into[-1], grasp, (), collision, rng=rng)
        if not r.ok or r.path is None:
            return Drawn(None, f"BiRRT: {r.reason}")
        free = r.path
    path = JointPath.join([(out, "straight", held, out_allowed, out_label),
                           (free, "free", held, (), FREE_LABEL),
                           (into[::-1], "straight", held, in_allowed, in_label)],
                          start=node.start, end=node.end)
    return Drawn(path, "", reused=reused)
