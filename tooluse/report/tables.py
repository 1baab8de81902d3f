"""The report's tables, from :class:`~tooluse.report.aggregate.Aggregates`: Tables 6.1, 6.3
and 6.6 beside the thesis's numbers, §6.3's collision-free paths, the binding sweep, the data
of Fig. 6.7, the IK, BiRRT and path-following benches, the trials by status and provenance.

Cells are for people: a median with its quartiles ``"0.41 s [0.30, 0.52]"``, a rate with its
95 % Wilson interval ``"45/50 (90 %, 95 % CI 79-96 %)"``, a mean with its standard deviation
``"8.70 ± 0.95"``; where the thesis has the number, ``"ours / thesis"``. Each table's ``raw``
rows carry the same numbers unformatted for the CSV.
"""

from __future__ import annotations

import json
import math
from typing import Any

from tooluse.report.aggregate import (
    CATEGORIES,
    CONSTRAINTS,
    TIMED,
    Aggregates,
    MeanStd,
    Rate,
    Spread,
    Tally,
    best_grasp_model,
    ordered_tasks,
)
from tooluse.report.table import Table
from tooluse.report.thesis import FIG_6_7, TABLE_6_1, TABLE_6_3, TABLE_6_6

__all__ = [
    "all_tables",
    "binding_table",
    "birrt_table",
    "fig_6_7_table",
    "fmt_mean",
    "fmt_num",
    "fmt_rate",
    "fmt_spread",
    "follow_table",
    "ik_table",
    "provenance_table",
    "slip_table",
    "table_6_1",
    "table_6_3",
    "table_6_6",
    "transit_table",
    "trials_table",
    "validate_table",
]

DASH = "—"
_CONSTRAINT_NAMES = {"C0": "C0", "C1": "C1", "C2": "C2", "C3": "C3", "Kin": "Kin.",
                     "Force": "Force", "All": "All", "C1C2": "C1 and C2"}
_MEASURED_NOTE = ("Counted over the grasps measured (trials ok or failed with the result "
                  "present); trials that raised or timed out are 'not measured' and listed, and "
                  "'missing' are grasp indices below params n_grasps with no record.")
_SUCCESS_NOTE = ("A trial that raised or timed out counts as not successful: rates are out of "
                 "all trials. Rates with their 95 % Wilson score interval; times as median "
                 "[quartiles] over the trials that reported them.")


# ----------------------------------------------------------------------------- formatting


def _decimals(ref: float) -> int:
    a = abs(ref)
    if a == 0 or not math.isfinite(a):
        return 2
    if a >= 100:
        return 0
    if a >= 1:
        return 2
    return max(2, 1 - math.floor(math.log10(a)))


def fmt_num(x: float | None, ref: float | None = None) -> str:
    """``x`` with two significant digits below 1 (``0.00021``), two decimals from 1 to 100
    (``12.48``), none above; the decimals of ``ref`` when given (so a median and its
    quartiles align). ``None`` is a dash."""
    if x is None:
        return DASH
    return f"{x:.{_decimals(x if ref is None else ref)}f}"


def fmt_spread(s: Spread, unit: str = "s", n: bool = False, scale: float = 1.0,
               decimals: int | None = None) -> str:
    """``"0.41 s [0.30, 0.52]"``: median [q1, q3] times ``scale`` in ``unit``; ``(n=..)``
    appended when ``n``; ``decimals`` fixed, else as :func:`fmt_num`. A dash when there are
    no values."""
    if s.n == 0 or s.median is None or s.q1 is None or s.q3 is None:
        return DASH + (" (n=0)" if n else "")
    med, q1, q3 = s.median * scale, s.q1 * scale, s.q3 * scale
    u = f" {unit}" if unit else ""
    if decimals is not None:
        text = f"{med:.{decimals}f}{u} [{q1:.{decimals}f}, {q3:.{decimals}f}]"
    else:
        text = f"{fmt_num(med)}{u} [{fmt_num(q1, med)}, {fmt_num(q3, med)}]"
    return text + (f" (n={s.n})" if n else "")


def _pct(x: float) -> str:
    return f"{100 * x:.0f}"


