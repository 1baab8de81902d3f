"""The ``validate`` records as the table of plans executed in dynamics (torque faults with the
torque checks on and off, slips with the grasp checks on and off) and the torque model against
quasi-static holds, as a figure."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from tooluse.bench.record import TrialRecord
from tooluse.bench.validate import ValidateResult
from tooluse.report.fmt import DASH, fmt_rate, rate_raw, tally_cell, tally_raw
from tooluse.report.plot import COLOURS, grid
from tooluse.report.rows import Counted, Rate, Tally, group, ordered_tasks
from tooluse.report.table import Table
from tooluse.report.view import Chart, Quantity, View

__all__ = ["VIEW", "EngineRow", "TorquePoints", "ValidateAggregate", "ValidateRow"]


@dataclass(frozen=True, kw_only=True)
class ValidateRow(Counted):
    """Plans of one task and variant (``torque_on``/``torque_off``, ``grasp_on``/
    ``grasp_off``) executed in dynamics: plans made of all trials, torque faults and (friction
    contact) slips of the plans executed, and (``torque_on``) per joint the largest error of
    the predicted torques against quasi-static holds at the action's waypoints, as a fraction
    of the joint's limit, over all plans. ``no_plan``: why trials found none, by constraint."""

    variant: str
    load_scale: float | None
    contact: str
    planned: Rate
    faults: Rate
    slips: Rate | None
    no_plan: dict[str, int]
    fault_joints: dict[tuple[int, str], int]
    torque_error: list[float]
    waypoints_held: int


@dataclass(frozen=True)
class TorquePoints:
    """The holds of one task: per waypoint held and joint, the torque C2's model predicts and
    the torque the motors applied in dynamics, both over the joint's limit (signed)."""

    task: str
    joint: list[int]
    predicted: list[float]
    held: list[float]


@dataclass(frozen=True, kw_only=True)
class EngineRow:
    """The plans of one task and variant executed in both simulators (and with identified
    inertias): per execution ``engine/dynamics`` the faults and slips; how many plans had the
    same fault and slip verdicts in MuJoCo as in PyBullet; per plan and joint the ratio of
    peak |τ| / τ_lim between the simulators and between the identified and the URDF's
    inertias (median, min, max); ``over_check``: per execution, over the plans made with the
    torque check and executed with the fixed grasp, the peak |τ| / τ_lim less the check's
    bound at the joint the check puts nearest its limit (median, max: how much of the model's
    error the bound must hold; with friction contact the pads' own dynamics, slips among
    them, are in the peaks, which the torque model does not claim)."""

    task: str
    variant: str
    contact: str
    plans: int
    faults: dict[str, Rate]
    slips: dict[str, Rate]
    agree: Rate
    peak_ratio: dict[str, tuple[float, float, float]]
    over_check: dict[str, tuple[float, float]]


@dataclass(frozen=True)
class ValidateAggregate:
    rows: list[ValidateRow]
    torque_points: list[TorquePoints]
    engines: list[EngineRow]


REFERENCE = "pybullet/urdf"
"""The trial's own execution: PyBullet with the URDF's inertial parameters."""
COMPARED = (("MuJoCo / PyBullet", "mujoco/urdf", REFERENCE),
            ("identified / URDF inertias, PyBullet", "pybullet/{id}", REFERENCE),
            ("identified / URDF inertias, MuJoCo", "mujoco/{id}", "mujoco/urdf"))
"""The peak-torque ratios of the agreement table: (label, numerator, denominator)."""
RATIO_FLOOR = 0.1
"""A joint's peak-torque ratio between two executions counts where the denominator's peak is
at least this fraction of the limit: below it the joint barely works and a ratio of two
small torques says nothing about the models."""


def _executions(v: ValidateResult) -> dict[str, tuple[bool, bool, list[float]]]:
    """A plan's executions by ``engine/dynamics``: (torque fault, slip, peak ratio per
    joint); the trial's own first."""
    out = {REFERENCE: (v.torque_fault, v.slip, v.max_torque_ratio)}
    for e in v.executions:
        out[f"{e.engine}/{e.dynamics}"] = (e.torque_fault, e.slip, e.max_torque_ratio)
    return out


