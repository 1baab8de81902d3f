"""The ``birrt`` records as the BiRRT bench's table: per task, planner and problem, paths found,
planning time, path length and tree nodes, and the planners' median times side by side."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from tooluse.bench.birrt import BirrtResult
from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import SUCCESS_NOTE, Col, tabulate
from tooluse.report.rows import Counted, Rate, Spread, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import View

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
        notes = [SUCCESS_NOTE + " Length (after shortcutting, for tooluse) and nodes over the "
                 "paths found; a path of pybullet-planning counts as found only when it "
                 "certifies as ours do.", *_ratios(agg)]
        return [tabulate("birrt", "BiRRT bench: transit and transfer problems", [
            Col("Task", "task", lambda b: b.task), Col("Planner", "planner", lambda b: b.planner),
            Col("Problem", "problem", lambda b: b.problem.rpartition("/")[2]),
            Col("Found", "success", lambda b: b.success),
            Col("Time", "seconds", lambda b: b.seconds),
            Col("Length", "length_rad", lambda b: b.length_rad, unit="rad"),
            Col("Nodes", "nodes", lambda b: b.nodes, unit="", decimals=0),
            Col("Trials", "trials", lambda b: b.tally)], agg, notes)]




def _ratios(agg: list[BirrtRow]) -> list[str]:
    """The other planners' median time over tooluse's, per problem."""
    ours = {b.problem: b.seconds.median for b in agg if b.planner == "tooluse" and b.success.k}
    out = []
    for b in agg:
        mine = ours.get(b.problem)
        if b.planner != "tooluse" and mine and b.seconds.median is not None and b.success.k:
            out.append(f"{b.problem} {b.seconds.median / mine:.2f}")
    planners = sorted({b.planner for b in agg} - {"tooluse"})
    return [f"Median time of {', '.join(planners)} over tooluse's, where both found paths: "
            + ", ".join(out) + "."] if out else []


VIEW = BirrtView()