def fmt_rate(r: Rate, ci: bool = True) -> str:
    """``"45/50 (90 %, 95 % CI 79-96 %)"``; without ``ci`` ``"45/50 (90 %)"``; ``"0/0"`` for
    no trials."""
    if r.n == 0 or r.p is None:
        return f"{r.k}/0"
    if not ci:
        return f"{r.k}/{r.n} ({_pct(r.p)} %)"
    lo, hi = r.interval
    return f"{r.k}/{r.n} ({_pct(r.p)} %, 95 % CI {_pct(lo)}-{_pct(hi)} %)"


def fmt_mean(m: MeanStd, unit: str = "") -> str:
    """``"8.70 ± 0.95"`` (mean ± sample std); a dash for no values."""
    if m.n == 0 or m.mean is None or m.std is None:
        return DASH
    u = f" {unit}" if unit else ""
    return f"{fmt_num(m.mean)} ± {fmt_num(m.std, m.mean)}{u}"


def _tally_cell(t: Tally) -> str:
    parts = [f"{t.n} trials"]
    parts += [f"{v} {name}" for v, name in ((t.failed, "failed"), (t.errors, "error"),
                                             (t.timeouts, "timeout")) if v]
    return ", ".join(parts)


def _tally_raw(t: Tally) -> dict[str, int]:
    return {"trials": t.n, "ok": t.ok, "failed": t.failed, "errors": t.errors,
            "timeouts": t.timeouts}


def _rate_raw(prefix: str, r: Rate) -> dict[str, Any]:
    lo, hi = r.interval
    return {f"{prefix}_k": r.k, f"{prefix}_n": r.n, f"{prefix}_p": r.p,
            f"{prefix}_lo": lo if r.n else None, f"{prefix}_hi": hi if r.n else None}


def _spread_raw(prefix: str, s: Spread) -> dict[str, Any]:
    return {f"{prefix}_n": s.n, f"{prefix}_median": s.median, f"{prefix}_q1": s.q1,
            f"{prefix}_q3": s.q3}


def _mean_raw(prefix: str, m: MeanStd) -> dict[str, Any]:
    return {f"{prefix}_n": m.n, f"{prefix}_mean": m.mean, f"{prefix}_std": m.std}


def _empty_note(exp: str) -> str:
    return f"No '{exp}' records in this store."


# ----------------------------------------------------------------------------- tables


def trials_table(agg: Aggregates) -> Table:
    """Every trial of the store, by experiment, task and status, with the commonest reasons
    of those not ok."""
    rows, raw = [], []
    for s in agg.status:
        reasons = "; ".join(f"{k} ({v})" for k, v in s.reasons.items()) or DASH
        missing = str(s.missing) if s.expected is not None else DASH
        rows.append([s.experiment, s.task or DASH, str(s.n), str(s.ok), str(s.failed),
                     str(s.errors), str(s.timeouts), missing, reasons])
        raw.append({"experiment": s.experiment, "task": s.task, **_tally_raw(s.tally),
                    "expected": s.expected, "missing": s.missing,
                    "reasons": json.dumps(s.reasons, sort_keys=True)})
    t = agg.tally()
    notes = [f"All: {t.n} trials, {t.ok} ok, {t.failed} failed, {t.errors} error, "
             f"{t.timeouts} timeout; missing grasps: {sum(s.missing for s in agg.status)}."]
    return Table("trials", "Trials by experiment, task and status",
                 ["Experiment", "Task", "Trials", "ok", "failed", "error", "timeout", "missing",
                  "Commonest reasons (not ok)"], rows, notes, raw)


