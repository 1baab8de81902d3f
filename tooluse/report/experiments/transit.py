"""The ``transit`` records as §6.3's table: how reliably each collision-free path is planned
(every planner run of every feasible assignment)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from tooluse.bench.record import TrialRecord
from tooluse.bench.transit import PathRun, TransitResult
from tooluse.report.fmt import Col, tabulate
from tooluse.report.rows import Counted, Rate, Spread, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import View

__all__ = ["VIEW", "TransitRow"]


@dataclass(frozen=True, kw_only=True)
class TransitRow(Counted):
    """§6.3 for one task and path variable: planner runs that found a path, time per run in
    s (every run), length in rad (the runs that found a path). ``tally`` is of the task's
    transit trials (each runs every variable)."""

    variable: str
    kind: str
    success: Rate
    seconds: Spread
    length_rad: Spread


def _rows(task: str, recs: list[TrialRecord]) -> list[TransitRow]:
    runs: dict[str, list[PathRun]] = {}
    kinds: dict[str, str] = {}
    for t in recs:
        res: TransitResult | None = t.result
        if res is None:
            continue
        for var, entries in res.paths.items():
            runs.setdefault(var, []).extend(entries)
        for var, kind in res.kinds.items():
            kinds.setdefault(var, kind)
    tally = Tally.of(recs)
    return [TransitRow(task=task, tally=tally, variable=var, kind=kinds.get(var, ""),
                       success=Rate(sum(e.ok for e in es), len(es)),
                       seconds=Spread.of(e.seconds for e in es),
                       length_rad=Spread.of(e.length_rad for e in es if e.ok))
            for var, es in runs.items()]


class TransitView(View):
    experiment = "transit"
    title = "Section 6.3"

    def aggregate(self, records: Sequence[TrialRecord]) -> list[TransitRow]:
        return [row for (task,), recs in group(records, lambda r: r.task).items()
                for row in _rows(task, recs)]

    def tables(self, agg: list[TransitRow]) -> list[Table]:
        notes = ["Per planner run: the rate is of runs that found a path, time over every run, "
                 "length over the runs that found one. Trials that raised or timed out have no "
                 "runs; they are in the last column.",
                 "Thesis §6.3 (p. 33): 'The planner rarely, if ever, fails to find a solution' "
                 "(no numbers)."]
        return [tabulate("transit_6_3", "Section 6.3: collision-free paths", [
            Col("Task", "task", lambda t: t.task), Col("Path", "variable", lambda t: t.variable),
            Col("Kind", "kind", lambda t: t.kind), Col("Found", "success", lambda t: t.success),
            Col("Time", "seconds", lambda t: t.seconds),
            Col("Length", "length_rad", lambda t: t.length_rad, unit="rad"),
            Col("Trials", "trials", lambda t: t.tally)], agg, notes)]




VIEW = TransitView()
