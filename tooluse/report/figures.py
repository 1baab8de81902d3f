"""The report's figures (matplotlib's Agg canvas, no pyplot state; PNG at :data:`DPI`), from
:class:`~tooluse.report.aggregate.Aggregates`:

- :func:`fig_6_7`: Fig. 6.7, mean seconds per stage (sampling, action, paths) stacked per task
  and engine, the mean count written on each segment;
- :func:`fig_layers`: Table 6.3 as curves, IK solutions per layer passing the torque check by
  wrench level, one panel per task (the thesis's knife_cutting numbers as open markers);
- :func:`fig_timing`: Table 6.6 as boxes (quartiles, median, whiskers to the extremes), per
  task and constraint, success (green) beside failure (red), log time axis, the thesis's
  times as black crosses;
- :func:`fig_binding`: the fraction of grasps passing C0, C2 and All against the wrench scale
  with 95 % Wilson bands; a log axis that is linear below the smallest positive scale, so a
  scale of 0 has its place;
- :func:`fig_torque_model`: C2's predicted torques against the torques held in dynamics at
  the action waypoints of the ``validate`` plans, per task, as fractions of the limits;
- :func:`fig_slip`: each grasp model's limit-surface value against the slip measured in
  friction contact, one point per grasp and wrench level, the quadrants its confusion table.

Each writes ``<out_dir>/<key>.png`` atomically and returns its path, or returns None (writing
nothing) when the store has no records of its experiment.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

from tooluse.atomic import write_atomic
from tooluse.report.aggregate import CATEGORIES, TIMED, Aggregates, Spread
from tooluse.report.thesis import TABLE_6_3, TABLE_6_6

__all__ = [
    "DPI",
    "FIGURES",
    "all_figures",
    "fig_6_7",
    "fig_binding",
    "fig_layers",
    "fig_slip",
    "fig_timing",
    "fig_torque_model",
    "render_png",
]

DPI = 120
_CAT_COLOURS = {"sampling": "#4c72b0", "action": "#dd8452", "paths": "#55a868"}
_LEVEL_COLOURS = {"none": "#4c72b0", "easy": "#55a868", "hard": "#c44e52"}
_RATE_COLOURS = {"C0": "#4c72b0", "C2": "#dd8452", "All": "#2f2f2f"}
_OUTCOME_COLOURS = {"success": "#55a868", "failure": "#c44e52"}
_CAT_NAMES = {"sampling": "sampling (G, T)", "action": "action ξa", "paths": "paths ξg ξm ξp"}


def render_png(fig: Figure) -> bytes:
    """The figure as PNG bytes at :data:`DPI` (no timestamp in the metadata)."""
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


def _save(fig: Figure, out_dir: Path, key: str) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return write_atomic(out_dir / f"{key}.png", render_png(fig))


def _seconds_label(x: float, _pos: object = None) -> str:
    """A tick of a time axis in plain text (no mathtext: it is slow to lay out)."""
    if x <= 0:
        return "0"
    if x < 1e-3:
        return f"{x * 1e6:g} µs"
    if x < 1:
        return f"{x * 1e3:g} ms"
    return f"{x:g} s"


def _log_seconds(ax: Axes) -> None:
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10, numticks=12))
    ax.yaxis.set_major_formatter(FuncFormatter(_seconds_label))
    ax.yaxis.set_minor_locator(LogLocator(base=10, subs=(2.0, 5.0), numticks=12))
    ax.yaxis.set_minor_formatter(NullFormatter())


def _margins(fig: Figure, left: float = 1.0, right: float = 0.2, top: float = 0.75,
             bottom: float = 0.6, wspace: float = 0.85, hspace: float = 0.95) -> None:
    """Fixed margins in inches (constrained layout measures every tick label: slow)."""
    w, h = fig.get_size_inches()
    gs = fig.axes[0].get_gridspec() if fig.axes else None
    rows, cols = gs.get_geometry() if gs is not None else (1, 1)
    cell_w = (w - left - right - wspace * (cols - 1)) / cols
    cell_h = (h - top - bottom - hspace * (rows - 1)) / rows
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
                        wspace=wspace / cell_w, hspace=hspace / cell_h)


def _grid(n: int, width: float = 5.2, height: float = 3.6) -> tuple[Figure, list[Axes]]:
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(width * cols, height * rows))
    axes = fig.subplots(rows, cols, squeeze=False).ravel().tolist()
    for ax in axes[n:]:
        ax.set_visible(False)
    _margins(fig)
    return fig, axes[:n]


def fig_6_7(agg: Aggregates, out_dir: Path) -> Path | None:
    """Fig. 6.7: per task and engine, the mean seconds of each stage stacked, the mean count
    of the stage written on its segment; ``fig_6_7.png``."""
    rows = agg.solve
    if not rows:
        return None
    tasks = list(dict.fromkeys(r.task for r in rows))
    engines = list(dict.fromkeys(r.engine for r in rows))
    fig = Figure(figsize=(max(6.0, 1.9 * len(tasks) * max(1, len(engines)) ** 0.6), 4.6))
    ax = fig.subplots()
    _margins(fig, top=0.45, bottom=0.75 if len(tasks) > 1 else 0.5)
    width = 0.8 / len(engines)
    top = max(sum(r.seconds[c].mean or 0.0 for c in CATEGORIES) for r in rows) or 1.0
    ticks, labels = [], []
    for r in rows:
        x = tasks.index(r.task) + (engines.index(r.engine) - (len(engines) - 1) / 2) * width
        bottom = 0.0
        for c in CATEGORIES:
            h = r.seconds[c].mean or 0.0
            ax.bar(x, h, width * 0.92, bottom=bottom, color=_CAT_COLOURS[c],
                   edgecolor="white", linewidth=0.6,
                   label=_CAT_NAMES[c] if r is rows[0] else None)
            count = r.counts[c].mean
            if count is not None and h > 0:
                inside = h > 0.06 * top
                ax.text(x, bottom + h / 2 if inside else bottom + h, f"×{count:.3g}",
                        ha="center", va="center" if inside else "bottom", fontsize=7.5,
                        color="white" if inside else "black")
            bottom += h
        solved = f"{r.solved.k}/{r.solved.n}"
        ax.text(x, bottom + 0.01 * top, solved, ha="center", va="bottom", fontsize=7,
                color="#555555")
        ticks.append(x)
        labels.append(r.engine if len(tasks) == 1 else f"{r.engine}\n{r.task}")
    ax.set_xticks(ticks, labels, fontsize=7.5)
    ax.set_ylabel("mean time per trial (s)")
    ax.set_ylim(0, top * 1.3)  # room for the legend above the bars
    ax.set_title("Fig. 6.7: time to a complete plan by stage (× mean count; solved/trials "
                 "above)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left", ncols=3)
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, out_dir, "fig_6_7")


def fig_layers(agg: Aggregates, out_dir: Path) -> Path | None:
    """Table 6.3 as curves: per task, the mean ± std IK solutions per layer passing the torque
    check at each wrench level, and those found before it (grey, dashed); ``fig_layers.png``."""
    rows = agg.table_6_3
    if not rows:
        return None
    fig, axes = _grid(len(rows))
    for ax, r in zip(axes, rows, strict=True):
        xs = list(range(r.waypoints))
        found = [m.mean for m in r.ik_solutions]
        if any(v is not None for v in found):
            ax.plot(xs, [math.nan if v is None else v for v in found], "--", color="grey",
                    label="found")
        for i, lv in enumerate(r.levels):
            ms = r.passing[lv]
            dx = (i - (len(r.levels) - 1) / 2) * 0.08  # so equal curves stay visible
            ax.errorbar([x + dx for x in xs], [math.nan if m.mean is None else m.mean for m in ms],
                        yerr=[0.0 if m.std is None else m.std for m in ms], marker="o", ms=3,
                        capsize=2, color=_LEVEL_COLOURS.get(lv.lower()), label=lv)
            if r.task == TABLE_6_3.task and lv.lower() in TABLE_6_3.levels:
                th = TABLE_6_3.levels[lv.lower()]
                ax.plot(range(len(th)), th, linestyle="none", marker="D", mfc="none", ms=6,
                        color=_LEVEL_COLOURS.get(lv.lower()), label=f"{lv} (thesis)")
        cap = r.solutions_per_layer
        ax.set_ylim(0, (cap or max([m.mean or 0 for m in r.ik_solutions] + [1])) * 1.08)
        ax.set_xlabel("layer (waypoint)")
        ax.set_ylabel("IK solutions")
        ax.set_title(f"{r.task} ({r.measured} of {r.n} trials)", fontsize=10)
        ax.legend(fontsize=7, ncols=2)
        ax.grid(alpha=0.3)
    fig.suptitle("Table 6.3: IK solutions per layer passing the torque check", fontsize=11)
    return _save(fig, out_dir, "fig_layers")


def _box(ax: Axes, s: Spread, x: float, colour: str) -> None:
    ax.bxp([{"med": s.median, "q1": s.q1, "q3": s.q3, "whislo": s.lo, "whishi": s.hi,
             "fliers": []}], positions=[x], widths=0.35, patch_artist=True,
           boxprops={"facecolor": colour, "alpha": 0.75}, medianprops={"color": "black"},
           manage_ticks=False)
    ax.text(x, s.hi or s.median or 0.0, f"n={s.n}", ha="center", va="bottom", fontsize=6.5)


def fig_timing(agg: Aggregates, out_dir: Path) -> Path | None:
    """Table 6.6 as boxes: per task, constraint and outcome, the evaluation time (median,
    quartiles, extremes; log axis); the thesis's times as black crosses; ``fig_timing.png``."""
    rows = [r for r in agg.table_6_6 if any(r.seconds[c][o].n for c in TIMED
                                            for o in ("success", "failure"))]
    if not rows:
        return None
    fig, axes = _grid(len(rows))
    for ax, r in zip(axes, rows, strict=True):
        th = TABLE_6_6.seconds.get(r.task, {})
        labelled = False
        for k, c in enumerate(TIMED):
            for j, outcome in enumerate(("success", "failure")):
                x = 3 * k + j
                s = r.seconds[c][outcome]
                if s.n:
                    _box(ax, s, x, _OUTCOME_COLOURS[outcome])
                t = th.get(c, {}).get(outcome)
                if t is not None:
                    ax.plot([x], [t], marker="x", color="black", ms=7, linestyle="none",
                            label=None if labelled else "thesis")
                    labelled = True
        _log_seconds(ax)
        ax.set_xticks([3 * k + 0.5 for k in range(len(TIMED))],
                      ["C0", "C1 and C2", "C3"])
        ax.set_xlim(-0.8, 3 * len(TIMED) - 1.2)
        ax.set_ylabel("time")
        ax.set_title(f"{r.task} (green success, red failure)", fontsize=10)
        ax.grid(axis="y", alpha=0.3, which="both")
        if labelled:
            ax.legend(fontsize=7, loc="lower right")
    fig.suptitle("Table 6.6: time to evaluate each grasp constraint", fontsize=11)
    return _save(fig, out_dir, "fig_timing")