def table_6_1(agg: Aggregates) -> Table:
    """Table 6.1: grasps satisfying each constraint, ours (of the grasps measured, with the
    95 % Wilson interval) / the thesis's (of 500)."""
    ours = {row.task: row for row in agg.table_6_1}
    tasks = ordered_tasks([*ours, *TABLE_6_1.counts])
    rows, raw = [], []
    for task in tasks:
        o = ours.get(task)
        th = TABLE_6_1.counts.get(task)
        th_n = f" / {TABLE_6_1.n}" if th else " / " + DASH
        cells = [task, (f"{o.measured} of {o.n} trials" if o else DASH) + th_n]
        r: dict[str, Any] = {"task": task}
        for c in CONSTRAINTS:
            mine = fmt_rate(o.rate(c)) if o else DASH
            theirs = (f"{th[c]} ({_pct(th[c] / TABLE_6_1.n)} %)" if th else DASH)
            cells.append(f"{mine} / {theirs}")
            if o:
                r.update(_rate_raw(c, o.rate(c)))
            r[f"thesis_{c}"] = th[c] if th else None
        thesis_c0 = o.counts.get("C0:one_pad") if o else None
        cells.append((fmt_rate(o.rate("C0:one_pad")) if thesis_c0 is not None and o else DASH)
                     + " / " + (f"{th['C0']} ({_pct(th['C0'] / TABLE_6_1.n)} %)" if th
                                else DASH))
        if o and thesis_c0 is not None:
            r.update(_rate_raw("C0_eq_4_1", o.rate("C0:one_pad")))
        if o:
            bad = [f"{v} {name}" for v, name in ((o.errors, "error"), (o.timeouts, "timeout"),
                                                  (o.n - o.measured - o.errors - o.timeouts,
                                                   "without result"),
                                                  (o.missing, "missing")) if v]
            cells.append(", ".join(bad) or "none")
            r.update(_tally_raw(o.tally) | {"measured": o.measured, "expected": o.expected,
                                           "missing": o.missing})
        else:
            cells.append(DASH)
        r["thesis_n"] = TABLE_6_1.n if th else None
        rows.append(cells)
        raw.append(r)
    notes = [_MEASURED_NOTE, "Kin. = C1 ∩ C3, Force = C0 ∩ C2, All = all four. C0 is judged "
             "by the grasp model of the robot spec (gripper.friction_model); "
             "'C0 eq. 4.1' is C0 on the same grasps by the thesis's eq. 4.1 (N, one pad).",
             f"Thesis: {TABLE_6_1.source}."]
    if not agg.table_6_1:
        notes.insert(0, _empty_note("grasps"))
    return Table("table_6_1", "Table 6.1: grasps satisfying each constraint (ours / thesis)",
                 ["Task", "Grasps (ours / thesis)",
                  *[f"{_CONSTRAINT_NAMES[c]} (ours / thesis)" for c in CONSTRAINTS],
                  "C0 eq. 4.1 (ours / thesis)", "Not measured"], rows, notes, raw)


def table_6_3(agg: Aggregates) -> list[Table]:
    """Table 6.3 for every task with ``layers`` records (and knife_cutting, whose thesis
    numbers exist): per wrench level, the mean ± std IK solutions per layer passing the torque
    check, ``ours / thesis`` where the thesis has the layer."""
    ours = {row.task: row for row in agg.table_6_3}
    tasks = ordered_tasks([*ours, TABLE_6_3.task])
    out = []
    for task in tasks:
        o = ours.get(task)
        thesis = TABLE_6_3.levels if task == TABLE_6_3.task else {}
        width = max([o.waypoints if o else 0] + [len(v) for v in thesis.values()])
        levels = list(o.levels) if o else []
        levels += [lv for lv in thesis if lv not in levels]
        rows, raw = [], []
        for lv in levels:
            mine = o.passing.get(lv, []) if o else []
            th = thesis.get(lv, ())
            cells = [lv]
            r: dict[str, Any] = {"task": task, "level": lv}
            for j in range(width):
                m = mine[j] if j < len(mine) else MeanStd(n=0)
                cell = fmt_mean(m)
                if j < len(th):
                    cell += f" / {th[j]:.2f}"
                cells.append(cell)
                r.update(_mean_raw(f"w{j}", m))
                r[f"w{j}_thesis"] = th[j] if j < len(th) else None
            rows.append(cells)
            raw.append(r)
        if o and o.ik_solutions:
            cells = ["IK solutions found"]
            r = {"task": task, "level": "(found)"}
            for j in range(width):
                m = o.ik_solutions[j] if j < len(o.ik_solutions) else MeanStd(n=0)
                cells.append(fmt_mean(m))
                r.update(_mean_raw(f"w{j}", m))
            rows.append(cells)
            raw.append(r)
        notes = []
        if o:
            cap = o.solutions_per_layer
            notes.append(f"Ours: {o.measured} (G, T) pairs measured of {_tally_cell(o.tally)}; "
                         f"up to {cap if cap is not None else '?'} IK solutions per layer; "
                         "mean ± sample std over the pairs.")
        else:
            notes.append(_empty_note("layers") if not agg.table_6_3 else
                         f"No 'layers' records for {task}.")
        if thesis:
            notes.append(f"Thesis (after the slash): {TABLE_6_3.source}; no spread given.")
        else:
            notes.append("The thesis gives Table 6.3 for knife_cutting only.")
        out.append(Table(f"table_6_3_{task}",
                         f"Table 6.3: IK solutions per layer passing the torque check, {task}",
                         ["Wrench level", *[f"w{j}" for j in range(width)]], rows, notes, raw))
    return out


