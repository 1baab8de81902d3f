"""The ``solve`` records as Fig. 6.7: time to a complete, re-checked plan per task and engine,
split by stage (the bars), with each stage's mean count (written on them)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from matplotlib.figure import Figure

from tooluse.bench.record import TrialRecord
from tooluse.bench.solve import CATEGORIES, SolveResult
from tooluse.report.fmt import (
    DASH,
    SUCCESS_NOTE,
    fmt_num,
    fmt_rate,
    fmt_spread,
    mean_raw,
    rate_raw,
    spread_raw,
    tally_cell,
    tally_raw,
)
from tooluse.report.plot import COLOURS, margins
from tooluse.report.rows import Counted, MeanStd, Rate, Spread, Tally, group
from tooluse.report.table import Table
from tooluse.report.thesis import FIG_6_7
from tooluse.report.view import Chart, Quantity, View

__all__ = ["VIEW", "SolveRow"]

_CAT_COLOURS = dict(zip(CATEGORIES, COLOURS, strict=False))
_CAT_NAMES = {"sampling": "sampling (G, T)", "action": "action ξa", "paths": "paths ξg ξm ξp"}


@dataclass(frozen=True, kw_only=True)
class SolveRow(Counted):
    """Fig. 6.7 for one task and engine: plans solved (and re-checked) of all trials, total
    time in s, and per category (sampling, action, paths) the mean seconds and mean counts
    over the trials that reported them."""

    engine: str
    solved: Rate
    total_seconds: Spread
    seconds: dict[str, MeanStd]
    counts: dict[str, MeanStd]
    recheck_seconds: Spread
    recheck_failures: int


def _row(task: str, engine: str, recs: list[TrialRecord]) -> SolveRow:
    done: list[SolveResult] = [r.result for r in recs if r.result is not None]
    return SolveRow(
        task=task, tally=Tally.of(recs), engine=engine,
        solved=Rate(sum(1 for r in recs if r.status == "ok" and r.result.solved), len(recs)),
        total_seconds=Spread.of(d.total_seconds for d in done),
        seconds={c: MeanStd.of(getattr(d.seconds, c) for d in done) for c in CATEGORIES},
        counts={c: MeanStd.of(getattr(d.counts, c) for d in done) for c in CATEGORIES},
        recheck_seconds=Spread.of(d.recheck_seconds for d in done),
        recheck_failures=sum(1 for d in done if d.recheck_problems))


class SolveView(View):
    experiment = "solve"
    title = "Figure 6.7"

    def aggregate(self, records: Sequence[TrialRecord]) -> list[SolveRow]:
        return [_row(task, engine, recs) for (task, engine), recs in
                group(records, lambda r: r.task, lambda r: r.variant).items()]

    def tables(self, agg: list[SolveRow]) -> list[Table]:
        return [_table(agg)]

    def quantities(self, agg: list[SolveRow]) -> dict[tuple[str, str], Quantity]:
        q: dict[tuple[str, str], Quantity] = {}
        for s in agg:
            row = f"{s.task} {s.engine}"
            q[(row, "solved")] = Quantity(s.solved)
            q[(row, "total time")] = Quantity(s.total_seconds, "s")
            for c in CATEGORIES:
                q[(row, f"{c} mean time")] = Quantity(s.seconds[c], "s")
                q[(row, f"{c} mean count")] = Quantity(s.counts[c])
        return q

    def figures(self, agg: list[SolveRow]) -> list[Chart]:
        return [Chart("fig_6_7", "Figure 6.7: time to a complete plan by stage",
                      fig_6_7, agg)] if agg else []


def _table(agg: list[SolveRow]) -> Table:
    """The data of Fig. 6.7: per task and engine, plans solved, total time, and per category
    the mean seconds and mean count."""
    rows, raw = [], []
    for s in agg:
        cells = [s.task, s.engine or DASH, fmt_rate(s.solved), fmt_spread(s.total_seconds)]
        r: dict[str, Any] = {"task": s.task, "engine": s.engine, **rate_raw("solved", s.solved),
                             **spread_raw("total_seconds", s.total_seconds)}
        for c in CATEGORIES:
            sec, cnt = s.seconds[c], s.counts[c]
            cell = (f"{fmt_num(sec.mean)} s × {fmt_num(cnt.mean)}"
                    if sec.mean is not None and cnt.mean is not None else DASH)
            th = FIG_6_7.mean_counts.get(s.task, {}).get(c)
            if th is not None:
                cell += f" / × {th:.2f}"
            cells.append(cell)
            r.update(mean_raw(f"{c}_seconds", sec) | mean_raw(f"{c}_count", cnt))
            r[f"{c}_count_thesis"] = th
        cells += [fmt_spread(s.recheck_seconds), str(s.recheck_failures), tally_cell(s.tally)]
        r.update(spread_raw("recheck_seconds", s.recheck_seconds)
                 | {"recheck_failures": s.recheck_failures} | tally_raw(s.tally))
        rows.append(cells)
        raw.append(r)
    notes = ["Per category: mean seconds × mean count over the trials that reported them "
             "(the numbers of the bars of Fig. 6.7). " + SUCCESS_NOTE,
             f"Thesis (after the slash): '{FIG_6_7.quote}'; {FIG_6_7.source}."]
    return Table("fig_6_7_data", "Figure 6.7 data: time to a complete plan by stage",
                 ["Task", "Engine", "Solved", "Total time", "Sampling (G, T)", "Action",
                  "Paths", "Re-check time", "Re-check failures", "Trials"], rows, notes, raw)


def fig_6_7(rows: list[SolveRow]) -> Figure:
    """One panel per robot (the tasks' own, then each other robot: tasks ``name@robot``):
    per task and engine, the mean seconds of each stage stacked, the stage's mean count written
    on its segment where it fits, solved / trials above the bar."""
    robots = list(dict.fromkeys(r.task.partition("@")[2] for r in rows))
    groups = [[r for r in rows if r.task.partition("@")[2] == robot] for robot in robots]
    width_in = max(6.0, max(1.6 * len({r.task for r in g}) * len({r.engine for r in g}) ** 0.7
                            for g in groups))
    fig = Figure(figsize=(width_in, 3.9 * len(groups)))
    axes = fig.subplots(len(groups), 1, squeeze=False).ravel().tolist()
    margins(fig, top=0.55, bottom=0.9, hspace=1.15)
    for ax, robot, mine in zip(axes, robots, groups, strict=True):
        _panel(ax, mine)
        ax.set_title(f"on {robot}" if robot else "on each task's own robot", fontsize=9)
    axes[0].legend(fontsize=8, loc="upper left", ncols=3)
    fig.suptitle("Fig. 6.7: time to a complete plan by stage (× mean count where it fits; "
                 "solved/trials above)", fontsize=10)
    return fig


def _panel(ax: Any, rows: list[SolveRow]) -> None:
    tasks = list(dict.fromkeys(r.task for r in rows))
    engines = list(dict.fromkeys(r.engine for r in rows))
    width = 0.8 / len(engines)
    top = max(sum(r.seconds[c].mean or 0.0 for c in CATEGORIES) for r in rows) or 1.0
    ticks, labels = [], []
    for r in rows:
        x = tasks.index(r.task) + (engines.index(r.engine) - (len(engines) - 1) / 2) * width
        bottom = 0.0
        for c in CATEGORIES:
            h = r.seconds[c].mean or 0.0
            ax.bar(x, h, width * 0.92, bottom=bottom, color=_CAT_COLOURS[c],
                   edgecolor="white", linewidth=0.6, label=_CAT_NAMES[c] if r is rows[0] else None)
            count = r.counts[c].mean
            if count is not None and h > 0.08 * top:
                ax.text(x, bottom + h / 2, f"×{count:.3g}", ha="center", va="center",
                        fontsize=7, color="white")
            bottom += h
        ax.text(x, bottom + 0.01 * top, f"{r.solved.k}/{r.solved.n}", ha="center",
                va="bottom", fontsize=7, color="#555555")
        ticks.append(x)
        labels.append(r.engine.replace(":", "\n"))
    ax.set_xticks(ticks, labels, fontsize=7)
    for i, task in enumerate(tasks):  # the task under its group of engines
        ax.text(i, -0.2, task.partition("@")[0], transform=ax.get_xaxis_transform(),
                ha="center", va="top", fontsize=8.5)
    ax.set_ylabel("mean time per trial (s),\nsolved or not")
    ax.set_ylim(0, top * 1.3)  # room for the legend above the bars
    ax.grid(axis="y", alpha=0.3)


VIEW = SolveView()
