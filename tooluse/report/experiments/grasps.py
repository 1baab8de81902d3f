"""The ``grasps`` records as Table 6.1 (grasps satisfying each constraint) at every level and
under both load models, Table 6.6 (the time to evaluate each) and the critical load scales
(how far each grasp's C0, C2 and all four hold), beside the thesis's numbers; figures: Table
6.6 as boxes, the binding curves (the fraction of grasps holding at every load scale).

Why one module over 400 lines: its four tables and two figures are views of one aggregate of
one experiment's records (the slice of the catalogue), which a split would scatter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.figure import Figure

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
    "LOADS",
    "SCALED",
    "TIMED",
    "VIEW",
    "ConstraintCounts",
    "ConstraintTimes",
    "GraspsAggregate",
    "ScaleRow",
]

CONSTRAINTS = ("C0", "C1", "C2", "C3", "Kin", "Force", "All")
TIMED = ("C0", "C1C2", "C3")
SCALED = ("C0", "C2", "joint", "All")
LOADS = ("statics", "thesis")
_NAMES = {"C0": "C0", "C1": "C1", "C2": "C2", "C3": "C3", "Kin": "Kin.", "Force": "Force",
          "All": "All", "C1C2": "C1 and C2", "joint": "C0 and C2 jointly"}
_LOAD_NAMES = {"statics": "statics (the part reacts)", "thesis": "thesis (all on the hand)"}


@dataclass(frozen=True, kw_only=True)
class ConstraintCounts(Counted):
    """Table 6.1 for one task, load model and level: of ``measured`` grasps, how many satisfy
    each of C0..C3, Kin = C1 ∩ C3, Force = C0 ∩ C2 and All, and ``C0:one_pad`` C0 by the
    thesis's eq. 4.1; C0 and C2 read off the critical load scales (``s* >= scale``), C1 and C3
    the verdicts. ``expected`` grasps (params ``n_grasps``), ``missing`` expected indices
    without a record."""

    loads: str
    level: str
    scale: float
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
class ScaleRow(Counted):
    """The critical load scales of one task's grasps under one load model: per constraint
    (:data:`SCALED`) the values ``s*`` (x the reference level's work, one per grasp), their
    spread, and the levels' scales (``level_scales``)."""

    loads: str
    reference_level: str
    values: dict[str, list[float]]
    level_scales: dict[str, float]

    def spread(self, c: str) -> Spread:
        return Spread.of(self.values[c])

    def holding(self, c: str, s: float) -> Rate:
        """The grasps whose ``c`` holds ``s`` x the reference work."""
        v = self.values[c]
        return Rate(sum(x >= s for x in v), len(v))


@dataclass(frozen=True)
class GraspsAggregate:
    table_6_1: list[ConstraintCounts]
    table_6_6: list[ConstraintTimes]
    scales: list[ScaleRow]

    def at(self, loads: str, level: str | None = None) -> list[ConstraintCounts]:
        """Table 6.1's rows under ``loads`` at ``level`` (default: each task's reference)."""
        return [r for r in self.table_6_1 if r.loads == loads and (
            r.level == level if level else r.scale == 1.0)]


def _expected(records: Sequence[TrialRecord]) -> int | None:
    vals = [r.params.get("n_grasps") for r in records]
    ints = [v for v in vals if isinstance(v, int) and not isinstance(v, bool)]
    return max(ints) if ints else None


def _flags(g: GraspsResult, loads: str, scale: float) -> dict[str, bool]:
    s = g.scales[loads]  # type: ignore[index]
    c = {"C0": scale <= s.C0, "C1": g.C1, "C2": scale <= s.C2, "C3": g.C3}
    c["Kin"] = c["C1"] and c["C3"]
    c["Force"] = c["C0"] and c["C2"]
    c["All"] = c["Kin"] and c["Force"]
    c["C0:one_pad"] = g.C0_scale_by_model.get("one_pad", 0.0) >= scale
    return c


def _task_rows(task: str, recs: list[TrialRecord]
               ) -> tuple[list[ConstraintCounts], ConstraintTimes, list[ScaleRow]]:
    tally = Tally.of(recs)
    results: list[GraspsResult] = [r.result for r in recs if r.result is not None]
    times: dict[str, dict[str, list[float | None]]] = {c: {"success": [], "failure": []}
                                                       for c in TIMED}
    for g in results:
        held = {"C0": g.C0, "C1C2": g.C1 and g.C2, "C3": g.C3}
        for c in TIMED:
            times[c]["success" if held[c] else "failure"].append(getattr(g.seconds, c))
    expected = _expected(recs)
    ref = next((g.reference_level for g in results), "")
    levels = next((g.level_scales for g in results), {})
    counts = []
    for loads in LOADS:
        for level, scale in levels.items():
            k: dict[str, int] = {}
            for g in results:
                for c, v in _flags(g, loads, scale).items():
                    k[c] = k.get(c, 0) + v
            counts.append(ConstraintCounts(task=task, tally=tally, loads=loads, level=level,
                                           scale=scale, measured=len(results), counts=k,
                                           expected=expected,
                                           missing=missing(recs, expected)))
    rows = [ScaleRow(task=task, tally=tally, loads=loads, reference_level=ref,
                     values={c: [getattr(g.scales[loads], c) for g in results]  # type: ignore[index]
                             for c in SCALED}, level_scales=levels) for loads in LOADS]
    return (counts, ConstraintTimes(task=task, tally=tally, seconds={
        c: {o: Spread.of(v) for o, v in d.items()} for c, d in times.items()}), rows)


class GraspsView(View):
    experiment = "grasps"
    title = "Table 6.1, Table 6.6 and the critical load scales"
    headline = True

    def aggregate(self, records: Sequence[TrialRecord]) -> GraspsAggregate:
        rows = [_task_rows(task, recs) for (task,), recs in
                group(records, lambda r: r.task).items()]
        return GraspsAggregate([c for r in rows for c in r[0]], [r[1] for r in rows],
                               [s for r in rows for s in r[2]])

    def expected(self, records: Sequence[TrialRecord]) -> int | None:
        return _expected(records)

    def tables(self, agg: GraspsAggregate) -> list[Table]:
        return [table_6_1(agg), table_6_1_levels(agg), table_6_6(agg), scales_table(agg)]

    def console(self, agg: GraspsAggregate) -> list[Table]:
        """Table 6.1 as counts at the reference level, ours (statics / thesis's loads) / the
        thesis's, and C0 by the thesis's eq. 4.1."""
        rows = []
        thesis = {r.task: r for r in agg.at("thesis")}
        for r in agg.at("statics"):
            th = TABLE_6_1.counts.get(r.task.partition("@")[0], {})
            t = thesis.get(r.task)
            rows.append([r.task, str(r.measured),
                         *(f"{r.counts[c]} / {t.counts[c] if t else DASH} / "
                           f"{th.get(c, DASH)}" for c in CONSTRAINTS),
                         f"{t.counts.get('C0:one_pad', DASH) if t else DASH} / "
                         f"{th.get('C0', DASH)}"])
        return [Table("table_6_1_counts", "Table 6.1: grasps satisfying each constraint, ours "
                      "by statics / ours with the thesis's loads / thesis (of "
                      f"{TABLE_6_1.n})", ["task", "grasps", *CONSTRAINTS, "C0 eq. 4.1"], rows)]

    def quantities(self, agg: GraspsAggregate) -> dict[tuple[str, str], Quantity]:
        q: dict[tuple[str, str], Quantity] = {}
        for r in agg.table_6_1:
            at = "" if r.loads == "statics" and r.scale == 1.0 else f" ({r.loads}, {r.level})"
            for c in CONSTRAINTS:
                q[(r.task, f"Table 6.1 {c}{at}")] = Quantity(r.rate(c))
        for t in agg.table_6_6:
            for c in TIMED:
                for o in ("success", "failure"):
                    q[(t.task, f"Table 6.6 {c} {o} time")] = Quantity(t.seconds[c][o], "s")
        for s in agg.scales:
            for c in SCALED:
                q[(s.task, f"s* {c} ({s.loads})")] = Quantity(s.spread(c), "×")
        return q

    def figures(self, agg: GraspsAggregate) -> list[Chart]:
        out = []
        if any(r.seconds[c][o].n for r in agg.table_6_6 for c in TIMED
               for o in ("success", "failure")):
            out.append(Chart("fig_timing", "Table 6.6 as boxes: time to evaluate each grasp "
                             "constraint", fig_timing, agg))
        if any(s.values["C0"] for s in agg.scales):
            out.append(Chart("fig_binding", "Binding curves: the fraction of grasps holding "
                             "at every load scale", fig_binding, agg))
        return out


def table_6_1(agg: GraspsAggregate) -> Table:
    """Table 6.1 at the reference level (``hard``), by statics and with the thesis's loads:
    grasps satisfying each constraint, ours (of the grasps measured, with the 95 % Wilson
    interval) / the thesis's (of 500)."""
    rows, raw = [], []
    for o in sorted(agg.at("statics") + agg.at("thesis"), key=lambda r: (
            ordered_tasks(x.task for x in agg.table_6_1).index(r.task), LOADS.index(r.loads))):
        th = TABLE_6_1.counts.get(o.task.partition("@")[0])
        cells = [o.task, _LOAD_NAMES[o.loads], f"{o.measured} of {plural(o.n, 'trial')} / "
                 + (str(TABLE_6_1.n) if th else DASH)]
        r: dict[str, Any] = {"task": o.task, "loads": o.loads, "level": o.level}
        for c in [*CONSTRAINTS, "C0:one_pad"]:
            th_c = th["C0" if c == "C0:one_pad" else c] if th else None
            theirs = f"{th_c} ({pct(th_c / TABLE_6_1.n)} %)" if th_c is not None else DASH
            cells.append(f"{fmt_rate(o.rate(c))} / {theirs}")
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
    notes = [MEASURED_NOTE, "Kin. = C1 ∩ C3, Force = C0 ∩ C2, All = all four. C0 and C2 hold "
             "when the grasp's critical load scale s* (the force problem, for any of its tool "
             "poses) is at least 1 x the level's work wrench, under the robot's grasp model "
             "(gripper.friction_model); 'C0 eq. 4.1' is C0 on the same grasps by the "
             "thesis's eq. 4.1 (N, one pad) with the thesis's loads. Statics: the part "
             "supplies what the task's wrench.reaction allows and the hand the rest; thesis: "
             "the hand holds the whole wrench.",
             f"Thesis: {TABLE_6_1.source}."]
    return Table("table_6_1", "Table 6.1: grasps satisfying each constraint at the reference "
                 "level (ours / thesis)",
                 ["Task", "Loads", "Grasps (ours / thesis)",
                  *[f"{_NAMES[c]} (ours / thesis)" for c in CONSTRAINTS],
                  "C0 eq. 4.1 (ours / thesis)", "Not measured"], rows, notes, raw)


def table_6_1_levels(agg: GraspsAggregate) -> Table:
    """Table 6.1 at every level of each task whose work is a multiple of the reference's,
    read off the critical load scales: C0, C2, Force and All."""
    rows, raw = [], []
    cols = ("C0", "C2", "Force", "All", "C0:one_pad")
    for o in agg.table_6_1:
        rows.append([o.task, _LOAD_NAMES[o.loads], f"{o.level} ({o.scale:g} ×)",
                     *[fmt_rate(o.rate(c), ci=False) for c in cols]])
        raw.append({"task": o.task, "loads": o.loads, "level": o.level, "scale": o.scale,
                    **{k: v for c in cols for k, v in rate_raw(
                        "C0_eq_4_1" if c == "C0:one_pad" else c, o.rate(c)).items()}})
    notes = ["A level whose work wrench is c x the reference level's holds where s* >= c. "
             + MEASURED_NOTE]
    return Table("table_6_1_levels", "Table 6.1 at every level: grasps holding C0, C2, both "
                 "and all four", ["Task", "Loads", "Level", "C0", "C2", "Force", "All",
                                  "C0 eq. 4.1"], rows, notes, raw)


def scales_table(agg: GraspsAggregate) -> Table:
    """The critical load scales: per task and load model, the median [quartiles] of s* for
    C0, C2, jointly and all four."""
    rows, raw = [], []
    for s in agg.scales:
        rows.append([s.task, _LOAD_NAMES[s.loads], str(len(s.values["C0"])),
                     *[fmt_spread(s.spread(c), unit="×") for c in SCALED]])
        raw.append({"task": s.task, "loads": s.loads, "reference_level": s.reference_level,
                    **{k: v for c in SCALED for k, v in spread_raw(c, s.spread(c)).items()},
                    **tally_raw(s.tally)})
    notes = ["s*: the largest multiple of the reference level's work wrench the grasp holds "
             "(the best of its tool poses, the least over the waypoints; at most 100). "
             "Jointly: one distribution of the load between the part, the pads and the arm "
             "inside the pads' cones and the torque limits. All: jointly, where C1 and C3 "
             "hold (else 0). " + MEASURED_NOTE]
    return Table("scales", "Critical load scales s*: median [quartiles] over the grasps",
                 ["Task", "Loads", "Grasps", *[_NAMES[c] for c in SCALED]], rows, notes, raw)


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
    """The binding curves: per task, the fraction of grasps whose C0, C2 and All hold at load
    scale s (x the reference level's work), for every s: solid by statics, dashed with the
    thesis's loads; the levels' scales as dotted lines."""
    tasks = ordered_tasks(r.task for r in agg.scales)
    fig, axes = grid(len(tasks))
    s = np.geomspace(0.01, 100.0, 400)
    for ax, task in zip(axes, tasks, strict=True):
        rows = {r.loads: r for r in agg.scales if r.task == task}
        n = 0
        for loads, style in (("statics", "-"), ("thesis", "--")):
            r = rows.get(loads)
            if r is None:
                continue
            for c in ("C0", "C2", "All"):
                v = np.sort(np.asarray(r.values[c], dtype=float))
                n = len(v)
                if not n:
                    continue
                frac = 1.0 - np.searchsorted(v, s, side="left") / n
                ax.plot(s, frac, style, color=_RATE_COLOURS[c], lw=1.3,
                        label=f"{c}, {loads}")
        ref = next(iter(rows.values()))
        for level, x in ref.level_scales.items():
            if x > 0:
                ax.axvline(x, color="grey", lw=0.7, ls=":")
                ax.text(x, 1.03, level, fontsize=7, ha="center", color="grey")
        ax.set_xscale("log")
        ax.set_xlim(s[0], s[-1])
        ax.set_ylim(-0.02, 1.08)
        ax.set_xlabel(f"load scale s (× {ref.reference_level or 'reference'} work wrench)")
        ax.set_ylabel("fraction of grasps holding")
        ax.set_title(f"{task} ({plural(n, 'grasp')})", fontsize=10)
        ax.legend(fontsize=6, ncol=2, loc="lower left")
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Binding curves: grasps whose constraints hold at load scale s "
                 "(solid: statics; dashed: the thesis's loads)", fontsize=11)
    return fig


VIEW = GraspsView()