def table_6_6(agg: Aggregates) -> Table:
    """Table 6.6: time to evaluate C0, C1 and C2, C3, split by success and failure; median
    [quartiles] (n) / the thesis's time."""
    ours = {row.task: row for row in agg.table_6_6}
    tasks = ordered_tasks([*ours, *TABLE_6_6.seconds])
    rows, raw = [], []
    for task in tasks:
        o = ours.get(task)
        th = TABLE_6_6.seconds.get(task, {})
        cells = [task]
        r: dict[str, Any] = {"task": task}
        for c in TIMED:
            for outcome in ("success", "failure"):
                s = o.seconds[c][outcome] if o else Spread(n=0)
                theirs = th.get(c, {}).get(outcome) if th else None
                t_cell = (f"{theirs:.4f} s" if theirs is not None and theirs < 0.1 else
                          f"{theirs:.2f} s" if theirs is not None else
                          "-" if th else DASH)
                cells.append(f"{fmt_spread(s, n=True) if o else DASH} / {t_cell}")
                r.update(_spread_raw(f"{c}_{outcome}", s))
                r[f"{c}_{outcome}_thesis"] = theirs
        if o:
            r.update(_tally_raw(o.tally))
        rows.append(cells)
        raw.append(r)
    notes = ["Ours: median [quartiles] of the evaluation time (n = grasps) from the grasps "
             "trials' seconds; C1 and C2 succeed when both hold. " + _MEASURED_NOTE,
             f"Thesis (after the slash; '-' = no trial): {TABLE_6_6.source}; the thesis does "
             "not say whether its times are means or medians."]
    if not agg.table_6_6:
        notes.insert(0, _empty_note("grasps"))
    cols = ["Task"] + [f"{_CONSTRAINT_NAMES[c]} {o}" for c in TIMED
                       for o in ("success", "failure")]
    return Table("table_6_6", "Table 6.6: time to evaluate each grasp constraint (ours / thesis)",
                 cols, rows, notes, raw)


def transit_table(agg: Aggregates) -> Table:
    """§6.3: collision-free paths per task and path variable."""
    rows, raw = [], []
    for t in agg.transit:
        rows.append([t.task, t.variable, t.kind or DASH, fmt_rate(t.success),
                     fmt_spread(t.seconds), fmt_spread(t.length_rad, "rad"),
                     _tally_cell(t.tally)])
        raw.append({"task": t.task, "variable": t.variable, "kind": t.kind,
                    **_rate_raw("success", t.success), **_spread_raw("seconds", t.seconds),
                    **_spread_raw("length_rad", t.length_rad), **_tally_raw(t.tally)})
    notes = ["Per planner run: the rate is of runs that found a path, time over every run, "
             "length over the runs that found one. Trials that raised or timed out have no "
             "runs; they are in the last column.",
             "Thesis §6.3: 'The planner rarely, if ever, fails to find a solution' (no numbers)."]
    if not agg.transit:
        notes.insert(0, _empty_note("transit"))
    return Table("transit_6_3", "Section 6.3: collision-free paths",
                 ["Task", "Path", "Kind", "Found", "Time", "Length", "Trials"], rows, notes, raw)


def _scale(x: float) -> str:
    return f"{x:g}"


def binding_table(agg: Aggregates) -> Table:
    """The binding sweep: the fraction of grasps passing C0, C2 and all four constraints as
    the task wrench is scaled."""
    rows, raw = [], []
    for b in agg.binding:
        rows.append([b.task, f"{_scale(b.scale)} × {b.reference_level or '?'}",
                     *[fmt_rate(b.rates[c]) for c in ("C0", "C2", "All")]])
        raw.append({"task": b.task, "scale": b.scale, "reference_level": b.reference_level,
                    **{k: v for c in ("C0", "C2", "All") for k, v in
                       _rate_raw(c, b.rates[c]).items()}, **_tally_raw(b.tally)})
    notes = ["Scale: the task wrench is the reference level's times the scale. " + _MEASURED_NOTE]
    if not agg.binding:
        notes.insert(0, _empty_note("grasps") + " (or none with a binding sweep)")
    return Table("binding", "Binding sweep: grasps passing C0, C2 and All vs wrench scale",
                 ["Task", "Wrench", "C0", "C2", "All"], rows, notes, raw)


