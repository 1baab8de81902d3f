"""From trial records to the plain numbers of the report: one place for every count, rate,
median and mean that a table, a figure or a comparison shows.

Pure functions of the records (no I/O, no randomness). Every aggregate row carries the
:class:`Tally` of the trials it summarises (``n``, ``ok``, ``failed``, ``errors``,
``timeouts``): a trial that failed, raised or timed out is counted and shown, never dropped.
Two conventions, stated in the tables' notes too:

- what a trial *measures about a grasp* (Table 6.1, Table 6.6, the binding sweep, Table 6.3)
  is counted over the trials that measured it (``status`` ok or failed with the result's
  fields present); a trial that raised or timed out is "not measured" and shown as such;
- what a trial *tries to achieve* (a plan, a path, an IK solution) is a success only when it
  did: a trial that raised or timed out counts as not successful, out of all trials.

Units: times in s, path lengths in rad of joint space, distances in m.
"""

from __future__ import annotations

import json
import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from tooluse.bench.record import TrialRecord
from tooluse.report.stats import mean_interval, mean_std, median_iqr, wilson
from tooluse.report.thesis import TASKS

__all__ = [
    "CATEGORIES",
    "CONSTRAINTS",
    "EXPERIMENTS",
    "TIMED",
    "Aggregates",
    "BindingRow",
    "BirrtRow",
    "ConstraintCounts",
    "ConstraintTimes",
    "Counted",
    "FollowRow",
    "IkRow",
    "LayerStats",
    "MeanStd",
    "Rate",
    "SlipHold",
    "SlipRow",
    "SolveRow",
    "Spread",
    "StatusRow",
    "Tally",
    "TorquePoints",
    "TransitRow",
    "aggregate",
    "best_grasp_model",
    "binding",
    "birrt",
    "by_experiment",
    "follow",
    "ik",
    "ordered_tasks",
    "provenance",
    "slip",
    "slip_holds",
    "solve",
    "status",
    "table_6_1",
    "table_6_3",
    "table_6_6",
    "torque_points",
    "transit",
]

EXPERIMENTS = ("grasps", "layers", "transit", "solve", "ik", "birrt", "follow", "validate",
               "slip")
CONSTRAINTS = ("C0", "C1", "C2", "C3", "Kin", "Force", "All")
TIMED = ("C0", "C1C2", "C3")
CATEGORIES = ("sampling", "action", "paths")
_LEVEL_ORDER = ("none", "easy", "hard")


# ----------------------------------------------------------------------------- leaves


@dataclass(frozen=True)
class Tally:
    """How many trials there are (``n``) and how each ended (``status``)."""

    n: int = 0
    ok: int = 0
    failed: int = 0
    errors: int = 0
    timeouts: int = 0

    @classmethod
    def of(cls, records: Iterable[TrialRecord]) -> Tally:
        c = Counter(r.status for r in records)
        return cls(n=sum(c.values()), ok=c["ok"], failed=c["failed"], errors=c["error"],
                   timeouts=c["timeout"])

    @property
    def unfinished(self) -> int:
        """Trials that raised or timed out (no result)."""
        return self.errors + self.timeouts


@dataclass(frozen=True)
class Rate:
    """``k`` of ``n``; ``p`` and its 95 % Wilson interval as fractions."""

    k: int
    n: int

    @property
    def p(self) -> float | None:
        return self.k / self.n if self.n else None

    @property
    def interval(self) -> tuple[float, float]:
        return wilson(self.k, self.n)


@dataclass(frozen=True)
class Spread:
    """The median, quartiles (q1, q3) and extremes (lo, hi) of ``n`` values (in the values'
    unit); None when ``n == 0``."""

    n: int
    median: float | None = None
    q1: float | None = None
    q3: float | None = None
    lo: float | None = None
    hi: float | None = None

    @classmethod
    def of(cls, values: Iterable[float | None]) -> Spread:
        vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
        if not vals:
            return cls(n=0)
        med, q1, q3 = median_iqr(vals)
        return cls(n=len(vals), median=med, q1=q1, q3=q3, lo=min(vals), hi=max(vals))


