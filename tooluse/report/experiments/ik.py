"""The ``ik`` records as the IK bench's table: per solver, targets solved, the time per solved
target and the distinct solutions, and how much faster the fastest is."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from tooluse.bench.ik import IKResult
from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import Col, tabulate
from tooluse.report.rows import Counted, MeanStd, Rate, Spread, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import View

__all__ = ["VIEW", "IkRow"]


@dataclass(frozen=True, kw_only=True)
class IkRow(Counted):
    """The IK bench for one task and solver: targets solved of targets tried (a trial that
    raised counts all its params ``targets`` as unsolved), the solve time of each solved target
    (s), all solve time over the targets solved (s; failures included) and the distinct
    solutions per target."""

    solver: str
    solved: Rate
    seconds: Spread
    total_per_solved: float | None
    distinct: MeanStd


def _row(task: str, solver: str, recs: list[TrialRecord]) -> IkRow:
    done: list[IKResult] = [r.result for r in recs if r.result is not None]
    tried = sum(d.targets for d in done) + sum(int(r.params.get("targets", 0)) for r in recs
                                               if r.result is None)
    solved = sum(d.solved for d in done)
    return IkRow(task=task, tally=Tally.of(recs), solver=solver, solved=Rate(solved, tried),
                 seconds=Spread.of(s for d in done for s in d.seconds),
                 total_per_solved=sum(d.total_seconds for d in done) / solved if solved
                 else None, distinct=MeanStd.of(v for d in done for v in d.distinct))


class IkView(View):
    experiment = "ik"
    title = "IK"

    def aggregate(self, records: Sequence[TrialRecord]) -> list[IkRow]:
        return [_row(task, solver, recs) for (task, solver), recs in
                group(records, lambda r: r.task, lambda r: r.variant).items()]

    def tables(self, agg: list[IkRow]) -> list[Table]:
        notes = ["Targets solved of targets tried (a solution inside the joint limits within "
                 "1e-4 m and 1e-3 rad by FK, checked by the bench); time per solved target as "
                 "median [quartiles]; all solve time (failures included) over the targets "
                 "solved; distinct valid solutions of the first ten targets of each trial with "
                 "8 asked for (mean ± std)."]
        fast = [i for i in agg if i.total_per_solved]
        if len(fast) >= 2:
            best, worst = min(fast, key=_per), max(fast, key=_per)
            notes.append(f"{best.solver} takes {_per(worst) / _per(best):.0f}× less solve time "
                         f"per solved target than {worst.solver} (all time / solved: the "
                         "time spent on the targets it failed counts too).")
        return [tabulate("ik", "IK bench: targets solved and time per solved target", [
            Col("Task", "task", lambda i: i.task), Col("Solver", "solver", lambda i: i.solver),
            Col("Solved", "solved", lambda i: i.solved),
            Col("Time per solved target", "seconds", lambda i: i.seconds, unit="ms", scale=1e3),
            Col("All time / solved (ms)", "total_ms_per_solved",
                lambda i: i.total_per_solved * 1e3 if i.total_per_solved else None),
            Col("Distinct solutions", "distinct", lambda i: i.distinct),
            Col("Trials", "trials", lambda i: i.tally)], agg, notes)]




def _per(i: IkRow) -> float:
    return i.total_per_solved or 0.0


VIEW = IkView()