def fig_6_7_table(agg: Aggregates) -> Table:
    """The data of Fig. 6.7: per task and engine, plans solved, total time, and per category
    the mean seconds and mean count."""
    rows, raw = [], []
    for s in agg.solve:
        cells = [s.task, s.engine or DASH, fmt_rate(s.solved), fmt_spread(s.total_seconds)]
        r: dict[str, Any] = {"task": s.task, "engine": s.engine,
                             **_rate_raw("solved", s.solved),
                             **_spread_raw("total_seconds", s.total_seconds)}
        for c in CATEGORIES:
            sec, cnt = s.seconds[c], s.counts[c]
            cell = (f"{fmt_num(sec.mean)} s × {fmt_num(cnt.mean)}"
                    if sec.mean is not None and cnt.mean is not None else DASH)
            th = FIG_6_7.mean_counts.get(s.task, {}).get(c)
            if th is not None:
                cell += f" / × {th:.2f}"
            cells.append(cell)
            r.update(_mean_raw(f"{c}_seconds", sec) | _mean_raw(f"{c}_count", cnt))
            r[f"{c}_count_thesis"] = th
        cells += [fmt_spread(s.recheck_seconds), str(s.recheck_failures), _tally_cell(s.tally)]
        r.update(_spread_raw("recheck_seconds", s.recheck_seconds)
                 | {"recheck_failures": s.recheck_failures} | _tally_raw(s.tally))
        rows.append(cells)
        raw.append(r)
    notes = ["Per category: mean seconds × mean count over the trials that reported them "
             "(the numbers of the bars of Fig. 6.7). " + _SUCCESS_NOTE,
             f"Thesis (after the slash): '{FIG_6_7.quote}' ({FIG_6_7.source}); "
             f"{FIG_6_7.trials} trials per task."]
    if not agg.solve:
        notes.insert(0, _empty_note("solve"))
    return Table("fig_6_7_data", "Figure 6.7 data: time to a complete plan by stage",
                 ["Task", "Engine", "Solved", "Total time", "Sampling (G, T)", "Action",
                  "Paths", "Re-check time", "Re-check failures", "Trials"], rows, notes, raw)


def ik_table(agg: Aggregates) -> Table:
    """The IK bench: targets solved, time per solved target, distinct solutions."""
    rows, raw = [], []
    for i in agg.ik:
        rows.append([i.task, i.solver or DASH, fmt_rate(i.solved), fmt_spread(i.seconds, "ms",
                                                                              scale=1e3),
                     fmt_mean(i.distinct), _tally_cell(i.tally)])
        raw.append({"task": i.task, "solver": i.solver, **_rate_raw("solved", i.solved),
                    **_spread_raw("seconds", i.seconds), **_mean_raw("distinct", i.distinct),
                    **_tally_raw(i.tally)})
    notes = ["Targets solved of targets tried (a trial that raised counts its params targets "
             "as unsolved); time per solved target; distinct solutions per solved target "
             "(mean ± std)."]
    if not agg.ik:
        notes.insert(0, _empty_note("ik"))
    return Table("ik", "IK bench: targets solved and time per solved target",
                 ["Task", "Solver", "Solved", "Time per target", "Distinct solutions", "Trials"],
                 rows, notes, raw)


def birrt_table(agg: Aggregates) -> Table:
    """The BiRRT bench: paths found, time, path length, tree nodes."""
    rows, raw = [], []
    for b in agg.birrt:
        rows.append([b.task, b.planner or DASH, b.problem or DASH, fmt_rate(b.success),
                     fmt_spread(b.seconds), fmt_spread(b.length_rad, "rad"),
                     fmt_spread(b.nodes, "", decimals=0), _tally_cell(b.tally)])
        raw.append({"task": b.task, "planner": b.planner, "problem": b.problem,
                    **_rate_raw("success", b.success), **_spread_raw("seconds", b.seconds),
                    **_spread_raw("length_rad", b.length_rad), **_spread_raw("nodes", b.nodes),
                    **_tally_raw(b.tally)})
    notes = [_SUCCESS_NOTE + " Length and nodes over the paths found."]
    if not agg.birrt:
        notes.insert(0, _empty_note("birrt"))
    return Table("birrt", "BiRRT bench: transit and transfer problems",
                 ["Task", "Planner", "Problem", "Found", "Time", "Length", "Nodes", "Trials"],
                 rows, notes, raw)


