"""Experiment ``transit``: thesis §6.3, how reliably the collision-free paths are planned.

One trial is one feasible assignment of G, T and xi_a: the plan the adaptive engine finds for
the trial's seed (re-checked; a seed with no plan is a failed trial). For each of its
collision-free paths (xi_g, xi_m, xi_p: every transit and transfer variable of the skeleton)
the path planner runs ``runs`` times afresh (:func:`tooluse.engine.connect.plan_path` with a
run's own generator: the straight motions at the ends are the plan's, BiRRT and its
shortcutting run again), recording success, planning time and joint-space length (rad).
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import Field

from tooluse.bench.experiment import (
    Context,
    Draft,
    Experiment,
    Outcome,
    Selection,
    Sized,
    TrialFailed,
)
from tooluse.bench.record import Params, Result, TrialSpec
from tooluse.engine.connect import plan_path
from tooluse.engine.solve import solve_task
from tooluse.planners.space import path_length

__all__ = ["EXPERIMENT", "PathRun", "TransitExperiment", "TransitResult"]


class PathRun(Result):
    """One planner run of one path: found or not, the time (s), the length (rad of joint
    space; null when not found) and why not ("" when found)."""

    ok: bool
    seconds: float = Field(ge=0)
    length_rad: float | None = Field(ge=0)
    reason: str


class TransitParams(Params):
    """A transit trial's parameters: assignments drawn and runs per path."""

    assignments: int = Field(ge=1)
    runs: int = Field(ge=1)


class TransitResult(Result):
    """Per path variable of the skeleton, its planner runs, and its kind."""

    paths: dict[str, list[PathRun]]
    kinds: dict[str, str] = Field(description="variable -> transit | transfer")


class TransitExperiment(Experiment):
    name = "transit"
    description = ("§6.3: per task, feasible assignments of G, T and xi_a; each "
                   "collision-free path planned again several times: success, time, length")
    Result = TransitResult
    Params = TransitParams
    time_limit_s = 300.0
    size = Sized(full=10, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        runs = 2 if sel.quick else 10
        return [Draft(str(t), "", i, {"assignments": n, "runs": runs})
                for t in sel.tasks for i in range(n)]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        world = ctx.world(spec.task_file, spec.robot)
        outcome = solve_task(world.loaded.task_file, seed=spec.seed, engine="adaptive",
                             world=world)
        plan = outcome.plan
        if plan.status != "solved" or plan.assignment is None:
            raise TrialFailed(f"no feasible assignment for this seed: {plan.reason}",
                              plan.failed_constraint)
        problem = ctx.compiled(spec.task_file, robot=spec.robot).problem
        runs = int(spec.params.get("runs", 10))
        paths: dict[str, list[PathRun]] = {}
        kinds: dict[str, str] = {}
        for j, node in enumerate(problem.graph.paths()):
            kinds[node.name] = node.kind
            out = paths[node.name] = []
            for r in range(runs):
                t0 = time.perf_counter()
                d = plan_path(problem, plan.assignment, node.name,
                              rng=np.random.default_rng([spec.seed, j, r]))
                seconds = time.perf_counter() - t0
                ok = d.value is not None
                out.append(PathRun(ok=ok, seconds=seconds, length_rad=path_length(d.value.q)
                                   if d.value is not None else None,
                                   reason="" if ok else d.reason))
        return Outcome(TransitResult(paths=paths, kinds=kinds))


EXPERIMENT = TransitExperiment()
