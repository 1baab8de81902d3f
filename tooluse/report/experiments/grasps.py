"""The ``grasps`` records as Table 6.1 (grasps satisfying each constraint), Table 6.6 (the time
to evaluate each) and the binding sweep (C0, C2 and All as the wrench is scaled), beside the
thesis's numbers; figures: Table 6.6 as boxes, the binding curves."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

from tooluse.bench.grasps import GraspsResult
from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import (
    DASH,
    MEASURED_NOTE,
    fmt_rate,
    fmt_spread,
    pct,
    plural,
    rate_raw,
    spread_raw,
    tally_raw,
)
from tooluse.report.plot import COLOURS, grid, log_seconds
from tooluse.report.rows import Counted, Rate, Spread, Tally, group, missing, ordered_tasks
from tooluse.report.table import Table
from tooluse.report.thesis import TABLE_6_1, TABLE_6_6
from tooluse.report.view import Chart, Quantity, View

__all__ = [
    "CONSTRAINTS",
    "TIMED",
    "VIEW",
    "BindingRow",
    "ConstraintCounts",
    "ConstraintTimes",
    "GraspsAggregate",
]

CONSTRAINTS = ("C0", "C1", "C2", "C3", "Kin", "Force", "All")
TIMED = ("C0", "C1C2", "C3")
_NAMES = {"C0": "C0", "C1": "C1", "C2": "C2", "C3": "C3", "Kin": "Kin.", "Force": "Force",
          "All": "All", "C1C2": "C1 and C2"}


@dataclass(frozen=True, kw_only=True)
class ConstraintCounts(Counted):
    """Table 6.1 for one task: of ``measured`` grasps, how many satisfy each of C0..C3,
    Kin = C1 ∩ C3, Force = C0 ∩ C2 and All, and ``C0:<model>`` C0 under each grasp model;
    ``expected`` grasps (params ``n_grasps``), ``missing`` expected indices without a record."""

    measured: int
    counts: dict[str, int]
    expected: int | None = None
    missing: int = 0

    def rate(self, constraint: str) -> Rate:
        return Rate(self.counts.get(constraint, 0), self.measured)


@dataclass(frozen=True, kw_only=True)
class ConstraintTimes(Counted):
    """Table 6.6 for one task: per timed constraint (C0, C1C2, C3) and outcome
    (success, failure), the spread of the evaluation time in s."""

    seconds: dict[str, dict[str, Spread]]


@dataclass(frozen=True, kw_only=True)
class BindingRow(Counted):
    """The binding sweep for one task and wrench ``scale`` (times the reference level's
    wrench): the grasps measured passing C0, C2 and all four constraints."""

    scale: float
    reference_level: str
    rates: dict[str, Rate]


@dataclass(frozen=True)
class GraspsAggregate:
    table_6_1: list[ConstraintCounts]
    table_6_6: list[ConstraintTimes]
    binding: list[BindingRow]


def _expected(records: Sequence[TrialRecord]) -> int | None:
    vals = [r.params.get("n_grasps") for r in records]
    ints = [v for v in vals if isinstance(v, int) and not isinstance(v, bool)]
    return max(ints) if ints else None


def _flags(g: GraspsResult) -> dict[str, bool]:
    c = {"C0": g.C0, "C1": g.C1, "C2": g.C2, "C3": g.C3}
    c["Kin"] = c["C1"] and c["C3"]
    c["Force"] = c["C0"] and c["C2"]
    c["All"] = c["Kin"] and c["Force"]
    return c


def _task_rows(task: str, recs: list[TrialRecord]) -> tuple[ConstraintCounts, ConstraintTimes,
                                                            list[BindingRow]]:
    tally = Tally.of(recs)
    results: list[GraspsResult] = [r.result for r in recs if r.result is not None]
    counts = dict.fromkeys(CONSTRAINTS, 0)
    times: dict[str, dict[str, list[float | None]]] = {c: {"success": [], "failure": []}
                                                       for c in TIMED}
    k: dict[float, dict[str, int]] = defaultdict(lambda: dict.fromkeys(("C0", "C2", "All"), 0))
    n: dict[float, int] = defaultdict(int)
    for g in results:
        f = _flags(g)
        for c, v in f.items():
            counts[c] += v
        for m, v in g.C0_by_model.items():
            counts[f"C0:{m}"] = counts.get(f"C0:{m}", 0) + v
        held = {"C0": g.C0, "C1C2": g.C1 and g.C2, "C3": g.C3}
        for c in TIMED:
            times[c]["success" if held[c] else "failure"].append(getattr(g.seconds, c))
        b = g.binding
        for j, scale in enumerate(b.scales):
            n[scale] += 1
            for c in ("C0", "C2", "All"):
                k[scale][c] += getattr(b, c)[j]
    expected = _expected(recs)
    ref = next((g.binding.reference_level for g in results), "")
    return (ConstraintCounts(task=task, tally=tally, measured=len(results), counts=counts,
                             expected=expected, missing=missing(recs, expected)),
            ConstraintTimes(task=task, tally=tally, seconds={
                c: {o: Spread.of(v) for o, v in d.items()} for c, d in times.items()}),
            [BindingRow(task=task, tally=tally, scale=s, reference_level=ref,
                        rates={c: Rate(k[s][c], n[s]) for c in ("C0", "C2", "All")})
             for s in sorted(n)])


class GraspsView(View):
    experiment = "grasps"
    title = "Table 6.1, Table 6.6 and the binding sweep"
    headline = True

    def aggregate(self, records: Sequence[TrialRecord]) -> GraspsAggregate:
        rows = [_task_rows(task, recs) for (task,), recs in
                group(records, lambda r: r.task).items()]
        return GraspsAggregate([r[0] for r in rows], [r[1] for r in rows],
                               [b for r in rows for b in r[2]])

    def expected(self, records: Sequence[TrialRecord]) -> int | None:
        return _expected(records)

    def tables(self, agg: GraspsAggregate) -> list[Table]:
        return [table_6_1(agg), table_6_6(agg), binding_table(agg)]

    def console(self, agg: GraspsAggregate) -> list[Table]:
        """Table 6.1 as counts, ours / the thesis's, and C0 by the thesis's eq. 4.1."""
        rows = []
        for r in agg.table_6_1:
            th = TABLE_6_1.counts.get(r.task.partition("@")[0], {})
            rows.append([r.task, str(r.measured),
                         *(f"{r.counts[c]} / {th.get(c, DASH)}" for c in CONSTRAINTS),
                         f"{r.counts.get('C0:one_pad', DASH)} / {th.get('C0', DASH)}"])
        return [Table("table_6_1_counts", "Table 6.1: grasps satisfying each constraint, ours "
                      f"(of the grasps measured) / thesis (of {TABLE_6_1.n})",
                      ["task", "grasps", *CONSTRAINTS, "C0 eq. 4.1"], rows)]

    def quantities(self, agg: GraspsAggregate) -> dict[tuple[str, str], Quantity]:
        q: dict[tuple[str, str], Quantity] = {}
        for r in agg.table_6_1:
            for c in CONSTRAINTS:
                q[(r.task, f"Table 6.1 {c}")] = Quantity(r.rate(c))
        for t in agg.table_6_6:
            for c in TIMED:
                for o in ("success", "failure"):
                    q[(t.task, f"Table 6.6 {c} {o} time")] = Quantity(t.seconds[c][o], "s")
        for b in agg.binding:
            for c, rate in b.rates.items():
                q[(f"{b.task} × {b.scale:g}", f"binding {c}")] = Quantity(rate)
        return q

    def figures(self, agg: GraspsAggregate) -> list[Chart]:
        out = []
        if any(r.seconds[c][o].n for r in agg.table_6_6 for c in TIMED
               for o in ("success", "failure")):
            out.append(Chart("fig_timing", "Table 6.6 as boxes: time to evaluate each grasp "
                             "constraint", fig_timing, agg))
        if agg.binding:
            out.append(Chart("fig_binding", "Binding sweep: grasps passing vs wrench scale",
                             fig_binding, agg))
        return out


def table_6_1(agg: GraspsAggregate) -> Table:
    """Table 6.1: grasps satisfying each constraint, ours (of the grasps measured, with the
    95 % Wilson interval) / the thesis's (of 500)."""
    rows, raw = [], []
    for o in agg.table_6_1:
        th = TABLE_6_1.counts.get(o.task.partition("@")[0])
        cells = [o.task, f"{o.measured} of {plural(o.n, 'trial')} / "
                 + (str(TABLE_6_1.n) if th else DASH)]
        r: dict[str, Any] = {"task": o.task}
        for c in [*CONSTRAINTS, "C0:one_pad"]:
            th_c = th["C0" if c == "C0:one_pad" else c] if th else None
            theirs = f"{th_c} ({pct(th_c / TABLE_6_1.n)} %)" if th_c is not None else DASH
            mine = fmt_rate(o.rate(c)) if c in o.counts else DASH
            cells.append(f"{mine} / {theirs}")
            if c in o.counts:
                r.update(rate_raw("C0_eq_4_1" if c == "C0:one_pad" else c, o.rate(c)))
            if c != "C0:one_pad":
                r[f"thesis_{c}"] = th_c
        bad = [f"{v} {name}" for v, name in ((o.tally.errors, "error"),
                                              (o.tally.timeouts, "timeout"),
                                              (o.n - o.measured - o.tally.unfinished,
                                               "without result"), (o.missing, "missing")) if v]
        cells.append(", ".join(bad) or "none")
        r.update(tally_raw(o.tally) | {"measured": o.measured, "expected": o.expected,
                                       "missing": o.missing,
                                       "thesis_n": TABLE_6_1.n if th else None})
        rows.append(cells)
        raw.append(r)
    notes = [MEASURED_NOTE, "Kin. = C1 ∩ C3, Force = C0 ∩ C2, All = all four. C0 is judged "
             "by the grasp model of the robot spec (gripper.friction_model); "
             "'C0 eq. 4.1' is C0 on the same grasps by the thesis's eq. 4.1 (N, one pad).",
             f"Thesis: {TABLE_6_1.source}."]
    return Table("table_6_1", "Table 6.1: grasps satisfying each constraint (ours / thesis)",
                 ["Task", "Grasps (ours / thesis)",
                  *[f"{_NAMES[c]} (ours / thesis)" for c in CONSTRAINTS],
                  "C0 eq. 4.1 (ours / thesis)", "Not measured"], rows, notes, raw)