def follow_table(agg: Aggregates) -> Table:
    """The path-following bench: actions found, time, Fréchet distance, kept IK solutions."""
    rows, raw = [], []
    for f in agg.follow:
        tol = f"{f.tolerance_m * 1e3:g} mm" if f.tolerance_m is not None else DASH
        rows.append([f.task, fmt_rate(f.success), fmt_spread(f.seconds),
                     fmt_spread(f.frechet_m, "mm", scale=1e3), tol, fmt_mean(f.kept_per_layer),
                     _tally_cell(f.tally)])
        raw.append({"task": f.task, **_rate_raw("success", f.success),
                    **_spread_raw("seconds", f.seconds), **_spread_raw("frechet_m", f.frechet_m),
                    "tolerance_m": f.tolerance_m, **_mean_raw("kept_per_layer", f.kept_per_layer),
                    **_tally_raw(f.tally)})
    notes = [_SUCCESS_NOTE + " Fréchet distance of the action frame over the actions found."]
    if not agg.follow:
        notes.insert(0, _empty_note("follow"))
    return Table("follow", "Path following bench: the action path",
                 ["Task", "Found", "Time", "Fréchet distance", "Tolerance",
                  "Kept IK solutions per layer", "Trials"], rows, notes, raw)


def validate_table(agg: Aggregates) -> Table:
    """Plans executed in PyBullet's dynamics: torque faults with and without the torque
    checks (thesis Fig. 4.2), and the torque model against quasi-static holds."""
    rows, raw = [], []
    for v in agg.validate:
        load = f"{v.load_scale:g} × hard" if v.load_scale is not None else DASH
        joints = ", ".join(f"joint {j + 1}: {k}" for j, k in v.fault_joints.items()) or DASH
        worst = max(range(len(v.torque_error)), key=v.torque_error.__getitem__, default=0)
        err = (f"{max(v.torque_error) * 100:.4f} % (worst joint {worst + 1}; "
               f"{v.waypoints_held} waypoints)" if v.torque_error else DASH)
        planned = fmt_rate(v.planned, ci=False) + (
            " (none: " + ", ".join(f"{c} {k}" for c, k in v.no_plan.items()) + ")"
            if v.no_plan else "")
        rows.append([v.task, v.variant, load, v.contact, planned, fmt_rate(v.faults, ci=False),
                     fmt_rate(v.slips, ci=False) if v.slips is not None else DASH, joints, err,
                     _tally_cell(v.tally)])
        raw.append({"task": v.task, "variant": v.variant, "load_scale": v.load_scale,
                    "contact": v.contact, **_rate_raw("planned", v.planned),
                    **_rate_raw("faults", v.faults),
                    **(_rate_raw("slips", v.slips) if v.slips is not None else {}),
                    "no_plan": json.dumps(v.no_plan),
                    "fault_joints": json.dumps(v.fault_joints),
                    "max_torque_error_over_limit": max(v.torque_error) if v.torque_error
                    else None, **_tally_raw(v.tally)})
    notes = ["Each trial: a plan for the load, executed in PyBullet's dynamics with the joint "
             "motors capped at their limits; a fault is a motor saturating. torque_on: the "
             "skeleton without the grasp checks (C0, stable); torque_off: without torque and C2 "
             "too; both executed with the tool held by a fixed constraint. grasp_on: the "
             "skeleton as written; grasp_off: without C0 and stable; both executed with the "
             "pads holding the tool by friction, a slip the tool moving more than 2 mm or 2 "
             "degrees in the hand. Faults and slips are out of the plans executed; 'none' says "
             "which constraint the trials without a plan failed on. Torque error: the largest "
             "|τ_held − τ_predicted| / τ_lim over the action's waypoints held still under their "
             "wrench, over all plans and joints."]
    if not agg.validate:
        notes.insert(0, _empty_note("validate"))
    return Table("validate", "Execution in dynamics: torque faults, slips and the torque model",
                 ["Task", "Variant", "Load", "Grasp in execution", "Planned", "Torque faults",
                  "Slips", "Fault joints", "Torque model error", "Trials"], rows, notes, raw)


_MODEL_NAMES = {"one_pad": "eq. 4.1 (N, thesis)", "two_pads": "eq. 4.1 with 2N (two pads)",
                "soft_fingers": "soft fingers (all six components)"}


def _g(x: float | None) -> str:
    return DASH if x is None else f"{x:g}"


