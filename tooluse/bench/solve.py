"""Experiment ``solve``: thesis Fig. 6.7 — time to a complete plan, split by stage.

One trial is one plan of a task by one engine (its variant) with the trial's seed
(:func:`tooluse.engine.solve.solve_task`); it is solved only when the engine's plan passes the
re-check (:mod:`tooluse.engine.recheck`), whose time is reported apart. The plan's wall time
splits into (G, T) rejection sampling (drawing grasps and tool poses and the checks on them),
the action (path following and its checks) and the collision-free paths (C3 and the transit
and transfer paths), each with its count. The drafts list trial k of every engine before trial
k + 1 of any, so run in order the engines share the machine's slow spells (a paired
comparison).
"""

from __future__ import annotations

from pydantic import Field

from tooluse.bench.experiment import Context, Draft, Experiment, Outcome, Selection, Sized
from tooluse.bench.record import Params, Result, TrialSpec
from tooluse.engine.solve import solve_task

__all__ = ["CATEGORIES", "EXPERIMENT", "SolveExperiment", "SolveResult", "StageFigures"]

CATEGORIES = ("sampling", "action", "paths")


class StageFigures(Result):
    """One figure per stage of Fig. 6.7: sampling (G, T), the action, the paths."""

    sampling: float = Field(ge=0)
    action: float = Field(ge=0)
    paths: float = Field(ge=0)


class SolveParams(Params):
    """A solve trial's parameters: the engine (with its options)."""

    engine: str = Field(min_length=1)


class SolveResult(Result):
    """One plan: its engine, whether it was solved and passed the re-check, the plan's wall
    time (s) and per stage the seconds and counts (sampling: (G, T) samples; action: draws;
    paths: draws and C3 checks), the re-check's time and what it found."""

    engine: str
    solved: bool
    total_seconds: float = Field(ge=0)
    seconds: StageFigures
    counts: StageFigures
    recheck_seconds: float = Field(ge=0)
    recheck_problems: list[str]


def _counts(counts: dict[str, int], graph_action: str) -> StageFigures:
    return StageFigures(
        sampling=counts.get("samples", 0), action=counts.get(f"{graph_action}_draws", 0),
        paths=sum(v for k, v in counts.items() if k.endswith("_draws")
                  and k != f"{graph_action}_draws") + counts.get("C3_checks", 0))


class SolveExperiment(Experiment):
    """Fig. 6.7 as trials: one plan per (task, engine, index)."""

    name = "solve"
    description = ("Fig. 6.7: per task and engine, plans from their own seeds; time to a "
                   "re-checked plan split by stage, with the count of each stage's draws")
    Result = SolveResult
    Params = SolveParams
    time_limit_s = 300.0
    size = Sized(full=25, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        return [Draft(str(t), e, i, {"engine": e}) for t in sel.tasks
                for i in range(n) for e in sel.engines]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        world = ctx.world(spec.task_file, spec.robot)
        action = next(v.name for v in world.loaded.task.skeleton.variables
                      if v.kind == "action")
        outcome = solve_task(world.loaded.task_file, seed=spec.seed, engine=spec.variant,
                             world=world)
        p = outcome.plan
        result = SolveResult(
            engine=spec.variant, solved=p.status == "solved",
            total_seconds=p.seconds.get("total", 0.0),
            seconds=StageFigures(**{c: p.seconds.get(c, 0.0) for c in CATEGORIES}),
            counts=_counts(p.counts, action),
            recheck_seconds=outcome.summary["recheck_seconds"],
            recheck_problems=list(outcome.problems))
        if p.status != "solved":
            return Outcome(result, "failed", p.reason, p.failed_constraint)
        return Outcome(result)


EXPERIMENT = SolveExperiment()