@dataclass(frozen=True)
class MeanStd:
    """The mean and sample standard deviation of ``n`` values; None when ``n == 0``."""

    n: int
    mean: float | None = None
    std: float | None = None

    @classmethod
    def of(cls, values: Iterable[float | None]) -> MeanStd:
        vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
        if not vals:
            return cls(n=0)
        m, s = mean_std(vals)
        return cls(n=len(vals), mean=m, std=s)

    @property
    def interval(self) -> tuple[float, float]:
        """95 % normal-approximation interval of the mean."""
        if self.mean is None or self.std is None:
            return (-math.inf, math.inf)
        return mean_interval(self.mean, self.std, self.n)


# ----------------------------------------------------------------------------- rows


@dataclass(frozen=True, kw_only=True)
class Counted:
    """A row of an aggregate: its task and the tally of the trials behind it."""

    task: str
    tally: Tally

    @property
    def n(self) -> int:
        return self.tally.n

    @property
    def ok(self) -> int:
        return self.tally.ok

    @property
    def failed(self) -> int:
        return self.tally.failed

    @property
    def errors(self) -> int:
        return self.tally.errors

    @property
    def timeouts(self) -> int:
        return self.tally.timeouts


@dataclass(frozen=True, kw_only=True)
class StatusRow(Counted):
    """Trials of one experiment and task by status, with the commonest reasons of those not
    ok (``failed_constraint`` or the first words of ``reason``) and how many are missing
    (``expected`` from the records' params, where the params say it; else None)."""

    experiment: str
    reasons: dict[str, int] = field(default_factory=dict)
    expected: int | None = None
    missing: int = 0


@dataclass(frozen=True, kw_only=True)
class ConstraintCounts(Counted):
    """Table 6.1 for one task: of ``measured`` grasps, how many satisfy each of C0..C3,
    Kin = C1 ∩ C3, Force = C0 ∩ C2 and All; ``expected`` grasps (params ``n_grasps``),
    ``missing`` = expected indices without a record."""

    measured: int
    counts: dict[str, int]
    expected: int | None = None
    missing: int = 0

    def rate(self, constraint: str) -> Rate:
        return Rate(self.counts.get(constraint, 0), self.measured)


@dataclass(frozen=True, kw_only=True)
class LayerStats(Counted):
    """Table 6.3 for one task: per wrench level, the mean and std over ``measured`` trials of
    the IK solutions per layer (waypoint) that pass the torque check; ``ik_solutions`` the
    solutions found per layer before it; ``solutions_per_layer`` the cap (params)."""

    measured: int
    levels: list[str]
    waypoints: int
    passing: dict[str, list[MeanStd]]
    ik_solutions: list[MeanStd]
    solutions_per_layer: int | None = None


@dataclass(frozen=True, kw_only=True)
class ConstraintTimes(Counted):
    """Table 6.6 for one task: per timed constraint (C0, C1C2, C3) and outcome
    (success, failure), the median and IQR of the evaluation time in s."""

    seconds: dict[str, dict[str, Spread]]


@dataclass(frozen=True, kw_only=True)
class TransitRow(Counted):
    """§6.3 for one task and path variable: planner runs that found a path, time per run in
    s (every run), length in rad (the runs that found a path). ``tally`` is of the task's
    transit trials (each runs every variable)."""

    variable: str
    kind: str
    success: Rate
    seconds: Spread
    length_rad: Spread


@dataclass(frozen=True, kw_only=True)
class BindingRow(Counted):
    """The binding sweep for one task and wrench ``scale`` (times the reference level's
    wrench): the fraction of measured grasps passing C0, C2 and all four constraints."""

    scale: float
    reference_level: str
    rates: dict[str, Rate]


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


@dataclass(frozen=True, kw_only=True)
class IkRow(Counted):
    """The IK bench for one task and solver: targets solved of targets tried (trials that
    raised count all their params ``targets`` as unsolved), s per solved target, distinct
    solutions per solved target."""

    solver: str
    solved: Rate
    seconds: Spread
    distinct: MeanStd


@dataclass(frozen=True, kw_only=True)
class BirrtRow(Counted):
    """The BiRRT bench for one task, planner and problem: paths found of all trials, time in
    s (trials that reported it), path length in rad and tree nodes (paths found)."""

    planner: str
    problem: str
    success: Rate
    seconds: Spread
    length_rad: Spread
    nodes: Spread


@dataclass(frozen=True, kw_only=True)
class FollowRow(Counted):
    """The path-following bench for one task: actions found of all trials, time in s, the
    action frame's Fréchet distance in m (actions found), its tolerance in m, and the mean
    IK solutions kept per layer."""

    success: Rate
    seconds: Spread
    frechet_m: Spread
    tolerance_m: float | None
    kept_per_layer: MeanStd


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
    fault_joints: dict[int, int]
    torque_error: list[float]
    waypoints_held: int