def _engine_row(task: str, variant: str, recs: list[TrialRecord]) -> EngineRow | None:
    run = [_executions(r.result) for r in recs if r.status == "ok" and r.result.executions]
    if not run:
        return None
    contact = str(recs[0].params.get("contact", "fixed"))
    keys = list(dict.fromkeys(k for x in run for k in x))
    ident = next((k.split("/", 1)[1] for k in keys if not k.endswith("/urdf")), None)
    faults = {k: Rate(sum(x[k][0] for x in run if k in x), sum(k in x for x in run))
              for k in keys}
    slips = {k: Rate(sum(x[k][1] for x in run if k in x), sum(k in x for x in run))
             for k in keys} if contact == "friction" else {}
    both = [x for x in run if "mujoco/urdf" in x]
    agree = Rate(sum(x[REFERENCE][:2] == x["mujoco/urdf"][:2] for x in both), len(both))
    peak = {}
    for label, num, den in COMPARED:
        if ident is None and "{id}" in num:
            continue
        num = num.format(id=ident)
        r = [a / b for x in run if num in x and den in x
             for a, b in zip(x[num][2], x[den][2], strict=True) if b >= RATIO_FLOOR]
        if r:
            peak[label] = (float(np.median(r)), min(r), max(r))
    over: dict[str, list[float]] = {}
    for r in recs:
        checked = r.result.checked_peak_torque_ratio if r.status == "ok" else None
        if checked is None or not r.result.executions or contact != "fixed":
            continue
        j = int(np.argmax(checked))
        for k, x in _executions(r.result).items():
            over.setdefault(k, []).append(x[2][j] - checked[j])
    return EngineRow(task=task, variant=variant, contact=contact, plans=len(run),
                     faults=faults, slips=slips, agree=agree, peak_ratio=peak,
                     over_check={k: (float(np.median(v)), max(v)) for k, v in over.items()})


def _row(task: str, variant: str, recs: list[TrialRecord]) -> ValidateRow:
    run: list[ValidateResult] = [r.result for r in recs if r.status == "ok"]
    faulted = [v for v in run if v.torque_fault]
    errs = [v.torque_error for v in run if v.torque_error is not None]
    scale = next((r.params["load_scale"] for r in recs if "load_scale" in r.params), None)
    contact = next((str(r.params["contact"]) for r in recs if r.params.get("contact")),
                   "fixed")
    return ValidateRow(
        task=task, tally=Tally.of(recs), variant=variant,
        load_scale=float(scale) if scale is not None else None, contact=contact,
        planned=Rate(len(run), len(recs)), faults=Rate(len(faulted), len(run)),
        slips=Rate(sum(v.slip for v in run), len(run)) if contact == "friction" else None,
        no_plan=dict(sorted(Counter(r.failed_constraint or "unknown" for r in recs
                                    if r.status == "failed").items())),
        fault_joints=dict(sorted(Counter((v.fault_joint, v.fault_path or "?") for v in faulted
                                         if v.fault_joint is not None).items())),
        torque_error=[max(col) for col in zip(*(e.max_error_over_limit for e in errs),
                                              strict=True)] if errs else [],
        waypoints_held=sum(e.waypoints for e in errs))


def _points(records: Sequence[TrialRecord]) -> list[TorquePoints]:
    pts: dict[str, tuple[list[int], list[float], list[float]]] = {}
    for r in records:
        e = r.result.torque_error if r.status == "ok" else None
        if e is None:
            continue
        j, p, h = pts.setdefault(r.task, ([], [], []))
        for prow, hrow in zip(e.predicted_over_limit, e.held_over_limit, strict=True):
            for k, (a, b) in enumerate(zip(prow, hrow, strict=True)):
                j.append(k)
                p.append(a)
                h.append(b)
    return [TorquePoints(t, *pts[t]) for t in ordered_tasks(pts)]


