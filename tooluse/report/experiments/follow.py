"""The ``follow`` records as the path-following bench's table: actions found, time, the action
frame's Fréchet distance from the tool path and the IK solutions kept per layer."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from tooluse.bench.follow import FollowResult
from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import SUCCESS_NOTE, Col, tabulate
from tooluse.report.rows import Counted, MeanStd, Rate, Spread, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import View

__all__ = ["VIEW", "FollowRow"]


@dataclass(frozen=True, kw_only=True)
class FollowRow(Counted):
    """The path-following bench for one task: actions found of all trials, time in s, the
    action frame's Fréchet distance in m (actions found), its tolerance in m, and the IK
    solutions kept per layer (mean over layers and runs)."""

    success: Rate
    seconds: Spread
    frechet_m: Spread
    tolerance_m: float | None
    kept_per_layer: MeanStd


def _row(task: str, recs: list[TrialRecord]) -> FollowRow:
    done: list[FollowResult] = [r.result for r in recs if r.result is not None]
    found = [d for d in done if d.ok]
    return FollowRow(task=task, tally=Tally.of(recs), success=Rate(len(found), len(recs)),
                     seconds=Spread.of(d.seconds for d in done),
                     frechet_m=Spread.of(d.frechet_m for d in found),
                     tolerance_m=max((d.tolerance_m for d in done), default=None),
                     kept_per_layer=MeanStd.of(v for d in found for v in d.kept_per_layer))


class FollowView(View):
    experiment = "follow"
    title = "Follow"

    def aggregate(self, records: Sequence[TrialRecord]) -> list[FollowRow]:
        return [_row(task, recs) for (task,), recs in group(records, lambda r: r.task).items()]

    def tables(self, agg: list[FollowRow]) -> list[Table]:
        notes = [SUCCESS_NOTE + " Fréchet distance of the action frame over the actions found."]
        return [tabulate("follow", "Path following bench: the action path", [
            Col("Task", "task", lambda f: f.task), Col("Found", "success", lambda f: f.success),
            Col("Time", "seconds", lambda f: f.seconds),
            Col("Fréchet distance", "frechet_m", lambda f: f.frechet_m, unit="mm", scale=1e3),
            Col("Tolerance (mm)", "tolerance_mm", lambda f: f.tolerance_m * 1e3
                if f.tolerance_m is not None else None),
            Col("Kept IK solutions per layer", "kept_per_layer", lambda f: f.kept_per_layer),
            Col("Trials", "trials", lambda f: f.tally)], agg, notes)]




VIEW = FollowView()
