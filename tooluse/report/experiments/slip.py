"""The ``slip`` records as each grasp model's confusion table against slip in friction-contact
simulation (per task and over all tasks, and which model it makes best), and as a scatter of
every hold: the model's value against how far the tool turned in the hand."""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from tooluse.bench.record import TrialRecord
from tooluse.bench.slip import SlipResult
from tooluse.report.fmt import DASH, fmt_rate, rate_raw, tally_cell, tally_raw
from tooluse.report.plot import COLOURS, margins
from tooluse.report.rows import Counted, Rate, Tally, group
from tooluse.report.table import Table
from tooluse.report.view import Chart, Quantity, View

__all__ = ["VALUE_FLOOR", "VIEW", "SlipAggregate", "SlipHold", "SlipRow", "best_grasp_model"]

MODEL_NAMES = {"one_pad": "eq. 4.1 (N, thesis)", "two_pads": "eq. 4.1 with 2N (two pads)",
               "soft_fingers": "soft fingers (all six components)"}
VALUE_FLOOR = 1e-6
"""Limit-surface values below this are drawn at it (a log axis has no 0)."""
SLIP_FLOOR_DEG = 1e-3
"""Rotations below this (degrees) are drawn at it."""


@dataclass(frozen=True, kw_only=True)
class SlipRow(Counted):
    """One grasp model's confusion table on one task (``task`` ``"all"``: every task): of the
    holds (a grasp under one wrench level), how many the model called stable and held in
    friction contact (``stable_held``), stable but slipped (``stable_slipped``, the dangerous
    error: a plan it accepts slips), slips but held (``slips_held``, conservative) and slips
    and slipped (``slips_slipped``)."""

    model: str
    stable_held: int
    stable_slipped: int
    slips_held: int
    slips_slipped: int

    @property
    def holds(self) -> int:
        return self.stable_held + self.stable_slipped + self.slips_held + self.slips_slipped

    @property
    def accuracy(self) -> Rate:
        return Rate(self.stable_held + self.slips_slipped, self.holds)


@dataclass(frozen=True)
class SlipHold:
    """One hold: a grasp of ``task`` under wrench ``level``, every model's limit-surface
    ``values`` (< 1: stable), how far the tool moved in the hand (mm, degrees), and whether
    that is a slip."""

    task: str
    level: str
    values: dict[str, float]
    slip_mm: float
    slip_deg: float
    slipped: bool


@dataclass(frozen=True)
class SlipAggregate:
    rows: list[SlipRow]
    holds: list[SlipHold]
    slip_mm: float | None
    slip_deg: float | None


def best_grasp_model(rows: Sequence[SlipRow]) -> str | None:
    """The model whose confusion table over all tasks is best: the fewest holds called stable
    that slipped (a plan it accepts would slip), then the most holds judged right; None
    without holds."""
    pooled = [r for r in rows if r.task == "all" and r.holds]
    if not pooled:
        return None
    return min(pooled, key=lambda r: (r.stable_slipped, -(r.stable_held + r.slips_slipped))
               ).model


class SlipView(View):
    experiment = "slip"
    title = "Grasp models"

    def aggregate(self, records: Sequence[TrialRecord]) -> SlipAggregate:
        cells: dict[tuple[str, str], Counter[tuple[bool, bool]]] = defaultdict(Counter)
        models: list[str] = []
        holds = []
        for r in records:
            res: SlipResult | None = r.result if r.status == "ok" else None
            for level, h in (res.levels if res is not None else {}).items():
                holds.append(SlipHold(r.task, level, h.values, h.slip_mm, h.slip_deg, h.slipped))
                for model, stable in h.predicted_stable.items():
                    models += [model] if model not in models else []
                    for task in (r.task, "all"):
                        cells[(task, model)][(stable, h.slipped)] += 1
        by_task = group(records, lambda r: r.task)
        rows = []
        for task in [*(t for (t,) in by_task), "all"] if records else []:
            tally = Tally.of(records if task == "all" else by_task[(task,)])
            for model in models:
                c = cells[(task, model)]
                rows.append(SlipRow(task=task, tally=tally, model=model,
                                    stable_held=c[(True, False)], stable_slipped=c[(True, True)],
                                    slips_held=c[(False, False)],
                                    slips_slipped=c[(False, True)]))

        def param(name: str) -> float | None:
            return next((float(r.params[name]) for r in records if name in r.params), None)

        return SlipAggregate(rows, holds, param("slip_mm"), param("slip_deg"))

    def tables(self, agg: SlipAggregate) -> list[Table]:
        rows, raw = [], []
        for r in agg.rows:
            rows.append([r.task, MODEL_NAMES.get(r.model, r.model), str(r.stable_held),
                         str(r.stable_slipped), str(r.slips_held), str(r.slips_slipped),
                         fmt_rate(r.accuracy, ci=r.task == "all"), tally_cell(r.tally)])
            raw.append({"task": r.task, "model": r.model, "stable_held": r.stable_held,
                        "stable_slipped": r.stable_slipped, "slips_held": r.slips_held,
                        "slips_slipped": r.slips_slipped, **rate_raw("accuracy", r.accuracy),
                        **tally_raw(r.tally)})
        notes = ["Each trial: a grasp sampled from the task's grasp set, held by the pads in "
                 "friction contact at the action's first waypoint (an IK solution of it) under "
                 "each wrench level of the task (its weight and the task wrench); slipped: the "
                 f"tool moved more than {_g(agg.slip_mm)} mm or {_g(agg.slip_deg)} degrees in "
                 "the hand. Each model judges the same wrench at the same configuration (value "
                 "< 1: stable). One count per grasp and level."]
        best = best_grasp_model(agg.rows)
        if best is not None:
            notes.append(f"Best by this table (fewest called stable that slipped, then most "
                         f"right): {MODEL_NAMES.get(best, best)} ({best}).")
        return [Table("slip", "Grasp models against friction-contact simulation (confusion "
                      "tables)", ["Task", "Model", "Stable, held", "Stable, slipped",
                                  "Slips, held", "Slips, slipped", "Right", "Trials"],
                      rows, notes, raw)]

    def quantities(self, agg: SlipAggregate) -> dict[tuple[str, str], Quantity]:
        q: dict[tuple[str, str], Quantity] = {}
        for r in agg.rows:
            q[(f"{r.task} {r.model}", "right")] = Quantity(r.accuracy)
            q[(f"{r.task} {r.model}", "called stable, slipped")] = Quantity(
                Rate(r.stable_slipped, r.holds))
        return q

    def figures(self, agg: SlipAggregate) -> list[Chart]:
        return [Chart("fig_slip", "Grasp models against friction-contact slip",
                      fig_slip, agg)] if agg.holds else []