class ValidateView(View):
    experiment = "validate"
    title = "Execution in dynamics"

    def aggregate(self, records: Sequence[TrialRecord]) -> ValidateAggregate:
        groups = group(records, lambda r: r.task, lambda r: r.variant)
        engines = [_engine_row(task, variant, recs) for (task, variant), recs in groups.items()]
        return ValidateAggregate([_row(task, variant, recs) for (task, variant), recs in
                                  groups.items()], _points(records),
                                 [e for e in engines if e is not None])

    def tables(self, agg: ValidateAggregate) -> list[Table]:
        rows, raw = [], []
        for v in agg.rows:
            load = f"{v.load_scale:g} × hard" if v.load_scale is not None else DASH
            joints = ", ".join(f"joint {j + 1} on {path}: {k}"
                               for (j, path), k in v.fault_joints.items()) or DASH
            worst = max(range(len(v.torque_error)), key=v.torque_error.__getitem__, default=0)
            err = (f"{max(v.torque_error) * 100:.4f} % (worst joint {worst + 1}; "
                   f"{v.waypoints_held} waypoints)" if v.torque_error else DASH)
            planned = fmt_rate(v.planned, ci=False) + (
                " (none: " + ", ".join(f"{c} {k}" for c, k in v.no_plan.items()) + ")"
                if v.no_plan else "")
            rows.append([v.task, v.variant, load, v.contact, planned,
                         fmt_rate(v.faults, ci=False),
                         fmt_rate(v.slips, ci=False) if v.slips is not None else DASH, joints,
                         err, tally_cell(v.tally)])
            raw.append({"task": v.task, "variant": v.variant, "load_scale": v.load_scale,
                        "contact": v.contact, **rate_raw("planned", v.planned),
                        **rate_raw("faults", v.faults),
                        **(rate_raw("slips", v.slips) if v.slips is not None else {}),
                        "no_plan": str(v.no_plan), "fault_joints": "; ".join(
                            f"{j + 1} {path} {k}" for (j, path), k in v.fault_joints.items()),
                        "max_torque_error_over_limit": max(v.torque_error) if v.torque_error
                        else None, **tally_raw(v.tally)})
        notes = ["Each trial: a plan for the load, executed in PyBullet's dynamics with the "
                 "joint motors capped at their limits; a fault is a motor saturating. torque_on: "
                 "the skeleton without the grasp checks (C0, stable); torque_off: without torque "
                 "and C2 too; both executed with the tool held by a fixed constraint. grasp_on: "
                 "the skeleton as written; grasp_off: without C0 and stable; both executed with "
                 "the pads holding the tool by friction, a slip the tool moving more than 2 mm "
                 "or 2 degrees in the hand. Faults and slips are out of the plans executed; "
                 "'none' says which constraint the trials without a plan failed on. Torque "
                 "error: the largest |τ_held − τ_predicted| / τ_lim over the action's waypoints "
                 "held still under their wrench, over all plans and joints."]
        return [Table("validate", "Execution in dynamics: torque faults, slips and the torque "
                      "model", ["Task", "Variant", "Load", "Grasp in execution", "Planned",
                                "Torque faults", "Slips", "Fault joints", "Torque model error",
                                "Trials"], rows, notes, raw), self._agreement(agg.engines)]

    @staticmethod
    def _agreement(engines: list[EngineRow]) -> Table:
        """The same plans in PyBullet and MuJoCo (and with identified inertias)."""
        def rates(d: dict[str, Rate]) -> str:
            return "; ".join(f"{k} {fmt_rate(r, ci=False)}" for k, r in d.items()) or DASH

        rows, raw = [], []
        for e in engines:
            ratio = "; ".join(f"{label} {m:.2f} ({lo:.2f}–{hi:.2f})"
                              for label, (m, lo, hi) in e.peak_ratio.items()) or DASH
            over = "; ".join(f"{k} {m:+.3f} ({hi:+.3f})"
                             for k, (m, hi) in e.over_check.items()) or DASH
            rows.append([e.task, e.variant, e.contact, str(e.plans), rates(e.faults),
                         rates(e.slips), fmt_rate(e.agree, ci=False), ratio, over])
            raw.append({"task": e.task, "variant": e.variant, "contact": e.contact,
                        "plans": e.plans,
                        **{k: v for name, r in e.faults.items()
                           for k, v in rate_raw(f"faults {name}", r).items()},
                        **{k: v for name, r in e.slips.items()
                           for k, v in rate_raw(f"slips {name}", r).items()},
                        **rate_raw("verdicts_agree", e.agree),
                        **{f"peak_ratio {label} {stat}": val
                           for label, vals in e.peak_ratio.items()
                           for stat, val in zip(("median", "min", "max"), vals, strict=True)},
                        **{f"over_check {k} {stat}": val for k, vals in e.over_check.items()
                           for stat, val in zip(("median", "max"), vals, strict=True)}})
        notes = ["The validate plans executed again: in MuJoCo (its own contact solver, "
                 "integrator and URDF compiler; the same timing law, controller gains and "
                 "torque limits) with the same grasp in execution, and, with the fixed grasp, "
                 "in both simulators with the robot's identified inertial parameters (for the "
                 "Panda Gaz et al., RA-L 2019: specs/robots/panda_gaz2019.yaml). Executions are "
                 "named simulator/inertias; pybullet/urdf is the trial's own. Verdicts agree: "
                 "plans with the same torque-fault and slip verdicts in MuJoCo as in PyBullet "
                 "(URDF inertias). Peak ratio: per plan and joint, the peak |τ| / τ_lim of one "
                 "execution over the other's, over the joints whose peak in the second is at "
                 f"least {RATIO_FLOOR:g} of the limit; median (min–max). Over the check: "
                 "for the plans made with the torque check and executed with the fixed grasp, "
                 "the execution's peak |τ| / τ_lim "
                 "less the check's own bound (the static torques and the dynamic margin at the "
                 "waypoints and the segments' midpoints) at the joint the check puts nearest "
                 "its limit; median (max). The peak is the whole execution's (every path; the "
                 "check bounds the action's). The check's bound is the saturation ratio less "
                 "MODEL_RESERVE, which must hold these for the URDF's inertias, the ones the "
                 "check models."]
        return Table("validate_engines", "The same plans in two simulators and with "
                     "identified inertias", ["Task", "Variant", "Grasp in execution", "Plans",
                                             "Torque faults", "Slips", "Verdicts agree",
                                             "Peak torque ratio", "Over the check"], rows,
                     notes, raw)

    def quantities(self, agg: ValidateAggregate) -> dict[tuple[str, str], Quantity]:
        q: dict[tuple[str, str], Quantity] = {}
        for v in agg.rows:
            q[(f"{v.task} {v.variant}", "planned")] = Quantity(v.planned)
            q[(f"{v.task} {v.variant}", "faults")] = Quantity(v.faults)
            if v.slips is not None:
                q[(f"{v.task} {v.variant}", "slips")] = Quantity(v.slips)
        return q

    def figures(self, agg: ValidateAggregate) -> list[Chart]:
        rows = [t for t in agg.torque_points if t.joint]
        return [Chart("fig_torque_model", "Torque model against dynamics",
                      fig_torque_model, rows)] if rows else []


def fig_torque_model(rows: list[TorquePoints]) -> Figure:
    """Per task, every joint's torque held in dynamics against C2's prediction at the action
    waypoints of the ``validate`` plans (both / τ_lim, signed), the line of agreement, and the
    largest |held − predicted| / τ_lim in the title."""
    fig, axes = grid(len(rows), width=4.2, height=3.8)
    for ax, t in zip(axes, rows, strict=True):
        for k in sorted(set(t.joint)):
            xs = [p for j, p in zip(t.joint, t.predicted, strict=True) if j == k]
            ys = [h for j, h in zip(t.joint, t.held, strict=True) if j == k]
            ax.scatter(xs, ys, s=8, color=COLOURS[k % len(COLOURS)], alpha=0.6, linewidths=0,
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
    return fig


VIEW = ValidateView()