def fig_binding(agg: Aggregates, out_dir: Path) -> Path | None:
    """The binding sweep: per task, the fraction of grasps passing C0, C2 and All against the
    wrench scale, with 95 % Wilson bands; ``fig_binding.png``."""
    rows = agg.binding
    if not rows:
        return None
    tasks = list(dict.fromkeys(r.task for r in rows))
    fig, axes = _grid(len(tasks))
    for ax, task in zip(axes, tasks, strict=True):
        rs = sorted((r for r in rows if r.task == task), key=lambda r: r.scale)
        xs = [r.scale for r in rs]
        for c in ("C0", "C2", "All"):
            ps = [math.nan if r.rates[c].p is None else r.rates[c].p for r in rs]
            los = [r.rates[c].interval[0] for r in rs]
            his = [r.rates[c].interval[1] for r in rs]
            colour = _RATE_COLOURS[c]
            ax.fill_between(xs, los, his, color=colour, alpha=0.15, linewidth=0)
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
        ax.set_title(f"{task} ({rs[0].rates['All'].n} grasps)", fontsize=10)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Binding sweep (95 % Wilson bands)", fontsize=11)
    return _save(fig, out_dir, "fig_binding")


_TASK_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
_SLIP_FLOOR_DEG = 1e-3
"""Slips below this (degrees) are drawn at it (a log axis has no 0)."""


