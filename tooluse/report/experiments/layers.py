"""The ``layers`` records as Table 6.3 (IK solutions per layer passing the torque check, per
wrench level) beside the thesis's knife_cutting numbers, and as curves."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from matplotlib.figure import Figure

from tooluse.bench.layers import LayersResult
from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import fmt_mean, mean_raw, plural, tally_cell
from tooluse.report.plot import COLOURS, grid
from tooluse.report.rows import Counted, MeanStd, Tally, group
from tooluse.report.table import Table
from tooluse.report.thesis import TABLE_6_3
from tooluse.report.view import Chart, Quantity, View

__all__ = ["VIEW", "LayerStats"]

_LEVEL_ORDER = ("none", "easy", "hard")
_LEVEL_COLOURS = {"none": COLOURS[0], "easy": COLOURS[2], "hard": COLOURS[3]}


@dataclass(frozen=True, kw_only=True)
class LayerStats(Counted):
    """Table 6.3 for one task: per wrench level, the mean and std over ``measured`` (G, T)
    pairs of the IK solutions per layer (waypoint) that pass the torque check;
    ``ik_solutions`` those found per layer before it; ``solutions_per_layer`` the cap."""

    measured: int
    levels: list[str]
    waypoints: int
    passing: dict[str, list[MeanStd]]
    ik_solutions: list[MeanStd]
    solutions_per_layer: int | None = None


def _level_key(level: str) -> tuple[int, str]:
    low = level.lower()
    return (_LEVEL_ORDER.index(low) if low in _LEVEL_ORDER else len(_LEVEL_ORDER), low)


def _column(lists: list[list[int]], j: int) -> MeanStd:
    return MeanStd.of(float(v[j]) for v in lists if j < len(v))


def _stats(task: str, recs: list[TrialRecord]) -> LayerStats:
    good: list[LayersResult] = [r.result for r in recs if r.result is not None]
    levels = sorted({lv for g in good for lv in g.passing}, key=_level_key)
    width = max([len(v) for g in good for v in g.passing.values()]
                + [len(g.ik_solutions) for g in good] + [0])
    caps = [r.params.get("ik_solutions_per_layer") for r in recs]
    return LayerStats(task=task, tally=Tally.of(recs), measured=len(good), levels=levels,
                      waypoints=width,
                      passing={lv: [_column([g.passing[lv] for g in good if lv in g.passing], j)
                                    for j in range(width)] for lv in levels},
                      ik_solutions=[_column([g.ik_solutions for g in good], j)
                                    for j in range(width)],
                      solutions_per_layer=max((c for c in caps if isinstance(c, int)),
                                              default=None))


class LayersView(View):
    experiment = "layers"
    title = "Table 6.3"

    def aggregate(self, records: Sequence[TrialRecord]) -> list[LayerStats]:
        return [_stats(task, recs) for (task,), recs in group(records, lambda r: r.task).items()]

    def tables(self, agg: list[LayerStats]) -> list[Table]:
        return [_table(o) for o in agg]

    def quantities(self, agg: list[LayerStats]) -> dict[tuple[str, str], Quantity]:
        return {(f"{r.task} {lv}", f"w{j}"): Quantity(m) for r in agg for lv in r.levels
                for j, m in enumerate(r.passing[lv])}

    def figures(self, agg: list[LayerStats]) -> list[Chart]:
        return [Chart("fig_layers", "Table 6.3 as curves: IK solutions per layer by wrench "
                      "level", fig_layers, agg)] if agg else []


def _table(o: LayerStats) -> Table:
    """Table 6.3 for one task: per wrench level, the mean ± std IK solutions per layer passing
    the torque check, ``ours / thesis`` where the thesis has the layer."""
    thesis = TABLE_6_3.levels if o.task == TABLE_6_3.task else {}
    width = max([o.waypoints] + [len(v) for v in thesis.values()])
    levels = [*o.levels, *(lv for lv in thesis if lv not in o.levels)]
    rows, raw = [], []
    for lv in levels:
        mine, th = o.passing.get(lv, []), thesis.get(lv, ())
        cells, r = [lv], {"task": o.task, "level": lv}
        for j in range(width):
            m = mine[j] if j < len(mine) else MeanStd(n=0)
            cells.append(fmt_mean(m) + (f" / {th[j]:.2f}" if j < len(th) else ""))
            r.update(mean_raw(f"w{j}", m))
            r[f"w{j}_thesis"] = th[j] if j < len(th) else None
        rows.append(cells)
        raw.append(r)
    if o.ik_solutions:
        found = [o.ik_solutions[j] if j < len(o.ik_solutions) else MeanStd(n=0)
                 for j in range(width)]
        rows.append(["IK solutions found", *(fmt_mean(m) for m in found)])
        raw.append({"task": o.task, "level": "(found)",
                    **{k: v for j, m in enumerate(found) for k, v in mean_raw(f"w{j}",
                                                                              m).items()}})
    cap = o.solutions_per_layer
    notes = [f"Ours: {o.measured} (G, T) pairs measured of {tally_cell(o.tally)}; up to "
             f"{cap if cap is not None else '?'} IK solutions per layer; mean ± sample std "
             "over the pairs.",
             f"Thesis (after the slash): {TABLE_6_3.source}; no spread given." if thesis else
             "The thesis gives Table 6.3 for knife_cutting only."]
    return Table(f"table_6_3_{o.task}",
                 f"Table 6.3: IK solutions per layer passing the torque check, {o.task}",
                 ["Wrench level", *[f"w{j}" for j in range(width)]], rows, notes, raw)


def fig_layers(agg: list[LayerStats]) -> Figure:
    """Per task, the mean ± std IK solutions per layer passing the torque check at each
    wrench level, those found before it (grey, dashed) and the thesis's knife_cutting numbers
    (open diamonds)."""
    fig, axes = grid(len(agg))
    for ax, r in zip(axes, agg, strict=True):
        xs = list(range(r.waypoints))
        found = [math.nan if m.mean is None else m.mean for m in r.ik_solutions]
        if any(not math.isnan(v) for v in found):
            ax.plot(xs, found, "--", color="grey", lw=2.5, alpha=0.5, zorder=0,
                    label="found (before the torque check)")
        cap = r.solutions_per_layer
        for i, lv in enumerate(r.levels):
            ms = r.passing[lv]
            dx = (i - (len(r.levels) - 1) / 2) * 0.12  # so equal curves stay visible
            mean = [math.nan if m.mean is None else m.mean for m in ms]
            std = [0.0 if m.std is None else m.std for m in ms]
            low = [min(s, m) for m, s in zip(mean, std, strict=True)]  # within [0, cap]
            high = [min(s, (cap or math.inf) - m) for m, s in zip(mean, std, strict=True)]
            ax.errorbar([x + dx for x in xs], mean, yerr=[low, high], marker="o", ms=3,
                        capsize=2, color=_LEVEL_COLOURS.get(lv.lower()), label=f"{lv} (± std)")
            if r.task == TABLE_6_3.task and lv.lower() in TABLE_6_3.levels:
                th = TABLE_6_3.levels[lv.lower()]
                ax.plot([j + dx for j in range(len(th))], th, linestyle="none", marker="D",
                        mfc="none", ms=6, color=_LEVEL_COLOURS.get(lv.lower()),
                        label=f"{lv} (thesis)")
        ax.set_ylim(0, (cap or max([m.mean or 0 for m in r.ik_solutions] + [1])) * 1.08)
        ax.set_xlabel("layer (waypoint)")
        ax.set_ylabel("IK solutions")
        ax.set_title(f"{r.task} ({r.measured} of {plural(r.n, 'trial')})", fontsize=10)
        ax.legend(fontsize=7, ncols=2)
        ax.grid(alpha=0.3)
    fig.suptitle("Table 6.3: IK solutions per layer passing the torque check", fontsize=11)
    return fig


VIEW = LayersView()