def table_6_6(agg: GraspsAggregate) -> Table:
    """Table 6.6: time to evaluate C0, C1 and C2, C3, split by success and failure; median
    [quartiles] (n) / the thesis's time."""
    rows, raw = [], []
    for o in agg.table_6_6:
        th = TABLE_6_6.seconds.get(o.task.partition("@")[0], {})
        cells = [o.task]
        r: dict[str, Any] = {"task": o.task}
        for c in TIMED:
            for outcome in ("success", "failure"):
                s = o.seconds[c][outcome]
                theirs = th.get(c, {}).get(outcome) if th else None
                t_cell = (f"{theirs:.4f} s" if theirs is not None and theirs < 0.1 else
                          f"{theirs:.2f} s" if theirs is not None else "-" if th else DASH)
                cells.append(f"{fmt_spread(s, n=True)} / {t_cell}")
                r.update(spread_raw(f"{c}_{outcome}", s))
                r[f"{c}_{outcome}_thesis"] = theirs
        r.update(tally_raw(o.tally))
        rows.append(cells)
        raw.append(r)
    notes = ["Ours: median [quartiles] of the evaluation time (n = grasps) from the grasps "
             "trials' seconds; C1 and C2 succeed when both hold. " + MEASURED_NOTE,
             f"Thesis (after the slash; '-' = no trial): {TABLE_6_6.source}; the thesis does "
             "not say whether its times are means or medians."]
    cols = ["Task"] + [f"{_NAMES[c]} {o}" for c in TIMED for o in ("success", "failure")]
    return Table("table_6_6", "Table 6.6: time to evaluate each grasp constraint (ours / thesis)",
                 cols, rows, notes, raw)


