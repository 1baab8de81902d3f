"""``build_report``: every table and figure of the report from a results store alone.

Writes to ``out_dir`` (default ``<store>/report``): ``<key>.md``, ``<key>.csv`` and
``<key>.tex`` per table, ``report.md`` with every table, the PNG figures, and ``report.html``
(one self-contained page); with ``compare_root``, the comparison tables too. Every file is
written atomically (``name.tmp`` then ``os.replace``); a figure whose experiment has no
records is not drawn, and its PNG from an earlier build is removed.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from tooluse.atomic import write_atomic
from tooluse.bench.record import TrialRecord
from tooluse.bench.store import TRIALS_FILE, Store
from tooluse.errors import ToolUseError
from tooluse.report.aggregate import Aggregates, aggregate, provenance
from tooluse.report.compare import compare_aggregates
from tooluse.report.figures import FIGURES, all_figures
from tooluse.report.html import FigureBlock, render_html
from tooluse.report.table import Table
from tooluse.report.tables import all_tables

__all__ = ["build_report", "load_records"]

# which figure follows which table on the page and in report.md
_FIGURE_AFTER = {"fig_6_7": "fig_6_7_data", "fig_layers": "table_6_3_",
                 "fig_timing": "table_6_6", "fig_binding": "binding", "fig_slip": "slip",
                 "fig_torque_model": "validate"}


def load_records(store_root: Path) -> tuple[list[TrialRecord], list[dict[str, Any]]]:
    """The records and runs of the store at ``store_root``; raises ``ToolUseError`` when there
    is no store there or it holds no trial."""
    root = Path(store_root)
    if not root.exists():
        raise ToolUseError(f"{root}: no results store here (the directory does not exist); "
                           "`tooluse bench all` writes one")
    store = Store(root)
    if not (root / TRIALS_FILE).exists():
        raise ToolUseError(f"{root}: not a results store (no {TRIALS_FILE}); "
                           "`tooluse bench all` writes one")
    records = store.records()
    if not records:
        raise ToolUseError(f"{root / TRIALS_FILE}: the results store holds no trial")
    return records, store.runs()


def _order(tables: list[Table], figures: dict[str, FigureBlock]) -> list[Table | FigureBlock]:
    """Tables in order, each figure after the last table of its prefix."""
    blocks: list[Table | FigureBlock] = []
    placed: set[str] = set()
    for i, t in enumerate(tables):
        blocks.append(t)
        nxt = tables[i + 1].key if i + 1 < len(tables) else ""
        for fkey, prefix in _FIGURE_AFTER.items():
            if fkey in figures and fkey not in placed and t.key.startswith(prefix) \
                    and not nxt.startswith(prefix):
                blocks.append(figures[fkey])
                placed.add(fkey)
    blocks += [f for k, f in figures.items() if k not in placed]
    return blocks


def _summary_lines(agg: Aggregates, n_records: int) -> list[tuple[str, bool]]:
    t = agg.tally()
    missing = sum(s.missing for s in agg.status)
    lines = [(f"{n_records} trials: {t.ok} ok, {t.failed} failed, {t.errors} error, "
              f"{t.timeouts} timeout", False)]
    if t.failed or t.errors or t.timeouts:
        lines.append((f"Not ok: {t.failed} failed, {t.errors} raised, {t.timeouts} timed out — "
                      "all counted in the tables (see 'Trials by experiment, task and status')",
                      True))
    if missing:
        lines.append((f"Missing: {missing} grasp trials below params n_grasps have no record",
                      True))
    for s in agg.status:
        parts = [f"{v} {name}" for v, name in ((s.failed, "failed"), (s.errors, "error"),
                                                (s.timeouts, "timeout"), (s.missing, "missing"))
                 if v]
        if s.errors or s.timeouts or s.missing:
            lines.append((f"{s.experiment} {s.task or '(no task)'}: {', '.join(parts)} "
                          f"(of {s.n} trials)", True))
    return lines


def _tally_dict(agg: Aggregates) -> dict[str, int]:
    t = agg.tally()
    return {"n": t.n, "ok": t.ok, "failed": t.failed, "error": t.errors, "timeout": t.timeouts}


def build_report(store_root: Path, out_dir: Path | None = None,
                 compare_root: Path | None = None) -> dict[str, Any]:
    """Write the report of the store at ``store_root`` into ``out_dir`` (default
    ``store_root / "report"``), comparing with the store at ``compare_root`` when given.

    Returns a JSON-able summary: ``store``, ``out_dir``, ``compare``, ``files`` (names
    written, relative to ``out_dir``), ``figures`` (key -> file or None when skipped),
    ``table_6_1`` (per task: trials, measured, missing and the counts C0..All), ``trials``
    (counts by status: n, ok, failed, error, timeout), ``by_experiment`` (the same per
    experiment) and ``seconds`` (wall time of the build, s). Raises ``ToolUseError`` for a
    missing or empty store.
    """
    t0 = time.perf_counter()
    store_root = Path(store_root)
    records, runs = load_records(store_root)
    other: Aggregates | None = None
    if compare_root is not None:
        other = aggregate(load_records(Path(compare_root))[0])
    out = Path(out_dir) if out_dir is not None else store_root / "report"
    try:
        out.mkdir(parents=True, exist_ok=True)
        return _write(store_root, out, compare_root, records, runs, other, t0)
    except OSError as exc:  # a file in the way, no permission, a full disk
        raise ToolUseError(f"{out}: cannot write the report there ({exc.strerror or exc})"
                           ) from None


def _write(store_root: Path, out: Path, compare_root: Path | None, records: list[TrialRecord],
           runs: list[dict[str, Any]], other: Aggregates | None, t0: float) -> dict[str, Any]:

    agg = aggregate(records)
    prov = provenance(records, runs)
    tables = all_tables(agg, prov)
    cmp_tables = (compare_aggregates(agg, other, str(store_root), str(compare_root))
                  if other is not None else [])
    written: list[str] = []

    def put(name: str, data: str | bytes) -> None:
        write_atomic(out / name, data)
        written.append(name)

    for t in [*tables, *cmp_tables]:
        put(f"{t.key}.md", t.to_markdown())
        put(f"{t.key}.csv", t.to_csv())
        put(f"{t.key}.tex", t.to_latex())

    fig_paths = all_figures(agg, out)
    figures: dict[str, FigureBlock] = {}
    for key, path in fig_paths.items():
        if path is None:
            stale = out / f"{key}.png"
            if stale.exists():
                os.remove(stale)
            continue
        written.append(path.name)
        figures[key] = FigureBlock(key, FIGURES[key][0], path.read_bytes())

    blocks = _order(tables, figures) + list(cmp_tables)
    summary = _summary_lines(agg, len(records))
    title = "Tool use benchmark report"
    subtitle = (f"Results store {store_root} ({len(records)} trials)"
                + (f", compared with {compare_root}" if compare_root is not None else "")
                + "; after Holladay 2019, Chapter 6")
    md = [f"# {title}", "", subtitle, ""] + [f"- {s}" for s, _ in summary] + [""]
    for b in blocks:
        if isinstance(b, Table):
            md.append(b.to_markdown())
        else:
            md.append(f"### {b.title}\n\n![{b.title}]({b.key}.png)\n")
    put("report.md", "\n".join(md))
    put("report.html", render_html(title, blocks, summary, subtitle))

    by_exp: dict[str, dict[str, int]] = {}
    for s in agg.status:
        d = by_exp.setdefault(s.experiment, {"n": 0, "ok": 0, "failed": 0, "error": 0,
                                             "timeout": 0})
        for k, v in (("n", s.n), ("ok", s.ok), ("failed", s.failed), ("error", s.errors),
                     ("timeout", s.timeouts)):
            d[k] += v
    return {
        "store": str(store_root),
        "out_dir": str(out),
        "compare": str(compare_root) if compare_root is not None else None,
        "files": sorted(written),
        "figures": {k: (p.name if p is not None else None) for k, p in fig_paths.items()},
        "table_6_1": {r.task: {"trials": r.n, "measured": r.measured, "missing": r.missing,
                               **r.counts} for r in agg.table_6_1},
        "trials": _tally_dict(agg),
        "by_experiment": by_exp,
        "seconds": round(time.perf_counter() - t0, 3),
    }
