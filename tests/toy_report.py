"""The toy experiment's report module (tests/toy_bench.py): its aggregation, table and figure."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from matplotlib.figure import Figure

from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import fmt_mean, tally_cell
from tooluse.report.rows import MeanStd, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import Chart, Quantity, View


class ToyView(View):
    experiment = "toy"
    title = "Toy draws"

    def aggregate(self, records: Sequence[TrialRecord]) -> list[tuple[str, Tally, MeanStd]]:
        return [(variant, Tally.of(recs), MeanStd.of(r.result.draw for r in recs if r.result))
                for (_, variant), recs in group(records, lambda r: r.task,
                                                lambda r: r.variant).items()]

    def tables(self, agg: list[tuple[str, Tally, MeanStd]]) -> list[Table]:
        return [Table("toy", "Toy draws by variant", ["Variant", "Draw", "Trials"],
                      [[v, fmt_mean(m), tally_cell(t)] for v, t, m in agg])]

    def figures(self, agg: list[tuple[str, Tally, MeanStd]]) -> list[Chart]:
        return [Chart("fig_toy", "Toy draws", _bars, agg)]

    def quantities(self, agg: list[tuple[str, Tally, MeanStd]]) -> dict[tuple[str, str], Quantity]:
        return {(v, "draw"): Quantity(m) for v, _, m in agg}

    def summary(self, agg: list[tuple[str, Tally, MeanStd]]) -> dict[str, Any]:
        return {"mean_draw": {v: m.mean for v, _, m in agg}}


def _bars(agg: list[tuple[str, Tally, MeanStd]]) -> Figure:
    fig = Figure(figsize=(3, 2))
    fig.subplots().bar([v for v, _, _ in agg], [m.mean or 0 for _, _, m in agg])
    return fig


VIEW = ToyView()