def fig_slip(agg: Aggregates, out_dir: Path) -> Path | None:
    """Per grasp model, the limit-surface value (log x; < 1 predicted stable) against the
    rotation of the tool in the hand measured in friction contact (log y), one point per grasp
    and wrench level, red where the hold slipped; the value 1 and the slip threshold drawn, so
    the four quadrants are the confusion table's cells; ``fig_slip.png``."""
    holds = agg.slip_holds
    if not holds:
        return None
    models = list(dict.fromkeys(m for h in holds for m in h.values))
    tasks = list(dict.fromkeys(h.task for h in holds))
    threshold = next((r.slip_deg for r in agg.slip if r.slip_deg is not None), None)
    fig = Figure(figsize=(4.4 * len(models), 3.9))  # one row: the models side by side
    axes = fig.subplots(1, len(models), squeeze=False).ravel().tolist()
    _margins(fig)
    for ax, model in zip(axes, models, strict=True):
        for k, task in enumerate(tasks):
            for slipped, colour in ((False, "#55a868"), (True, "#c44e52")):
                pts = [(max(h.values[model], 1e-6), max(h.slip_deg, _SLIP_FLOOR_DEG))
                       for h in holds if h.task == task and h.slipped is slipped
                       and model in h.values]
                if pts:
                    xs, ys = zip(*pts, strict=True)
                    ax.scatter(xs, ys, s=14, marker=_TASK_MARKERS[k % len(_TASK_MARKERS)],
                               color=colour, alpha=0.7, linewidths=0,
                               label=task if slipped is False else None)
        ax.axvline(1.0, color="black", lw=0.8)
        if threshold is not None:
            ax.axhline(threshold, color="black", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"{model}: limit-surface value (< 1 stable)")
        ax.set_ylabel("tool rotation in the hand, degrees")
        row = next((r for r in agg.slip if r.task == "all" and r.model == model), None)
        if row is not None:
            ax.set_title(f"{model}\n{row.stable_slipped} stable but slipped, "
                         f"{row.slips_held} slips but held", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7, title="task (red: slipped)", title_fontsize=7)
    fig.suptitle("Grasp models against friction-contact simulation (one point per grasp "
                 "and wrench level)", fontsize=11)
    return _save(fig, out_dir, "fig_slip")


