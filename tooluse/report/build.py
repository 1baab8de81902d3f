"""``build_report``: every table and figure of the report from a results store alone.

Writes to ``out_dir`` (default ``<store>/report``): the trials by status, then each
experiment that has records (catalogue order) with its tables and figures, then provenance:
``<key>.md``, ``<key>.csv`` and ``<key>.tex`` per table, ``<key>.png`` per figure, ``report.md``
with every table and ``report.html`` (one self-contained page); with ``compare_root``, the
comparison tables too. Every file is written atomically (:func:`~tooluse.atomic.write_atomic`);
``.report-files`` lists what one build wrote, so the next removes what it no longer makes (an
experiment's tables after its records are gone) and nothing else, and with each figure the
digest of what it is drawn from (its data, its drawing code, matplotlib's version): a figure
whose digest is unchanged is not drawn again. Figures are drawn in two processes where the
machine has two cores (each figure is independent).
"""

from __future__ import annotations

import hashlib
import inspect
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from tooluse.atomic import write_atomic
from tooluse.errors import ToolUseError
from tooluse.report.analysis import Analysis, analyse, load_records
from tooluse.report.compare import compare_analyses
from tooluse.report.fmt import plural
from tooluse.report.html import FigureBlock, render_html
from tooluse.report.plot import render_png
from tooluse.report.table import Table
from tooluse.report.trials import provenance, provenance_table, status_table, summary_lines, total
from tooluse.report.view import Chart

__all__ = ["MANIFEST", "build", "build_report"]

MANIFEST = ".report-files"
_CHARTS: list[Chart] = []


def _draw(i: int) -> bytes:
    c = _CHARTS[i]
    return render_png(c.draw(c.data))


def chart_digest(c: Chart) -> str:
    """What a chart's PNG is a function of: its key, its data, the source of the module that
    draws it and of the shared plotting code, matplotlib's version (SHA-256, hex)."""
    import matplotlib

    from tooluse.report import plot

    h = hashlib.sha256()
    for part in (c.key, repr(c.data), inspect.getsource(sys.modules[c.draw.__module__]),
                 inspect.getsource(plot), matplotlib.__version__):
        h.update(part.encode("utf-8"))
    return h.hexdigest()


def render_charts(charts: list[Chart], reuse: dict[str, bytes] | None = None) -> list[bytes]:
    """The PNG of every chart, in order: ``reuse`` [key] when given (the same digest drew it
    before), else drawn, in two forked processes when there are two cores and several to draw
    (the report process holds no PyBullet client or threads)."""
    global _CHARTS
    reuse = reuse or {}
    _CHARTS = [c for c in charts if c.key not in reuse]
    workers = min(len(_CHARTS), os.cpu_count() or 1, 2)
    if workers < 2 or os.name != "posix":
        drawn = [_draw(i) for i in range(len(_CHARTS))]
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("fork")) as pool:
            drawn = list(pool.map(_draw, range(len(_CHARTS))))
    new = dict(zip((c.key for c in _CHARTS), drawn, strict=True))
    return [reuse[c.key] if c.key in reuse else new[c.key] for c in charts]


def build_report(store_root: Path, out_dir: Path | None = None,
                 compare_root: Path | None = None) -> dict[str, Any]:
    """:func:`build`'s summary."""
    return build(store_root, out_dir, compare_root)[0]


def build(store_root: Path, out_dir: Path | None = None,
          compare_root: Path | None = None) -> tuple[dict[str, Any], Analysis]:
    """Write the report of the store at ``store_root`` into ``out_dir`` (default
    ``store_root / "report"``), comparing with the store at ``compare_root`` when given.

    Returns a JSON-able summary and the store's :class:`Analysis`. The summary: ``store``,
    ``out_dir``, ``compare``, ``files`` (names written, relative to ``out_dir``), ``tables``
    and ``figures`` (the keys written),
    ``trials`` (counts by status: n, ok, failed, error, timeout), ``by_experiment`` (the same
    per experiment), ``experiments`` (each view's summary), ``seconds`` (wall time of the
    build, s) and ``store_notes`` (what reading the stores passed over: a torn last line).
    Raises ``ToolUseError`` for a missing or empty store or an output place that cannot be
    written.
    """
    t0 = time.perf_counter()
    store_root = Path(store_root)
    notes: list[str] = []
    a = analyse(*load_records(store_root, notes))
    other = (analyse(load_records(Path(compare_root), notes)[0]) if compare_root is not None
             else None)
    out = Path(out_dir) if out_dir is not None else store_root / "report"
    try:
        out.mkdir(parents=True, exist_ok=True)
        return {**_write(store_root, out, compare_root, a, other, t0), "store_notes": notes}, a
    except OSError as exc:  # a file in the way, no permission, a full disk
        raise ToolUseError(f"{out}: cannot write the report there ({exc.strerror or exc})"
                           ) from None


