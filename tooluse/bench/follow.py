"""Experiment ``follow``: force-aware path following (``tooluse bench follow``).

For each task, a grasp G and tool start pose T are drawn from the task's seed until every
waypoint of the end-effector path xi_T(T) G has an IK solution (among the pair's IK table)
that passes the filters of the constraints the skeleton lists for the action (torque,
stability, collisions with the tool held); then the layered-graph planner runs ``runs`` times,
each with its own seed, at the task's default wrench level.
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import Field, NonNegativeInt

from tooluse.bench.experiment import (
    Context,
    Draft,
    Experiment,
    Outcome,
    Selection,
    Sized,
    TrialFailed,
)
from tooluse.bench.record import Result, TrialSpec, trial_seed
from tooluse.constraints.table import ik_table
from tooluse.engine.action import action_filters, follow_action
from tooluse.engine.compile import Compiled
from tooluse.errors import ToolUseError
from tooluse.model.assignment import Assignment
from tooluse.model.samplers import sample_grasp, sample_tool_start
from tooluse.model.values import ToolPose

__all__ = ["EXPERIMENT", "FollowExperiment", "FollowResult", "feasible_pair"]


def feasible_pair(compiled: Compiled, rng: np.random.Generator,
                  attempts: int = 300) -> Assignment:
    """An assignment of G and T whose every waypoint has an IK solution passing the action's
    filters (raises ToolUseError after ``attempts`` pairs)."""
    problem = compiled.problem
    graph = problem.graph
    act = graph.the("action").name
    loaded = problem.loaded
    for _ in range(attempts):
        a = Assignment(graph).assign(graph.the("grasp").name, sample_grasp(loaded, rng))
        a = a.assign(graph.the("tool_pose").name, ToolPose(sample_tool_start(loaded, rng)))
        filters = action_filters(problem, compiled.constraints, a, act)
        if ik_table(problem, a).first_blocked(filters.vertex) is None:
            return a
    raise ToolUseError(f"{loaded.task.name}: no (G, T) with feasible IK along the tool path in "
                       f"{attempts} samples")


class FollowResult(Result):
    """One path-following run: found or not, its time (s), the action frame's Fréchet distance
    from the tool path (m; null when not found) against the tolerance (m), the IK solutions kept
    per layer after the filters (empty when not found) and why not ("" when found)."""

    ok: bool
    seconds: float = Field(ge=0)
    frechet_m: float | None = Field(ge=0)
    tolerance_m: float = Field(gt=0)
    kept_per_layer: list[NonNegativeInt]
    reason: str


class FollowExperiment(Experiment):
    """The follow bench as trials: per task one feasible (G, T) (from the master seed), and
    one path-following run per index with the trial's seed."""

    name = "follow"
    description = "Force-aware path following on one feasible (G, T) per task: success, time"
    Result = FollowResult
    time_limit_s = 120.0
    size = Sized(full=20, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        return [Draft(str(t), "", i, {}) for t in sel.tasks for i in range(n)]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        compiled = ctx.compiled(spec.task_file, robot=spec.robot)
        problem = compiled.problem
        act = problem.graph.the("action").name
        pair_seed = trial_seed(spec.master_seed, self.name, spec.task, "pair", 0)
        try:
            a = ctx.memo(("follow_pair", spec.task_file, spec.robot, pair_seed),
                         lambda: feasible_pair(compiled, np.random.default_rng(pair_seed)))
        except ToolUseError as exc:
            raise TrialFailed(str(exc), "C2") from None
        t0 = time.perf_counter()
        d = follow_action(problem, compiled.constraints, a, act,
                          np.random.default_rng(spec.seed))
        seconds = time.perf_counter() - t0
        result = FollowResult(
            ok=d.value is not None, seconds=seconds,
            frechet_m=d.value.frechet_m if d.value is not None else None,
            tolerance_m=problem.params.frechet_tolerance_m,
            kept_per_layer=list(d.value.layers_kept) if d.value is not None else [],
            reason=d.reason)
        if d.value is None:
            return Outcome(result, "failed", d.reason)
        return Outcome(result)


EXPERIMENT = FollowExperiment()