def fig_torque_model(agg: Aggregates, out_dir: Path) -> Path | None:
    """Per task, every joint's torque held in dynamics against C2's prediction at the action
    waypoints of the ``validate`` plans (both / τ_lim, signed), the line of agreement, and the
    largest |held − predicted| / τ_lim in the title; ``fig_torque_model.png``."""
    rows = [t for t in agg.torque_points if t.joint]
    if not rows:
        return None
    fig, axes = _grid(len(rows), width=4.2, height=3.8)
    colours = ["#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3",
               "#8c8c8c", "#ccb974"]
    for ax, t in zip(axes, rows, strict=True):
        for k in sorted(set(t.joint)):
            xs = [p for j, p in zip(t.joint, t.predicted, strict=True) if j == k]
            ys = [h for j, h in zip(t.joint, t.held, strict=True) if j == k]
            ax.scatter(xs, ys, s=8, color=colours[k % len(colours)], alpha=0.6, linewidths=0,
                       label=f"joint {k + 1}")
        lo = min(min(t.predicted), min(t.held), -0.05)
        hi = max(max(t.predicted), max(t.held), 0.05)
        ax.plot([lo, hi], [lo, hi], color="black", lw=0.7)
        worst = max(abs(h - p) for p, h in zip(t.predicted, t.held, strict=True))
        ax.set_title(f"{t.task}\n{len(t.joint)} joint torques, max |error| "
                     f"{worst * 100:.3f} % of τ_lim", fontsize=9)
        ax.set_xlabel("predicted by C2's model, τ / τ_lim")
        ax.set_ylabel("held in dynamics, τ / τ_lim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6, ncol=2)
    fig.suptitle("Torque model against PyBullet's dynamics (quasi-static holds of the action "
                 "waypoints)", fontsize=11)
    return _save(fig, out_dir, "fig_torque_model")


FIGURES: dict[str, tuple[str, Callable[[Aggregates, Path], Path | None]]] = {
    "fig_6_7": ("Figure 6.7: time to a complete plan by stage", fig_6_7),
    "fig_layers": ("Table 6.3 as curves: IK solutions per layer by wrench level", fig_layers),
    "fig_timing": ("Table 6.6 as boxes: time to evaluate each grasp constraint", fig_timing),
    "fig_binding": ("Binding sweep: grasps passing vs wrench scale", fig_binding),
    "fig_slip": ("Grasp models against friction-contact slip", fig_slip),
    "fig_torque_model": ("Torque model against dynamics", fig_torque_model),
}
"""Every figure: key -> (title, function)."""


def all_figures(agg: Aggregates, out_dir: Path,
                keys: Sequence[str] | None = None) -> dict[str, Path | None]:
    """Write every figure (or those of ``keys``); key -> path written, None when skipped."""
    return {k: FIGURES[k][1](agg, out_dir) for k in (keys or FIGURES)}