def _write(store_root: Path, out: Path, compare_root: Path | None, a: Analysis,
           other: Analysis | None, t0: float) -> dict[str, Any]:
    blocks: list[Table | Chart] = [status_table(a.status)]
    for v, agg in a.parts:
        blocks += [*v.tables(agg), *v.figures(agg)]
    blocks.append(provenance_table(provenance(a.records, a.runs)))
    cmp_tables = (compare_analyses(a, other, str(store_root), str(compare_root))
                  if other is not None else [])
    charts = [b for b in blocks if isinstance(b, Chart)]
    digests = {c.key: chart_digest(c) for c in charts}
    pngs = dict(zip((c.key for c in charts), render_charts(charts, _drawn_before(out, digests)),
                    strict=True))
    written: list[str] = []

    def put(name: str, data: str | bytes) -> None:
        write_atomic(out / name, data)
        written.append(name)

    tables = [b for b in blocks if isinstance(b, Table)] + cmp_tables
    for t in tables:
        put(f"{t.key}.md", t.to_markdown())
        put(f"{t.key}.csv", t.to_csv())
        put(f"{t.key}.tex", t.to_latex())
    for key, png in pngs.items():
        put(f"{key}.png", png)
    page = [b if isinstance(b, Table) else FigureBlock(b.key, b.title, pngs[b.key])
            for b in blocks] + cmp_tables
    summary = summary_lines(a.status)
    title = "Tool use benchmark report"
    subtitle = (f"Results store {store_root} ({plural(len(a.records), 'trial')})"
                + (f", compared with {compare_root}" if compare_root is not None else "")
                + "; after Holladay 2019, Chapter 6")
    md = [f"# {title}", "", subtitle, ""] + [f"- {s}" for s, _ in summary] + [""]
    md += [b.to_markdown() if isinstance(b, Table) else
           f"### {b.title}\n\n![{b.title}]({b.key}.png)\n" for b in page]
    put("report.md", "\n".join(md))
    put("report.html", render_html(title, page, summary, subtitle))
    _remove_stale(out, written, {f"{k}.png": d for k, d in digests.items()})

    by_exp: dict[str, dict[str, int]] = {}
    for s in a.status:
        d = by_exp.setdefault(s.experiment, dict.fromkeys(("n", "ok", "failed", "error",
                                                           "timeout"), 0))
        for k, val in (("n", s.n), ("ok", s.tally.ok), ("failed", s.tally.failed),
                       ("error", s.tally.errors), ("timeout", s.tally.timeouts)):
            d[k] += val
    t = total(a.status)
    return {
        "store": str(store_root), "out_dir": str(out),
        "compare": str(compare_root) if compare_root is not None else None,
        "files": sorted(written), "tables": [tb.key for tb in tables], "figures": list(pngs),
        "trials": {"n": t.n, "ok": t.ok, "failed": t.failed, "error": t.errors,
                   "timeout": t.timeouts},
        "by_experiment": by_exp,
        "experiments": {v.experiment: v.summary(agg) for v, agg in a.parts},
        "seconds": round(time.perf_counter() - t0, 3),
    }


def _manifest(out: Path) -> dict[str, str]:
    """The previous build's files: name -> digest ('' for all but figures)."""
    try:
        lines = (out / MANIFEST).read_text(encoding="utf-8").splitlines()
    except (FileNotFoundError, UnicodeDecodeError):
        return {}
    return {p[0]: (p[1] if len(p) > 1 else "") for p in (line.split() for line in lines) if p}


def _drawn_before(out: Path, digests: dict[str, str]) -> dict[str, bytes]:
    """The PNGs of the previous build whose digest is the one a chart has now."""
    before = _manifest(out)
    found = {}
    for key, d in digests.items():
        path = out / f"{key}.png"
        if before.get(path.name) == d and path.is_file():
            found[key] = path.read_bytes()
    return found


def _remove_stale(out: Path, written: list[str], digests: dict[str, str]) -> None:
    """Remove what the previous build wrote and this one did not; record this one's files
    (with the figures' digests)."""
    for name in sorted(set(_manifest(out)) - set(written)):
        if "/" not in name and (out / name).is_file():
            os.remove(out / name)
    write_atomic(out / MANIFEST, "".join(f"{n} {digests.get(n, '')}".rstrip() + "\n"
                                         for n in sorted(written)))
