"""The ``birrt`` records as the BiRRT bench's table: per task, planner and problem, paths found,
planning time, path length and tree nodes, and the planners' median times side by side."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from tooluse.bench.birrt import BirrtResult
from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import (
    SUCCESS_NOTE,
    fmt_rate,
    fmt_spread,
    rate_raw,
    spread_raw,
    tally_cell,
    tally_raw,
)
from tooluse.report.rows import Counted, Rate, Spread, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import Quantity, View

__all__ = ["VIEW", "BirrtRow", "problem_names"]


@dataclass(frozen=True, kw_only=True)
class BirrtRow(Counted):
    """The BiRRT bench for one task, planner and problem: paths found of all trials, time in
    s (trials that reported it), path length in rad and tree nodes (paths found)."""

    planner: str
    problem: str
    success: Rate
    seconds: Spread
    length_rad: Spread
    nodes: Spread


def problem_names(records: Sequence[TrialRecord]) -> dict[tuple[str, Any], str]:
    """(task, params problem_index) -> the problem's name, from the trials that have a
    result (a trial that raised or timed out has none of its own)."""
    return {(r.task, r.params.get("problem_index")): r.result.problem for r in records
            if r.result is not None}


class BirrtView(View):
    experiment = "birrt"
    title = "BiRRT"

    def aggregate(self, records: Sequence[TrialRecord]) -> list[BirrtRow]:
        names = problem_names(records)
        out = []
        for (task, planner, idx), recs in group(  # problems in their order, not by name
                records, lambda r: r.task, lambda r: r.variant,
                lambda r: f"{r.params.get('problem_index', 0):04d}").items():
            prob = names.get((task, int(idx)), f"{task}/problem {int(idx)}")
            done: list[BirrtResult] = [r.result for r in recs if r.result is not None]
            found = [d for d in done if d.ok]
            out.append(BirrtRow(task=task, tally=Tally.of(recs), planner=planner, problem=prob,
                                success=Rate(len(found), len(recs)),
                                seconds=Spread.of(d.seconds for d in done),
                                length_rad=Spread.of(d.length_rad for d in found),
                                nodes=Spread.of(d.nodes for d in found)))
        return out

    def tables(self, agg: list[BirrtRow]) -> list[Table]:
        rows, raw = [], []
        for b in agg:
            rows.append([b.task, b.planner, b.problem.rpartition("/")[2], fmt_rate(b.success),
                         fmt_spread(b.seconds), fmt_spread(b.length_rad, "rad"),
                         fmt_spread(b.nodes, "", decimals=0), tally_cell(b.tally)])
            raw.append({"task": b.task, "planner": b.planner, "problem": b.problem,
                        **rate_raw("success", b.success), **spread_raw("seconds", b.seconds),
                        **spread_raw("length_rad", b.length_rad),
                        **spread_raw("nodes", b.nodes), **tally_raw(b.tally)})
        notes = [SUCCESS_NOTE + " Length (after shortcutting, for tooluse) and nodes over the "
                 "paths found; a path of pybullet-planning counts as found only when it "
                 "certifies as ours do.", *_ratios(agg)]
        return [Table("birrt", "BiRRT bench: transit and transfer problems",
                      ["Task", "Planner", "Problem", "Found", "Time", "Length", "Nodes",
                       "Trials"], rows, notes, raw)]

    def quantities(self, agg: list[BirrtRow]) -> dict[tuple[str, str], Quantity]:
        q: dict[tuple[str, str], Quantity] = {}
        for b in agg:
            row = f"{b.planner} {b.problem}"
            q[(row, "found")] = Quantity(b.success)
            q[(row, "time")] = Quantity(b.seconds, "s")
            q[(row, "length")] = Quantity(b.length_rad, "rad")
        return q



def _ratios(agg: list[BirrtRow]) -> list[str]:
    """The other planners' median time over tooluse's, per problem."""
    ours = {b.problem: b.seconds.median for b in agg if b.planner == "tooluse"}
    out = []
    for b in agg:
        mine = ours.get(b.problem)
        if b.planner != "tooluse" and mine and b.seconds.median is not None:
            out.append(f"{b.problem}: {b.planner} / tooluse median time "
                       f"{b.seconds.median / mine:.2f}")
    return ["Median time over tooluse's: " + "; ".join(out) + "."] if out else []


VIEW = BirrtView()
