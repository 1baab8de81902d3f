"""Drawing the action variable: force-aware path following of the tool path (thesis §4.4).

The layered-graph planner (:func:`~tooluse.planners.layered.follow_path`) runs on the
action-frame poses of the assignment's (G, T) (the tool path is a path of the action frame:
its forward kinematics is ``fk(q) @ T_ee_action``, its IK solves for the hand pose), each edge
evaluated at joint steps of at most ``ACTION_SAMPLE_STEP_RAD``, with the filters of the
constraints the skeleton lists for the action: ``torque`` and ``stable`` keep only
configurations within the torque limits and the limit surface, ``collision_free`` only
collision-free configurations and edges. A constraint that is not listed shapes nothing. The
tool is held at G throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tooluse.constraints.base import Constraint, EdgeFilter, VertexFilter
from tooluse.constraints.table import WaypointTable
from tooluse.model.action import action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.values import JointPath, Segment
from tooluse.planners.layered import FollowResult, follow_path

__all__ = ["ACTION_INTERPOLATION_STEPS", "ACTION_LABEL", "ACTION_SAMPLE_STEP_RAD",
           "ActionFilters", "Drawn", "action_filters", "blocked_waypoint", "follow_action"]

ACTION_SAMPLE_STEP_RAD = 0.005
"""Largest joint change (rad, max-norm) between the samples at which the action path's
deviation from the tool path is measured, by the planner and by the re-check: the spacing at
which issue 10's independent referee interpolates paths. Between two samples the action frame
moves by at most ``sum_j 0.005 r_j`` (``r_j`` its distance from joint j's axis)."""

ACTION_LABEL = "follow the tool path"
"""The label of the action's segment."""

ACTION_INTERPOLATION_STEPS = 8
"""Coarse samples per edge of the action path (end points included) at which the layered
graph's candidate edges are first costed; the chosen path's edges are refined to
``ACTION_SAMPLE_STEP_RAD``."""

MAX_JOINT_STEP_RAD = 0.5
"""Largest joint change between consecutive waypoints of the action path (rad, max-norm):
the tool path's waypoints are a few degrees apart, so more is a jump between IK branches."""


@dataclass(frozen=True)
class Drawn:
    """A drawn value, or why there is none."""

    value: JointPath | None
    reason: str
    blocked: bool = False  # the necessary condition failed before the planner ran
    reused: bool = False  # a path along a hint instead of BiRRT

    @property
    def ok(self) -> bool:
        return self.value is not None


@dataclass(frozen=True)
class ActionFilters:
    """The vertex filters (by constraint name) and edge filters of the listed constraints."""

    vertex: dict[str, VertexFilter]
    edge: tuple[EdgeFilter, ...]


def action_filters(problem: Problem, constraints: dict[str, Constraint],
                   assignment: Assignment, variable: str) -> ActionFilters:
    """The filters the constraints listed for ``variable`` give its planner."""
    vertex: dict[str, VertexFilter] = {}
    edge: list[EdgeFilter] = []
    for name in problem.graph[variable].constraints:
        c = constraints[name]
        if hasattr(c, "vertex_filter"):
            vertex[name] = c.vertex_filter(problem, assignment, variable)
        if hasattr(c, "edge_filter"):
            edge.append(c.edge_filter(problem, assignment, variable))
    return ActionFilters(vertex, tuple(edge))


def blocked_waypoint(problem: Problem, constraints: dict[str, Constraint],
                     assignment: Assignment, variable: str, table: WaypointTable) -> str:
    """A necessary condition of the action: why no path can exist because a waypoint has no
    IK solution in the pair's ``table`` that passes the vertex filters ("" when every
    waypoint has one)."""
    filters = action_filters(problem, constraints, assignment, variable)
    blocked = table.first_blocked(filters.vertex)
    if blocked is None:
        return ""
    what = "+".join(filters.vertex) or "IK"
    return (f"waypoint {blocked} of {len(table)} has no IK solution passing {what} among "
            f"{len(table.row(blocked).solutions)}")


def follow_action(problem: Problem, constraints: dict[str, Constraint], assignment: Assignment,
                  variable: str, rng: np.random.Generator,
                  table: WaypointTable | None = None) -> Drawn:
    """Plan the action ``variable`` for the assignment's grasp and tool pose.

    With the pair's IK ``table``, each layer's unseeded IK solutions are the table's solutions
    that pass the vertex filters (already known to pass them) instead of new IK calls."""
    world = problem.world
    action = action_reference(problem, assignment)
    filters = action_filters(problem, constraints, assignment, variable)
    with world.holding(assignment.grasp.T_ee_tool):
        result = _follow(problem, action, filters, rng, table)
    if not result.ok or result.path is None:
        return Drawn(None, result.reason)
    node = problem.graph[variable]
    segment = Segment("action", 0, len(result.path) - 1, True, node.allowed, ACTION_LABEL)
    return Drawn(JointPath(result.path, (segment,), frechet_m=float(result.frechet_m),
                           layers_kept=tuple(layer.kept for layer in result.layers)), "")


def _follow(problem: Problem, action, filters: ActionFilters,  # type: ignore[no-untyped-def]
            rng: np.random.Generator, table: WaypointTable | None) -> FollowResult:
    params, world = problem.params, problem.world
    layer_of = {T.tobytes(): i for i, T in enumerate(action.actions)}
    known: set[tuple[int, bytes]] = set()

    def ik_fn(T: np.ndarray, r: np.random.Generator, seed: np.ndarray | None,
              k: int) -> np.ndarray:
        i = layer_of[np.asarray(T).tobytes()]
        if table is not None and seed is None:
            Q = table.passing(i, filters.vertex)[:k]
            known.update((i, q.tobytes()) for q in Q)
            return Q
        return problem.ik.solve(action.reference[i], r, seed=seed, max_solutions=k).solutions

    def fk_fn(Q: np.ndarray) -> np.ndarray:
        return world.fk(Q) @ action.T_ee_action

    def valid_fn(q: np.ndarray, i: int) -> str:
        if (i, q.tobytes()) in known:
            return ""
        for f in filters.vertex.values():
            why = f(q, i)
            if why:
                return why
        return ""

    def edge_fn(qa: np.ndarray, qb: np.ndarray, i: int) -> str:
        for f in filters.edge:
            why = f(qa, qb, i)
            if why:
                return why
        return ""

    return follow_path(action.actions, ik_fn=ik_fn, fk_fn=fk_fn, valid_fn=valid_fn,
                       edge_fn=edge_fn, rng=rng, k=params.ik_solutions_per_layer,
                       tolerance_m=params.frechet_tolerance_m,
                       interpolation_steps=ACTION_INTERPOLATION_STEPS,
                       max_joint_step=MAX_JOINT_STEP_RAD, complete_diagnostics=False,
                       max_sample_step=ACTION_SAMPLE_STEP_RAD)