def binding_table(agg: GraspsAggregate) -> Table:
    """The binding sweep: grasps passing C0, C2 and all four constraints as the task wrench
    is scaled."""
    rows, raw = [], []
    for b in agg.binding:
        rows.append([b.task, f"{b.scale:g} × {b.reference_level or '?'}",
                     *[fmt_rate(b.rates[c]) for c in ("C0", "C2", "All")]])
        raw.append({"task": b.task, "scale": b.scale, "reference_level": b.reference_level,
                    **{k: v for c in ("C0", "C2", "All") for k, v in
                       rate_raw(c, b.rates[c]).items()}, **tally_raw(b.tally)})
    notes = ["Scale: the task wrench is the reference level's times the scale. " + MEASURED_NOTE]
    return Table("binding", "Binding sweep: grasps passing C0, C2 and All vs wrench scale",
                 ["Task", "Wrench", "C0", "C2", "All"], rows, notes, raw)


_OUTCOME_COLOURS = {"success": COLOURS[2], "failure": COLOURS[3]}
_RATE_COLOURS = {"C0": COLOURS[0], "C2": COLOURS[1], "All": "#2f2f2f"}


def fig_timing(agg: GraspsAggregate) -> Figure:
    """Table 6.6 as boxes: per task, constraint and outcome, the evaluation time (median,
    quartiles, whiskers to the extremes; log axis); the thesis's times as black crosses."""
    rows = [r for r in agg.table_6_6 if any(r.seconds[c][o].n for c in TIMED
                                            for o in ("success", "failure"))]
    fig, axes = grid(len(rows))
    for ax, r in zip(axes, rows, strict=True):
        th = TABLE_6_6.seconds.get(r.task.partition("@")[0], {})
        labelled = False
        for k, c in enumerate(TIMED):
            for j, outcome in enumerate(("success", "failure")):
                x = 3 * k + j
                s = r.seconds[c][outcome]
                if s.n:
                    ax.bxp([{"med": s.median, "q1": s.q1, "q3": s.q3, "whislo": s.lo,
                             "whishi": s.hi, "fliers": []}], positions=[x], widths=0.35,
                           patch_artist=True, manage_ticks=False,
                           boxprops={"facecolor": _OUTCOME_COLOURS[outcome], "alpha": 0.75},
                           medianprops={"color": "black"})
                    ax.text(x, s.hi or s.median or 0.0, f"n={s.n}", ha="center", va="bottom",
                            fontsize=6.5)
                t = th.get(c, {}).get(outcome)
                if t is not None:
                    ax.plot([x], [t], marker="x", color="black", ms=7, linestyle="none",
                            label=None if labelled else "thesis")
                    labelled = True
        log_seconds(ax)
        ax.set_xticks([3 * k + 0.5 for k in range(len(TIMED))], ["C0", "C1 and C2", "C3"])
        ax.set_xlim(-0.8, 3 * len(TIMED) - 1.2)
        ax.set_ylabel("time")
        ax.set_title(f"{r.task} (green success, red failure)", fontsize=10)
        ax.grid(axis="y", alpha=0.3, which="both")
        if labelled:
            ax.legend(fontsize=7, loc="lower right")
    fig.suptitle("Table 6.6: time to evaluate each grasp constraint", fontsize=11)
    return fig