def _g(x: float | None) -> str:
    return DASH if x is None else f"{x:g}"


_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
_HELD, _SLIPPED = COLOURS[2], COLOURS[3]


def fig_slip(agg: SlipAggregate) -> Figure:
    """Per grasp model, the limit-surface value (log x; < 1 predicted stable) against the
    rotation of the tool in the hand measured in friction contact (log y), one point per grasp
    and wrench level: the marker is the task, the colour whether the hold slipped (green held,
    red slipped). The value 1 and the slip threshold are drawn, so the four quadrants are the
    confusion table's cells; values below :data:`VALUE_FLOOR` and rotations below
    :data:`SLIP_FLOOR_DEG` are drawn on those floors (grey bands)."""
    holds = agg.holds
    models = list(dict.fromkeys(m for h in holds for m in h.values))
    tasks = list(dict.fromkeys(h.task for h in holds))
    fig = Figure(figsize=(4.4 * len(models), 4.6))  # one row: the models side by side
    axes = fig.subplots(1, len(models), squeeze=False).ravel().tolist()
    margins(fig, bottom=1.4)
    for ax, model in zip(axes, models, strict=True):
        for k, task in enumerate(tasks):
            for slipped, colour in ((False, _HELD), (True, _SLIPPED)):
                pts = [(max(h.values[model], VALUE_FLOOR), max(h.slip_deg, SLIP_FLOOR_DEG))
                       for h in holds if h.task == task and h.slipped is slipped
                       and model in h.values]
                if pts:
                    xs, ys = zip(*pts, strict=True)
                    ax.scatter(xs, ys, s=14, marker=_MARKERS[k % len(_MARKERS)], color=colour,
                               alpha=0.7, linewidths=0)
        ax.axvline(1.0, color="black", lw=0.8)
        if agg.slip_deg is not None:
            ax.axhline(agg.slip_deg, color="black", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axvspan(VALUE_FLOOR / 2, VALUE_FLOOR * 1.5, color="grey", alpha=0.12, lw=0)
        ax.axhspan(SLIP_FLOOR_DEG / 1.5, SLIP_FLOOR_DEG * 1.5, color="grey", alpha=0.12, lw=0)
        ax.set_xlabel(f"{model}: limit-surface value (< 1 stable;\nbelow {VALUE_FLOOR:g} drawn "
                      f"at {VALUE_FLOOR:g})", fontsize=8)
        ax.set_ylabel(f"tool rotation in the hand, degrees\n(below {SLIP_FLOOR_DEG:g} drawn at "
                      f"{SLIP_FLOOR_DEG:g})", fontsize=8)
        row = next((r for r in agg.rows if r.task == "all" and r.model == model), None)
        if row is not None:
            ax.set_title(f"{model}\ncalled stable, slipped: {row.stable_slipped}; "
                         f"called slipping, held: {row.slips_held}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    handles = [Line2D([], [], ls="none", marker=_MARKERS[k % len(_MARKERS)], color="#555555",
                      label=t) for k, t in enumerate(tasks)]
    handles += [Line2D([], [], ls="none", marker="o", color=_HELD, label="held"),
                Line2D([], [], ls="none", marker="o", color=_SLIPPED, label="slipped")]
    fig.legend(handles=handles, loc="lower center", ncols=len(handles), fontsize=8,
               title="marker: the task; colour: whether the hold slipped", title_fontsize=8,
               frameon=False)
    fig.suptitle("Grasp models against friction-contact simulation (one point per grasp "
                 "and wrench level; a slip: > 2 mm or > 2°, dashed: 2°)", fontsize=11)
    return fig


VIEW = SlipView()