@dataclass(frozen=True, kw_only=True)
class SlipRow(Counted):
    """One grasp model's confusion table on one task (``task`` ``"all"``: every task) from the
    ``slip`` records: of the ``holds`` (a grasp under one wrench level), how many the model
    called stable and held in friction contact (``stable_held``), stable but slipped
    (``stable_slipped``, the dangerous error: a plan it accepts slips), slips but held
    (``slips_held``, conservative) and slips and slipped (``slips_slipped``)."""

    model: str
    slip_mm: float | None
    slip_deg: float | None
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
class TorquePoints:
    """The ``validate`` holds of one task: per waypoint held and joint, the torque C2's
    model predicts and the torque the motors applied in dynamics, both over the joint's
    limit (signed)."""

    task: str
    joint: list[int]
    predicted: list[float]
    held: list[float]


@dataclass(frozen=True)
class SlipHold:
    """One hold of the ``slip`` experiment: a grasp of ``task`` under wrench ``level``, every
    model's limit-surface ``values`` (< 1: stable), and how far the tool moved in the hand in
    friction contact (``slip_mm``, ``slip_deg``) and whether that is a slip."""

    task: str
    level: str
    values: dict[str, float]
    slip_mm: float
    slip_deg: float
    slipped: bool


@dataclass(frozen=True)
class Aggregates:
    """Every aggregate of a store's records."""

    status: list[StatusRow]
    table_6_1: list[ConstraintCounts]
    table_6_3: list[LayerStats]
    table_6_6: list[ConstraintTimes]
    transit: list[TransitRow]
    binding: list[BindingRow]
    solve: list[SolveRow]
    ik: list[IkRow]
    birrt: list[BirrtRow]
    follow: list[FollowRow]
    validate: list[ValidateRow] = field(default_factory=list)
    slip: list[SlipRow] = field(default_factory=list)
    slip_holds: list[SlipHold] = field(default_factory=list)
    torque_points: list[TorquePoints] = field(default_factory=list)

    def tally(self) -> Tally:
        """All trials of the store by status."""
        rows = self.status
        return Tally(n=sum(r.n for r in rows), ok=sum(r.ok for r in rows),
                     failed=sum(r.failed for r in rows), errors=sum(r.errors for r in rows),
                     timeouts=sum(r.timeouts for r in rows))


# ----------------------------------------------------------------------------- helpers


def ordered_tasks(tasks: Iterable[str]) -> list[str]:
    """Tasks in the thesis's order (Table 6.1), then any others alphabetically."""
    s = set(tasks)
    return [t for t in TASKS if t in s] + sorted(s - set(TASKS))


def by_experiment(records: Iterable[TrialRecord]) -> dict[str, list[TrialRecord]]:
    """Records grouped by experiment, in store order within each."""
    out: dict[str, list[TrialRecord]] = defaultdict(list)
    for r in records:
        out[r.experiment].append(r)
    return dict(out)


def _by(records: Iterable[TrialRecord], *keys: Any) -> dict[tuple[str, ...], list[TrialRecord]]:
    out: dict[tuple[str, ...], list[TrialRecord]] = defaultdict(list)
    for r in records:
        out[tuple(k(r) for k in keys)].append(r)
    return out


def _sorted_keys(groups: dict[tuple[str, ...], Any]) -> list[tuple[str, ...]]:
    order = {t: i for i, t in enumerate(ordered_tasks(k[0] for k in groups))}
    return sorted(groups, key=lambda k: (order[k[0]], *k[1:]))


def _finished(r: TrialRecord) -> bool:
    return r.status in ("ok", "failed")


def _int_param(records: Iterable[TrialRecord], name: str) -> int | None:
    vals = [r.params.get(name) for r in records]
    ints = [v for v in vals if isinstance(v, int) and not isinstance(v, bool)]
    return max(ints) if ints else None