def fig_binding(agg: GraspsAggregate) -> Figure:
    """The binding sweep: per task, the fraction of grasps passing C0, C2 and All against the
    wrench scale, with 95 % Wilson bands; a log axis that is linear below the smallest
    positive scale, so a scale of 0 has its place."""
    tasks = ordered_tasks(r.task for r in agg.binding)
    fig, axes = grid(len(tasks))
    for ax, task in zip(axes, tasks, strict=True):
        rs = sorted((r for r in agg.binding if r.task == task), key=lambda r: r.scale)
        xs = [r.scale for r in rs]
        for c in ("C0", "C2", "All"):
            ps = [float("nan") if r.rates[c].p is None else r.rates[c].p for r in rs]
            colour = _RATE_COLOURS[c]
            ax.fill_between(xs, [r.rates[c].interval[0] for r in rs],
                            [r.rates[c].interval[1] for r in rs], color=colour, alpha=0.15,
                            linewidth=0)
            ax.plot(xs, ps, marker="o", ms=3, color=colour, label=c)
        positive = [x for x in xs if x > 0]
        if positive and min(xs) <= 0:
            ax.set_xscale("symlog", linthresh=min(positive), linscale=0.5)
        elif positive:
            ax.set_xscale("log")
        ax.set_xticks(xs, [f"{x:g}" for x in xs])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_ylim(-0.02, 1.02)
        ref = rs[0].reference_level or "reference"
        ax.set_xlabel(f"wrench scale (× {ref}; linear below {min(positive):g})"
                      if positive and min(xs) <= 0 else f"wrench scale (× {ref})")
        ax.set_ylabel("fraction of grasps passing")
        ax.set_title(f"{task} ({plural(rs[0].rates['All'].n, 'grasp')})", fontsize=10)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Binding sweep (95 % Wilson bands)", fontsize=11)
    return fig


VIEW = GraspsView()
