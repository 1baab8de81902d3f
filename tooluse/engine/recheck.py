"""The re-check of a solved plan: what the skeleton lists, evaluated again on the plan's values.

Every constraint every variable lists is evaluated afresh on the final values (a new memo, so
IK tables, grasp configurations and planned motions are computed again, from the same
content-derived seeds), and must hold and agree with the engine's verdict; a constraint the
skeleton does not list is not checked. Besides, the plan must be well formed: every variable
assigned; every configuration within the joint limits; each path starting and ending at the
named configurations it runs between (the robot's start, the grasp configuration, the ends of
the action path), to 1e-9 rad; each path made of the segments the spec makes (kind, order,
gripper state, label, allowed contacts: :func:`~tooluse.engine.connect.expected_segments`,
so a contact the spec does not allow on a stretch is not allowed there), its straight
segments the straight motions the spec makes at its ends (planned again, to 1e-9 rad); the
action one configuration per waypoint, its action frame
within ``frechet_tolerance_m`` of the tool path: the discrete Fréchet distance (pose metric of
:func:`~tooluse.geometry.frechet.pose_curve_distance`) between ``fk(q) @ T_ee_action`` and
the tool path, both sampled between waypoints at joint steps of at most
``ACTION_SAMPLE_STEP_RAD`` (:func:`~tooluse.planners.layered.dense_samples`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tooluse.constraints.base import evaluate
from tooluse.constraints.verdict import Verdict
from tooluse.engine.action import ACTION_INTERPOLATION_STEPS, ACTION_SAMPLE_STEP_RAD
from tooluse.engine.compile import Compiled, Plan
from tooluse.engine.connect import configuration, expected_segments, leg
from tooluse.geometry.frechet import aligned_frechet, pose_curve_distance
from tooluse.model.action import action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.graph import VariableNode
from tooluse.model.problem import Problem
from tooluse.model.values import JointPath
from tooluse.planners.layered import dense_samples

__all__ = ["JOIN_TOL_RAD", "Recheck", "recheck"]

JOIN_TOL_RAD = 1e-9
"""Paths join at their named configurations to this (rad, max-norm)."""


@dataclass
class Recheck:
    """What the re-check found: the verdicts (variable, verdict) and the problems (empty when
    the plan is sound); ``failed_constraint`` names the first failing constraint, if any;
    ``frechet_m_at_action_frame`` is the action path's measured deviation (m)."""

    verdicts: list[tuple[str, Verdict]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    failed_constraint: str | None = None
    frechet_m_at_action_frame: float | None = None

    @property
    def ok(self) -> bool:
        return not self.problems


def _pairs(allowed: tuple[tuple[str, str], ...]) -> frozenset[frozenset[str]]:
    return frozenset(frozenset(p) for p in allowed)


def _segment_problems(problem: Problem, node: VariableNode, path: JointPath) -> list[str]:
    """What is wrong with the segments of ``path`` against what the spec makes of ``node``:
    their kinds, order, gripper state, labels and allowed contacts."""
    want = [(k, h, _pairs(a), lab) for k, h, a, lab in expected_segments(problem, node)]
    got = [(s.kind, s.held, _pairs(s.allowed), s.label) for s in path.segments]
    if got == want:
        return []

    def show(segs: list[tuple[str, bool, frozenset[frozenset[str]], str]]) -> str:
        return "; ".join(f"{k} '{lab}' ({'held' if h else 'not held'}, allowed: "
                         f"{', '.join(sorted('-'.join(sorted(p)) for p in a)) or 'none'})"
                         for k, h, a, lab in segs)

    return [f"{node.name}: its segments are not what the spec makes: expected {show(want)}; "
            f"found {show(got)}"]


def recheck(compiled: Compiled, plan: Plan) -> Recheck:
    """Re-check a solved ``plan`` (a failed one has nothing to check)."""
    out = Recheck()
    if plan.status != "solved" or plan.assignment is None:
        return out
    problem = compiled.problem
    graph = problem.graph
    fresh = Assignment(graph, plan.assignment.values)  # a new memo: nothing reused
    missing = [n.name for n in graph if n.name not in fresh]
    if missing:
        out.problems.append(f"unassigned variables: {', '.join(missing)}")
        return out
    world = problem.world
    for name in graph.execution:
        path: JointPath = fresh[name]
        inside = world.kinematics.within_limits(path.q, tol=1e-9)
        if not np.all(inside):
            out.problems.append(f"{name}: configuration {int(np.argmin(inside))} leaves the "
                                "joint limits")
    act = graph.the("action")
    for node in [*graph.paths(), act]:
        out.problems += _segment_problems(problem, node, fresh[node.name])
    for node in graph.paths():
        path = fresh[node.name]
        for end, q in ((node.start, path.first), (node.end, path.last)):
            assert end is not None
            want, why = configuration(problem, fresh, end)
            side = "start" if end == node.start else "end"
            if want is None:
                out.problems.append(f"{node.name}: {why}")
            elif (off := float(np.max(np.abs(q - want)))) > JOIN_TOL_RAD:
                out.problems.append(f"{node.name}: does not {side} at the {end} configuration "
                                    f"({off:.2e} rad off)")
            elif end != "start" and len(path.segments) > 1:
                seg = path.segments[0 if side == "start" else -1]
                one, why = leg(problem, fresh, node, end, want, node.kind == "transfer")
                stretch = path.stretch(seg) if side == "start" else path.stretch(seg)[::-1]
                if one is None:
                    out.problems.append(f"{node.name}: {why}")
                elif one[0].shape != stretch.shape or float(
                        np.max(np.abs(one[0] - stretch))) > JOIN_TOL_RAD:
                    out.problems.append(f"{node.name}: its segment '{seg.label}' is not the "
                                        f"straight motion the spec makes at {end}")
    action = action_reference(problem, fresh)
    path = fresh[act.name]
    if len(path) != len(action):
        out.problems.append(f"{act.name}: {len(path)} configurations for {len(action)} "
                            "waypoints of the tool path")
    else:
        Q, T = dense_samples(path.q, action.actions, ACTION_INTERPOLATION_STEPS,
                             ACTION_SAMPLE_STEP_RAD)
        out.frechet_m_at_action_frame = err = aligned_frechet(
            world.fk(Q) @ action.T_ee_action, T, pose_curve_distance)
        tol = problem.params.frechet_tolerance_m
        if err > tol + 1e-12:
            out.problems.append(f"{act.name}: its action frame deviates {err:.4f} m from the "
                                f"tool path (tolerance {tol:g} m)")
    engine = {(v, x.constraint): x for v, x in plan.verdicts}
    for node in graph:
        for name in node.constraints:
            v, _ = evaluate(problem, compiled.constraints, fresh, node.name, name)
            out.verdicts.append((node.name, v))
            before = engine.get((node.name, name))
            if not v.ok:
                out.problems.append(f"{node.name}: {name}: {v.reason}")
                out.failed_constraint = out.failed_constraint or name
            elif before is None or not before.ok:
                out.problems.append(f"{node.name}: {name} holds on re-check but the engine "
                                    f"{'did not check it' if before is None else 'said no'}")
                out.failed_constraint = out.failed_constraint or name
    return out
