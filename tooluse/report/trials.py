"""What the report says of the whole store: its trials by experiment, task and status (with the
commonest reasons of those not ok and the trials missing), and where they came from (code,
machines, seeds, runs)."""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from tooluse.bench.record import TrialRecord
from tooluse.report.fmt import DASH, plural, tally_raw
from tooluse.report.rows import Counted, Tally, group, missing
from tooluse.report.table import Table
from tooluse.report.view import View

__all__ = ["StatusRow", "provenance", "provenance_table", "status", "status_table",
           "summary_lines", "total"]


@dataclass(frozen=True, kw_only=True)
class StatusRow(Counted):
    """Trials of one experiment and task by status, with the commonest reasons of those not
    ok (``failed_constraint`` or the first words of ``reason``) and how many indices below
    what the params ask for (``expected``, where the experiment's view says it) have no
    record (``missing``)."""

    experiment: str
    reasons: dict[str, int] = field(default_factory=dict)
    expected: int | None = None
    missing: int = 0


def _reason(r: TrialRecord) -> str:
    if r.failed_constraint:
        return f"{r.status}: {r.failed_constraint}"
    text = " ".join(r.reason.split())
    return f"{r.status}: {text[:60] + '…' if len(text) > 60 else text}" if text else r.status


def status(by_view: Sequence[tuple[View, Sequence[TrialRecord]]]) -> list[StatusRow]:
    """Per experiment (in catalogue order) and task, the trials by status."""
    out = []
    for v, records in by_view:
        for (task,), recs in group(records, lambda r: r.task).items():
            expected = v.expected(recs)
            out.append(StatusRow(
                task=task, experiment=v.experiment, tally=Tally.of(recs),
                reasons=dict(Counter(_reason(r) for r in recs if r.status != "ok")
                             .most_common(3)), expected=expected,
                missing=missing(recs, expected)))
    return out


def total(rows: Sequence[StatusRow]) -> Tally:
    """All the trials of ``rows``."""
    out = Tally()
    for r in rows:
        out = out + r.tally
    return out


def status_table(rows: Sequence[StatusRow]) -> Table:
    """Every trial of the store, by experiment, task and status, with the commonest reasons
    of those not ok."""
    cells, raw = [], []
    for s in rows:
        reasons = "; ".join(f"{k} ({v})" for k, v in s.reasons.items()) or DASH
        cells.append([s.experiment, s.task or DASH, str(s.n), str(s.tally.ok),
                      str(s.tally.failed), str(s.tally.errors), str(s.tally.timeouts),
                      str(s.missing) if s.expected is not None else DASH, reasons])
        raw.append({"experiment": s.experiment, "task": s.task, **tally_raw(s.tally),
                    "expected": s.expected, "missing": s.missing,
                    "reasons": json.dumps(s.reasons, sort_keys=True)})
    t = total(rows)
    notes = [f"All: {plural(t.n, 'trial')}, {t.ok} ok, {t.failed} failed, {t.errors} error, "
             f"{t.timeouts} timeout; missing: {sum(s.missing for s in rows)}."]
    return Table("trials", "Trials by experiment, task and status",
                 ["Experiment", "Task", "Trials", "ok", "failed", "error", "timeout", "missing",
                  "Commonest reasons (not ok)"], cells, notes, raw)


def summary_lines(rows: Sequence[StatusRow]) -> list[tuple[str, bool]]:
    """The lines atop the report: the trials by status, then what is not ok (flagged)."""
    t = total(rows)
    missing = sum(s.missing for s in rows)
    lines = [(f"{plural(t.n, 'trial')}: {t.ok} ok, {t.failed} failed, {t.errors} error, "
              f"{t.timeouts} timeout", False)]
    if t.failed or t.errors or t.timeouts:
        lines.append((f"Not ok: {t.failed} failed, {t.errors} error, {t.timeouts} timeout — "
                      "all counted in the tables (see 'Trials by experiment, task and status')",
                      True))
    if missing:
        lines.append((f"Missing: {plural(missing, 'trial')} below what the params ask for "
                      "have no record", True))
    for s in rows:
        parts = [f"{v} {name}" for v, name in ((s.tally.failed, "failed"),
                                                (s.tally.errors, "error"),
                                                (s.tally.timeouts, "timeout"),
                                                (s.missing, "missing")) if v]
        if s.tally.errors or s.tally.timeouts or s.missing:
            lines.append((f"{s.experiment} {s.task or '(no task)'}: {', '.join(parts)} "
                          f"(of {plural(s.n, 'trial')})", True))
    return lines


def _canon(d: Any) -> str:
    return json.dumps(d, sort_keys=True, default=str)


def provenance(records: Sequence[TrialRecord],
               runs: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """Where the records came from: the distinct ``code`` (version, commit, dirty) and
    ``machine`` descriptions with how many trials each, the master seeds, the run ids, the
    time span of the trials (UTC) and the invocations of ``runs.jsonl``."""
    codes: Counter[str] = Counter(_canon(r.code) for r in records)
    machines: Counter[str] = Counter(_canon(r.machine) for r in records)
    started = sorted(r.started_utc for r in records if r.started_utc)
    return {
        "trials": len(records),
        "codes": [{"code": json.loads(c), "trials": k} for c, k in codes.most_common()],
        "machines": [{"machine": json.loads(m), "trials": k} for m, k in machines.most_common()],
        "master_seeds": [{"seed": s, "trials": k} for s, k in
                         sorted(Counter(r.master_seed for r in records).items())],
        "run_ids": [{"run_id": i, "trials": k} for i, k in
                    Counter(r.run_id for r in records).most_common()],
        "first_utc": started[0] if started else None,
        "last_utc": started[-1] if started else None,
        "runs": list(runs),
        "dirty_trials": sum(1 for r in records if r.code.get("dirty") is True),
    }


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
    notes = [f"{plural(prov.get('trials', 0), 'trial')}, started {prov.get('first_utc') or DASH}"
             f" to {prov.get('last_utc') or DASH} (UTC); {prov.get('dirty_trials', 0)} ran on "
             "code with uncommitted changes (dirty)."]
    return Table("provenance", "Provenance: code, machines, seeds and runs",
                 ["What", "Value", "Trials"], rows, notes, raw)
