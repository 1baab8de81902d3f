"""``tooluse bench follow``: force-aware path following on the built-in tasks.

For each task, a grasp G and tool start pose T are drawn from the task's seed until every
waypoint of the end-effector path xi_T(T) G has an IK solution (among the pair's IK table)
that passes the filters of the constraints the skeleton lists for the action (torque,
stability, collisions with the tool held); then the layered-graph planner runs ``runs`` times,
each with its own seed, at the task's default wrench level.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tooluse.bench.experiment import (
    Context,
    Draft,
    Outcome,
    Selection,
    Sized,
    TrialFailed,
    register,
)
from tooluse.bench.record import TrialSpec, trial_seed
from tooluse.constraints.table import ik_table
from tooluse.engine.action import action_filters, follow_action
from tooluse.engine.compile import Compiled, compile_task
from tooluse.errors import ToolUseError
from tooluse.model.assignment import Assignment
from tooluse.model.samplers import sample_grasp, sample_tool_start
from tooluse.model.values import ToolPose
from tooluse.spec.resolve import load_task
from tooluse.world.world import World

__all__ = ["FollowExperiment", "feasible_pair", "run_follow_bench"]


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


class FollowExperiment:
    """The follow bench as trials: per task one feasible (G, T) (from the master seed), and
    one path-following run per index with the trial's seed."""

    name = "follow"
    description = "Force-aware path following on one feasible (G, T) per task: success, time"
    time_limit_s = 120.0
    size = Sized(full=20, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        return [Draft(str(t), "", i, {}) for t in sel.tasks for i in range(n)]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        compiled = ctx.compiled(spec.task_file)
        problem = compiled.problem
        act = problem.graph.the("action").name
        pair_seed = trial_seed(spec.master_seed, self.name, spec.task, "pair", 0)
        try:
            a = ctx.memo(("follow_pair", spec.task_file, pair_seed), lambda: feasible_pair(
                compiled, np.random.default_rng(pair_seed)))
        except ToolUseError as exc:
            raise TrialFailed(str(exc), "C2") from None
        t0 = time.perf_counter()
        d = follow_action(problem, compiled.constraints, a, act,
                          np.random.default_rng(spec.seed))
        seconds = time.perf_counter() - t0
        result = {"ok": d.value is not None, "seconds": seconds,
                  "frechet_m": d.value.frechet_m if d.value is not None else None,
                  "tolerance_m": problem.params.frechet_tolerance_m,
                  "kept_per_layer": list(d.value.layers_kept) if d.value is not None else [],
                  "reason": d.reason}
        if d.value is None:
            return Outcome(result, "failed", d.reason)
        return Outcome(result)


register(FollowExperiment())


def run_follow_bench(tasks: Sequence[Path], runs: int, seed: int,
                     progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Path following ``runs`` times per task on one feasible (G, T) each."""
    rows = []
    for t_index, task_file in enumerate(tasks):
        loaded = load_task(task_file)
        with World(loaded) as world:
            compiled = compile_task(loaded, world)
            problem = compiled.problem
            act = problem.graph.the("action").name
            a = feasible_pair(compiled, np.random.default_rng([seed, t_index]))
            results = []
            for r in range(runs):
                t0 = time.perf_counter()
                d = follow_action(problem, compiled.constraints, a, act,
                                  np.random.default_rng([seed, t_index, r]))
                results.append((d, time.perf_counter() - t0))
                if progress:
                    progress(loaded.task.name)
        ok = [(d, dt) for d, dt in results if d.value is not None]
        frechet = [d.value.frechet_m for d, _ in ok if d.value is not None]
        kept = np.array([d.value.layers_kept for d, _ in ok if d.value is not None], dtype=float)
        rows.append({
            "name": loaded.task.name, "planner": "layered", "runs": runs,
            "success_rate": len(ok) / runs,
            "median_seconds": float(np.median([dt for _, dt in results])),
            "median_frechet_m": float(np.median(frechet)) if frechet else float("nan"),
            "max_frechet_m": float(max(frechet)) if frechet else float("nan"),
            "tolerance_m": loaded.task.planner.frechet_tolerance_m,
            "wrench_level": problem.level, "waypoints": len(loaded.task.tool_path.poses()),
            "mean_kept_per_layer": kept.mean(axis=0).round(2).tolist() if len(kept) else [],
            "failures": sorted({d.reason for d, _ in results if d.value is None}),
        })
    return {"runs": runs, "seed": seed, "problems": rows}
