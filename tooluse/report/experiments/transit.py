"""The ``transit`` records as §6.3's table: how reliably each collision-free path is planned
(every planner run of every feasible assignment)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from tooluse.bench.record import TrialRecord
from tooluse.bench.transit import PathRun, TransitResult
from tooluse.report.fmt import fmt_rate, fmt_spread, rate_raw, spread_raw, tally_cell, tally_raw
from tooluse.report.rows import Counted, Rate, Spread, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import Quantity, View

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
        rows, raw = [], []
        for t in agg:
            rows.append([t.task, t.variable, t.kind or "—", fmt_rate(t.success),
                         fmt_spread(t.seconds), fmt_spread(t.length_rad, "rad"),
                         tally_cell(t.tally)])
            raw.append({"task": t.task, "variable": t.variable, "kind": t.kind,
                        **rate_raw("success", t.success), **spread_raw("seconds", t.seconds),
                        **spread_raw("length_rad", t.length_rad), **tally_raw(t.tally)})
        notes = ["Per planner run: the rate is of runs that found a path, time over every run, "
                 "length over the runs that found one. Trials that raised or timed out have no "
                 "runs; they are in the last column.",
                 "Thesis §6.3 (p. 33): 'The planner rarely, if ever, fails to find a solution' "
                 "(no numbers)."]
        return [Table("transit_6_3", "Section 6.3: collision-free paths",
                      ["Task", "Path", "Kind", "Found", "Time", "Length", "Trials"], rows, notes,
                      raw)]

    def quantities(self, agg: list[TransitRow]) -> dict[tuple[str, str], Quantity]:
        q: dict[tuple[str, str], Quantity] = {}
        for t in agg:
            row = f"{t.task} {t.variable}"
            q[(row, "found")] = Quantity(t.success)
            q[(row, "time")] = Quantity(t.seconds, "s")
            q[(row, "length")] = Quantity(t.length_rad, "rad")
        return q



VIEW = TransitView()