def _number(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return None
    return float(v) if math.isfinite(float(v)) else None


def _numbers(v: Any) -> list[float | None]:
    """A list of numbers (a lone number as one; anything else as none)."""
    if isinstance(v, list):
        return [_number(x) for x in v]
    x = _number(v)
    return [] if x is None else [x]


def _reason(r: TrialRecord) -> str:
    if r.failed_constraint:
        return f"{r.status}: {r.failed_constraint}"
    text = " ".join(r.reason.split())
    return f"{r.status}: {text[:60] + '…' if len(text) > 60 else text}" if text else r.status


def _missing(records: Sequence[TrialRecord], expected: int | None) -> int:
    if not expected:
        return 0
    have = {r.index for r in records}
    return sum(1 for i in range(expected) if i not in have)


# ----------------------------------------------------------------------------- aggregates


def status(records: Iterable[TrialRecord]) -> list[StatusRow]:
    """Trials by experiment and task and status, with the commonest reasons (up to 3) of the
    trials not ok, and the grasps and layers trials missing from what params expect."""
    groups = _by(records, lambda r: r.experiment, lambda r: r.task)
    exp_order = {e: i for i, e in enumerate(EXPERIMENTS)}
    task_order = {t: i for i, t in enumerate(ordered_tasks(k[1] for k in groups))}
    out = []
    for exp, task in sorted(groups, key=lambda k: (exp_order.get(k[0], 99), k[0],
                                                   task_order[k[1]])):
        recs = groups[(exp, task)]
        reasons = Counter(_reason(r) for r in recs if r.status != "ok")
        expected = _int_param(recs, "n_grasps") if exp == "grasps" else None
        out.append(StatusRow(task=task, experiment=exp, tally=Tally.of(recs),
                             reasons=dict(reasons.most_common(3)), expected=expected,
                             missing=_missing(recs, expected)))
    return out


def _grasp_measured(r: TrialRecord) -> bool:
    return _finished(r) and all(isinstance(r.result.get(c), bool) for c in CONSTRAINTS[:4])


def table_6_1(records: Iterable[TrialRecord]) -> list[ConstraintCounts]:
    """Table 6.1 per task from the ``grasps`` records: grasps satisfying C0, C1, C2, C3,
    Kin = C1 ∩ C3, Force = C0 ∩ C2, All, of the grasps measured; and ``C0:<model>`` C0 under
    each grasp model the records judged."""
    groups = _by((r for r in records if r.experiment == "grasps"), lambda r: r.task)
    out = []
    for (task,) in _sorted_keys(groups):
        recs = groups[(task,)]
        counts = dict.fromkeys(CONSTRAINTS, 0)
        measured = 0
        for r in recs:
            if not _grasp_measured(r):
                continue
            measured += 1
            c = {k: bool(r.result[k]) for k in CONSTRAINTS[:4]}
            c["Kin"] = c["C1"] and c["C3"]
            c["Force"] = c["C0"] and c["C2"]
            c["All"] = c["Kin"] and c["Force"]
            for k, v in c.items():
                counts[k] += v
            for m, v in (r.result.get("C0_by_model") or {}).items():
                if isinstance(v, bool):
                    counts[f"C0:{m}"] = counts.get(f"C0:{m}", 0) + v
        expected = _int_param(recs, "n_grasps")
        out.append(ConstraintCounts(task=task, tally=Tally.of(recs), measured=measured,
                                    counts=counts, expected=expected,
                                    missing=_missing(recs, expected)))
    return out


def _level_key(level: str) -> tuple[int, str]:
    low = level.lower()
    return (_LEVEL_ORDER.index(low) if low in _LEVEL_ORDER else len(_LEVEL_ORDER), low)


def table_6_3(records: Iterable[TrialRecord]) -> list[LayerStats]:
    """Table 6.3 per task from the ``layers`` records: per level and waypoint, the mean and
    std of the IK solutions passing the torque check (and of those found)."""
    groups = _by((r for r in records if r.experiment == "layers"), lambda r: r.task)
    out = []
    for (task,) in _sorted_keys(groups):
        recs = groups[(task,)]
        good = [r for r in recs if _finished(r) and isinstance(r.result.get("passing"), dict)]
        levels = sorted({str(lv) for r in good for lv in r.result["passing"]}, key=_level_key)
        width = max([len(v) for r in good for v in r.result["passing"].values()
                     if isinstance(v, list)]
                    + [len(r.result.get("ik_solutions") or []) for r in good] + [0])

        def column(lists: list[list[Any]], j: int) -> MeanStd:
            return MeanStd.of(_number(v[j]) for v in lists if j < len(v))

        passing = {}
        for lv in levels:
            lists = [r.result["passing"].get(lv) for r in good]
            lists = [v for v in lists if isinstance(v, list)]
            passing[lv] = [column(lists, j) for j in range(width)]
        found = [r.result.get("ik_solutions") for r in good]
        found = [v for v in found if isinstance(v, list)]
        out.append(LayerStats(task=task, tally=Tally.of(recs), measured=len(good),
                              levels=levels, waypoints=width, passing=passing,
                              ik_solutions=[column(found, j) for j in range(width)],
                              solutions_per_layer=_int_param(recs, "ik_solutions_per_layer")))
    return out


def table_6_6(records: Iterable[TrialRecord]) -> list[ConstraintTimes]:
    """Table 6.6 per task from the ``grasps`` records' ``seconds``: time to evaluate C0,
    C1 and C2 together (success = both hold) and C3, split by success and failure."""
    groups = _by((r for r in records if r.experiment == "grasps"), lambda r: r.task)
    out = []
    for (task,) in _sorted_keys(groups):
        recs = groups[(task,)]
        samples: dict[str, dict[str, list[float | None]]] = {
            c: {"success": [], "failure": []} for c in TIMED}
        for r in recs:
            if not _grasp_measured(r):
                continue
            secs = r.result.get("seconds") or {}
            held = {"C0": r.result["C0"], "C1C2": r.result["C1"] and r.result["C2"],
                    "C3": r.result["C3"]}
            for c in TIMED:
                t = _number(secs.get(c)) if isinstance(secs, dict) else None
                if t is not None:
                    samples[c]["success" if held[c] else "failure"].append(t)
        out.append(ConstraintTimes(task=task, tally=Tally.of(recs), seconds={
            c: {o: Spread.of(v) for o, v in d.items()} for c, d in samples.items()}))
    return out


def transit(records: Iterable[TrialRecord]) -> list[TransitRow]:
    """§6.3 per task and path variable from the ``transit`` records: every planner run."""
    groups = _by((r for r in records if r.experiment == "transit"), lambda r: r.task)
    out = []
    for (task,) in _sorted_keys(groups):
        recs = groups[(task,)]
        runs: dict[str, list[dict[str, Any]]] = {}
        kinds: dict[str, str] = {}
        for r in recs:
            paths = r.result.get("paths") if _finished(r) else None
            if not isinstance(paths, dict):
                continue
            for var, entries in paths.items():
                runs.setdefault(var, []).extend(e for e in entries or [] if isinstance(e, dict))
            for var, kind in (r.result.get("kinds") or {}).items():
                kinds.setdefault(var, str(kind))
        tally = Tally.of(recs)
        for var in runs:
            es = runs[var]
            ok = [e for e in es if e.get("ok") is True]
            out.append(TransitRow(
                task=task, tally=tally, variable=var, kind=kinds.get(var, ""),
                success=Rate(len(ok), len(es)),
                seconds=Spread.of(_number(e.get("seconds")) for e in es),
                length_rad=Spread.of(_number(e.get("length_rad")) for e in ok)))
    return out


def binding(records: Iterable[TrialRecord]) -> list[BindingRow]:
    """The binding sweep per task and wrench scale from the ``grasps`` records' ``binding``:
    of the grasps measured at a scale, how many pass C0, C2 and all four constraints."""
    groups = _by((r for r in records if r.experiment == "grasps"), lambda r: r.task)
    out = []
    for (task,) in _sorted_keys(groups):
        recs = groups[(task,)]
        tally = Tally.of(recs)
        k: dict[float, dict[str, int]] = defaultdict(lambda: {"C0": 0, "C2": 0, "All": 0})
        n: dict[float, dict[str, int]] = defaultdict(lambda: {"C0": 0, "C2": 0, "All": 0})
        refs: Counter[str] = Counter()
        for r in recs:
            b = r.result.get("binding") if _finished(r) else None
            if not isinstance(b, dict) or not isinstance(b.get("scales"), list):
                continue
            refs[str(b.get("reference_level", ""))] += 1
            for j, s in enumerate(b["scales"]):
                scale = _number(s)
                if scale is None:
                    continue
                for c in ("C0", "C2", "All"):
                    vals = b.get(c)
                    if isinstance(vals, list) and j < len(vals) and isinstance(vals[j], bool):
                        n[scale][c] += 1
                        k[scale][c] += vals[j]
        ref = refs.most_common(1)[0][0] if refs else ""
        for scale in sorted(n):
            out.append(BindingRow(task=task, tally=tally, scale=scale, reference_level=ref,
                                  rates={c: Rate(k[scale][c], n[scale][c])
                                         for c in ("C0", "C2", "All")}))
    return out


def _engine(r: TrialRecord) -> str:
    return str(r.result.get("engine") or r.variant or r.params.get("engine") or "")


def solve(records: Iterable[TrialRecord]) -> list[SolveRow]:
    """Fig. 6.7 per task and engine from the ``solve`` records."""
    groups = _by((r for r in records if r.experiment == "solve"), lambda r: r.task, _engine)
    out = []
    for task, engine in _sorted_keys(groups):
        recs = groups[(task, engine)]
        done = [r for r in recs if _finished(r) and r.result]
        solved = sum(1 for r in recs if r.status == "ok" and r.result.get("solved") is True)

        def cat(r: TrialRecord, what: str, c: str) -> float | None:
            d = r.result.get(what)
            return _number(d.get(c)) if isinstance(d, dict) else None

        out.append(SolveRow(
            task=task, tally=Tally.of(recs), engine=engine, solved=Rate(solved, len(recs)),
            total_seconds=Spread.of(_number(r.result.get("total_seconds")) for r in done),
            seconds={c: MeanStd.of(cat(r, "seconds", c) for r in done) for c in CATEGORIES},
            counts={c: MeanStd.of(cat(r, "counts", c) for r in done) for c in CATEGORIES},
            recheck_seconds=Spread.of(_number(r.result.get("recheck_seconds")) for r in done),
            recheck_failures=sum(1 for r in done if r.result.get("recheck_problems"))))
    return out


def _solver(r: TrialRecord) -> str:
    return str(r.result.get("solver") or r.variant or r.params.get("solver") or "")


def ik(records: Iterable[TrialRecord]) -> list[IkRow]:
    """The IK bench per task and solver from the ``ik`` records."""
    groups = _by((r for r in records if r.experiment == "ik"), lambda r: r.task, _solver)
    out = []
    for task, solver in _sorted_keys(groups):
        recs = groups[(task, solver)]
        k = n = 0
        secs: list[float | None] = []
        distinct: list[float | None] = []
        for r in recs:
            targets = _number(r.result.get("targets")) if _finished(r) else None
            if targets is None:
                targets = _number(r.params.get("targets")) or 0.0
            n += int(targets)
            if not _finished(r):
                continue
            k += int(_number(r.result.get("solved")) or 0)
            secs += _numbers(r.result.get("seconds"))
            distinct += _numbers(r.result.get("distinct"))
        out.append(IkRow(task=task, tally=Tally.of(recs), solver=solver, solved=Rate(k, n),
                         seconds=Spread.of(secs), distinct=MeanStd.of(distinct)))
    return out


def birrt(records: Iterable[TrialRecord]) -> list[BirrtRow]:
    """The BiRRT bench per task, planner and problem from the ``birrt`` records (a trial
    without a result takes the problem name of a trial of the same ``problem_index``)."""
    recs = [r for r in records if r.experiment == "birrt"]
    names = {(r.task, r.params.get("problem_index")): str(r.result["problem"]) for r in recs
             if r.result.get("problem") and "problem_index" in r.params}

    def problem(r: TrialRecord) -> str:
        idx = r.params.get("problem_index")
        return str(r.result.get("problem") or r.params.get("problem")
                   or names.get((r.task, idx)) or ("" if idx is None else f"problem {idx}"))

    groups = _by(recs, lambda r: r.task,
                 lambda r: str(r.result.get("planner") or r.params.get("planner")
                               or r.variant or ""), problem)
    out = []
    for task, planner, problem in _sorted_keys(groups):
        recs = groups[(task, planner, problem)]
        done = [r for r in recs if _finished(r)]
        found = [r for r in done if r.status == "ok" and r.result.get("ok") is True]
        out.append(BirrtRow(
            task=task, tally=Tally.of(recs), planner=planner, problem=problem,
            success=Rate(len(found), len(recs)),
            seconds=Spread.of(_number(r.result.get("seconds")) for r in done),
            length_rad=Spread.of(_number(r.result.get("length_rad")) for r in found),
            nodes=Spread.of(_number(r.result.get("nodes")) for r in found)))
    return out


def follow(records: Iterable[TrialRecord]) -> list[FollowRow]:
    """The path-following bench per task from the ``follow`` records."""
    groups = _by((r for r in records if r.experiment == "follow"), lambda r: r.task)
    out = []
    for (task,) in _sorted_keys(groups):
        recs = groups[(task,)]
        done = [r for r in recs if _finished(r)]
        found = [r for r in done if r.status == "ok" and r.result.get("ok") is True]
        tols = [t for t in (_number(r.result.get("tolerance_m")) for r in done) if t is not None]
        kept = [v for r in found for v in _numbers(r.result.get("kept_per_layer"))]
        out.append(FollowRow(
            task=task, tally=Tally.of(recs), success=Rate(len(found), len(recs)),
            seconds=Spread.of(_number(r.result.get("seconds")) for r in done),
            frechet_m=Spread.of(_number(r.result.get("frechet_m")) for r in found),
            tolerance_m=max(tols) if tols else None, kept_per_layer=MeanStd.of(kept)))
    return out


def validate(records: Iterable[TrialRecord]) -> list[ValidateRow]:
    """Execution in dynamics per task and variant from the ``validate`` records."""
    groups = _by((r for r in records if r.experiment == "validate"), lambda r: r.task,
                 lambda r: r.variant)
    out = []
    for key in _sorted_keys(groups):
        task, variant = key[0], key[1]
        recs = groups[key]
        run = [r for r in recs if r.status == "ok" and isinstance(r.result.get("torque_fault"),
                                                                  bool)]
        faulted = [r for r in run if r.result["torque_fault"]]
        joints = Counter(int(r.result["fault_joint"]) for r in faulted
                         if isinstance(r.result.get("fault_joint"), int))
        errs = [r.result["torque_error"] for r in run
                if isinstance(r.result.get("torque_error"), dict)]
        worst = [max(col) for col in zip(*(e["max_error_over_limit"] for e in errs),
                                         strict=True)] if errs else []
        scales = [_number(r.params.get("load_scale")) for r in recs]
        contact = next((str(r.params["contact"]) for r in recs if r.params.get("contact")),
                       "fixed")
        slipped = [r for r in run if r.result.get("slip") is True]
        no_plan = Counter(r.failed_constraint or "unknown" for r in recs
                          if r.status == "failed")
        out.append(ValidateRow(
            task=task, tally=Tally.of(recs), variant=variant,
            load_scale=next((x for x in scales if x is not None), None), contact=contact,
            planned=Rate(len(run), len(recs)), faults=Rate(len(faulted), len(run)),
            slips=Rate(len(slipped), len(run)) if contact == "friction" else None,
            no_plan=dict(sorted(no_plan.items())),
            fault_joints=dict(sorted(joints.items())), torque_error=worst,
            waypoints_held=sum(int(e.get("waypoints", 0)) for e in errs)))
    return out


def slip(records: Iterable[TrialRecord]) -> list[SlipRow]:
    """Each grasp model's confusion table per task and over all tasks (``"all"``) from the
    ``slip`` records; rows by task, then model in the order the trials list them."""
    recs = [r for r in records if r.experiment == "slip"]
    cells: dict[tuple[str, str], Counter[tuple[bool, bool]]] = defaultdict(Counter)
    models: list[str] = []
    for r in recs:
        if r.status != "ok":
            continue
        for hold in (r.result.get("levels") or {}).values():
            slipped = hold.get("slipped")
            for model, stable in (hold.get("predicted_stable") or {}).items():
                if not isinstance(stable, bool) or not isinstance(slipped, bool):
                    continue
                if model not in models:
                    models.append(model)
                for task in (r.task, "all"):
                    cells[(task, model)][(stable, slipped)] += 1
    by_task = _by(recs, lambda r: r.task)
    mm = next((x for x in (_number(r.params.get("slip_mm")) for r in recs) if x is not None), None)
    deg = next((x for x in (_number(r.params.get("slip_deg")) for r in recs) if x is not None),
               None)
    out = []
    for task in [*ordered_tasks(t for (t,) in by_task), "all"] if recs else []:
        tally = Tally.of(recs if task == "all" else by_task[(task,)])
        for model in models:
            c = cells[(task, model)]
            out.append(SlipRow(task=task, tally=tally, model=model, slip_mm=mm, slip_deg=deg,
                               stable_held=c[(True, False)], stable_slipped=c[(True, True)],
                               slips_held=c[(False, False)], slips_slipped=c[(False, True)]))
    return out


def slip_holds(records: Iterable[TrialRecord]) -> list[SlipHold]:
    """Every hold of the ``slip`` records that ran (the points of the slip figure)."""
    out = []
    for r in records:
        if r.experiment != "slip" or r.status != "ok":
            continue
        for level, h in (r.result.get("levels") or {}).items():
            values = {m: float(v) for m, v in (h.get("values") or {}).items()
                      if _number(v) is not None}
            mm, deg = _number(h.get("slip_mm")), _number(h.get("slip_deg"))
            if mm is None or deg is None or not isinstance(h.get("slipped"), bool):
                continue
            out.append(SlipHold(r.task, level, values, mm, deg, h["slipped"]))
    return out


def best_grasp_model(rows: Iterable[SlipRow]) -> str | None:
    """The model whose confusion table over all tasks is best: the fewest holds called stable
    that slipped (a plan it accepts would slip), then the most holds judged right; None
    without ``slip`` records."""
    pooled = [r for r in rows if r.task == "all" and r.holds]
    if not pooled:
        return None
    return min(pooled, key=lambda r: (r.stable_slipped, -(r.stable_held + r.slips_slipped))
               ).model


def torque_points(records: Iterable[TrialRecord]) -> list[TorquePoints]:
    """Predicted against held torques per task from the ``validate`` records that kept them."""
    pts: dict[str, tuple[list[int], list[float], list[float]]] = {}
    for r in records:
        e = r.result.get("torque_error") if r.experiment == "validate" else None
        if r.status != "ok" or not isinstance(e, dict):
            continue
        P, H = e.get("predicted_over_limit"), e.get("held_over_limit")
        if not isinstance(P, list) or not isinstance(H, list) or len(P) != len(H):
            continue
        j, p, h = pts.setdefault(r.task, ([], [], []))
        for prow, hrow in zip(P, H, strict=True):
            for k, (a, b) in enumerate(zip(prow, hrow, strict=True)):
                j.append(k)
                p.append(float(a))
                h.append(float(b))
    return [TorquePoints(t, *pts[t]) for t in ordered_tasks(pts)]


def aggregate(records: Sequence[TrialRecord]) -> Aggregates:
    """Every aggregate of ``records`` (one pass per experiment)."""
    groups = by_experiment(records)

    def of(exp: str) -> list[TrialRecord]:
        return groups.get(exp, [])

    grasps = of("grasps")
    return Aggregates(status=status(records), table_6_1=table_6_1(grasps),
                      table_6_3=table_6_3(of("layers")), table_6_6=table_6_6(grasps),
                      transit=transit(of("transit")), binding=binding(grasps),
                      solve=solve(of("solve")), ik=ik(of("ik")), birrt=birrt(of("birrt")),
                      follow=follow(of("follow")), validate=validate(of("validate")),
                      slip=slip(of("slip")), slip_holds=slip_holds(of("slip")),
                      torque_points=torque_points(of("validate")))


def _canon(d: Any) -> str:
    return json.dumps(d, sort_keys=True, default=str)


def provenance(records: Sequence[TrialRecord],
               runs: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """Where the records came from: the distinct ``code`` (version, commit, dirty) and
    ``machine`` descriptions with how many trials each, the master seeds, the run ids, the
    time span of the trials (UTC) and the invocations of ``runs.jsonl``."""
    codes: Counter[str] = Counter(_canon(r.code) for r in records)
    machines: Counter[str] = Counter(_canon(r.machine) for r in records)
    seeds: Counter[int] = Counter(r.master_seed for r in records)
    run_ids: Counter[str] = Counter(r.run_id for r in records)
    started = sorted(r.started_utc for r in records if r.started_utc)

    return {
        "trials": len(records),
        "codes": [{"code": json.loads(c), "trials": k} for c, k in codes.most_common()],
        "machines": [{"machine": json.loads(m), "trials": k} for m, k in machines.most_common()],
        "master_seeds": [{"seed": s, "trials": k} for s, k in sorted(seeds.items())],
        "run_ids": [{"run_id": i, "trials": k} for i, k in run_ids.most_common()],
        "first_utc": started[0] if started else None,
        "last_utc": started[-1] if started else None,
        "runs": list(runs),
        "dirty_trials": sum(1 for r in records if r.code.get("dirty") is True),
    }