def slip_table(agg: Aggregates) -> Table:
    """Each grasp model's verdict against slip in friction-contact simulation: the confusion
    table per task and over all tasks, and which model it makes best."""
    rows, raw = [], []
    for r in agg.slip:
        rows.append([r.task, _MODEL_NAMES.get(r.model, r.model), str(r.stable_held),
                     str(r.stable_slipped), str(r.slips_held), str(r.slips_slipped),
                     fmt_rate(r.accuracy, ci=r.task == "all"), _tally_cell(r.tally)])
        raw.append({"task": r.task, "model": r.model, "stable_held": r.stable_held,
                    "stable_slipped": r.stable_slipped, "slips_held": r.slips_held,
                    "slips_slipped": r.slips_slipped, **_rate_raw("accuracy", r.accuracy),
                    **_tally_raw(r.tally)})
    best = best_grasp_model(agg.slip)
    mm = next((r.slip_mm for r in agg.slip if r.slip_mm is not None), None)
    deg = next((r.slip_deg for r in agg.slip if r.slip_deg is not None), None)
    notes = ["Each trial: a grasp sampled from the task's grasp set, held by the pads in "
             "friction contact at the action's first waypoint (an IK solution of it) under each "
             "wrench level of the task (its weight and the task wrench); slipped: the tool moved "
             f"more than {_g(mm)} mm or {_g(deg)} degrees in the hand. Each model judges "
             "the same wrench at the same configuration (value < 1: stable). One count per "
             "grasp and level."]
    if best is not None:
        notes.append(f"Best by this table (fewest called stable that slipped, then most "
                     f"right): {_MODEL_NAMES.get(best, best)} ({best}).")
    if not agg.slip:
        notes.insert(0, _empty_note("slip"))
    return Table("slip", "Grasp models against friction-contact simulation (confusion tables)",
                 ["Task", "Model", "Stable, held", "Stable, slipped", "Slips, held",
                  "Slips, slipped", "Right", "Trials"], rows, notes, raw)


def _brief(d: Any, limit: int = 160) -> str:
    if isinstance(d, dict):
        text = ", ".join(f"{k}={_brief(v, 60)}" for k, v in d.items()
                         if not isinstance(v, dict)
                         and not (isinstance(v, list) and any(isinstance(x, dict | list)
                                                              for x in v)))
    elif isinstance(d, list):
        text = " ".join(str(v) for v in d)
    else:
        text = str(d)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def provenance_table(prov: dict[str, Any]) -> Table:
    """Where the trials came from: code (version, commit, dirty), machines, master seeds,
    run ids, the invocations of ``runs.jsonl``."""
    rows: list[list[str]] = []
    raw: list[dict[str, Any]] = []

    def add(what: str, value: Any, trials: Any) -> None:
        rows.append([what, _brief(value), str(trials)])
        raw.append({"what": what, "value": json.dumps(value, sort_keys=True, default=str),
                    "trials": trials})

    for c in prov.get("codes", []):
        add("code", c["code"], c["trials"])
    for m in prov.get("machines", []):
        add("machine", m["machine"], m["trials"])
    for s in prov.get("master_seeds", []):
        add("master seed", s["seed"], s["trials"])
    for i in prov.get("run_ids", []):
        add("run id", i["run_id"], i["trials"])
    for run in prov.get("runs", []):
        add("run (runs.jsonl)", run, DASH)
    notes = [f"{prov.get('trials', 0)} trials, started {prov.get('first_utc') or DASH} to "
             f"{prov.get('last_utc') or DASH} (UTC); {prov.get('dirty_trials', 0)} ran on code "
             "with uncommitted changes (dirty)."]
    return Table("provenance", "Provenance: code, machines, seeds and runs",
                 ["What", "Value", "Trials"], rows, notes, raw)


def all_tables(agg: Aggregates, prov: dict[str, Any] | None = None) -> list[Table]:
    """Every table of the report, in the order of the thesis's chapter 6, then the benches,
    the trials by status and (given ``prov``) provenance."""
    out = [trials_table(agg), table_6_1(agg), *table_6_3(agg), table_6_6(agg),
           transit_table(agg), binding_table(agg), fig_6_7_table(agg), ik_table(agg),
           birrt_table(agg), follow_table(agg), validate_table(agg), slip_table(agg)]
    if prov is not None:
        out.append(provenance_table(prov))
    return out
