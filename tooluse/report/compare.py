"""Two stores side by side: for every number of the tables (counts and rates, medians, means)
the change from store B (``other``) to store A (``this``) with its interval, flagging the
changes whose intervals do not overlap.

- a rate (k of n): both 95 % Wilson intervals and the difference A − B in percentage points
  with Newcombe's hybrid score interval;
- a median: both interquartile ranges and the difference A − B (and the ratio A / B);
- a mean: both 95 % normal-approximation intervals and the difference A − B.

A flag (``"no overlap"``) is a hint that the change is more than noise, not a test; numbers
present in one store only are listed as such.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from tooluse.bench.record import TrialRecord
from tooluse.report.aggregate import (
    CATEGORIES,
    CONSTRAINTS,
    TIMED,
    Aggregates,
    MeanStd,
    Rate,
    Spread,
    aggregate,
)
from tooluse.report.stats import newcombe_difference
from tooluse.report.table import Table
from tooluse.report.tables import fmt_mean, fmt_num, fmt_rate, fmt_spread

__all__ = ["Change", "Quantity", "changes", "compare", "compare_aggregates", "quantities"]

Leaf = Rate | Spread | MeanStd
FLAG = "no overlap"
_SECTIONS = ("Trials", "Table 6.1", "Table 6.3", "Table 6.6", "Section 6.3", "Binding",
             "Figure 6.7", "IK", "BiRRT", "Follow")


@dataclass(frozen=True)
class Quantity:
    """One number of the tables: its leaf and unit (``scale`` converts it for display)."""

    leaf: Leaf
    unit: str = ""
    scale: float = 1.0


def quantities(agg: Aggregates) -> dict[tuple[str, str, str], Quantity]:
    """Every number of ``agg`` by (section, row, quantity)."""
    q: dict[tuple[str, str, str], Quantity] = {}
    for s in agg.status:
        q[("Trials", f"{s.experiment} {s.task}", "ok of trials")] = Quantity(Rate(s.ok, s.n))
    for r in agg.table_6_1:
        for c in CONSTRAINTS:
            q[("Table 6.1", r.task, c)] = Quantity(r.rate(c))
    for r in agg.table_6_3:
        for lv in r.levels:
            for j, m in enumerate(r.passing[lv]):
                q[("Table 6.3", f"{r.task} {lv}", f"w{j}")] = Quantity(m)
    for r in agg.table_6_6:
        for c in TIMED:
            for o in ("success", "failure"):
                q[("Table 6.6", r.task, f"{c} {o} time")] = Quantity(r.seconds[c][o], "s")
    for t in agg.transit:
        row = f"{t.task} {t.variable}"
        q[("Section 6.3", row, "found")] = Quantity(t.success)
        q[("Section 6.3", row, "time")] = Quantity(t.seconds, "s")
        q[("Section 6.3", row, "length")] = Quantity(t.length_rad, "rad")
    for b in agg.binding:
        for c, rate in b.rates.items():
            q[("Binding", f"{b.task} × {b.scale:g}", c)] = Quantity(rate)
    for s in agg.solve:
        row = f"{s.task} {s.engine}"
        q[("Figure 6.7", row, "solved")] = Quantity(s.solved)
        q[("Figure 6.7", row, "total time")] = Quantity(s.total_seconds, "s")
        for c in CATEGORIES:
            q[("Figure 6.7", row, f"{c} mean time")] = Quantity(s.seconds[c], "s")
            q[("Figure 6.7", row, f"{c} mean count")] = Quantity(s.counts[c])
    for i in agg.ik:
        row = f"{i.task} {i.solver}"
        q[("IK", row, "solved")] = Quantity(i.solved)
        q[("IK", row, "time per target")] = Quantity(i.seconds, "ms", 1e3)
        q[("IK", row, "distinct")] = Quantity(i.distinct)
    for b in agg.birrt:
        row = f"{b.task} {b.planner} {b.problem}"
        q[("BiRRT", row, "found")] = Quantity(b.success)
        q[("BiRRT", row, "time")] = Quantity(b.seconds, "s")
        q[("BiRRT", row, "length")] = Quantity(b.length_rad, "rad")
    for f in agg.follow:
        q[("Follow", f.task, "found")] = Quantity(f.success)
        q[("Follow", f.task, "time")] = Quantity(f.seconds, "s")
        q[("Follow", f.task, "Fréchet distance")] = Quantity(f.frechet_m, "mm", 1e3)
    return q


@dataclass(frozen=True)
class Change:
    """One number in both stores (either may be None: absent from that store)."""

    section: str
    row: str
    quantity: str
    this: Quantity | None
    other: Quantity | None
    change: str
    flagged: bool
    raw: dict[str, Any]


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return a[0] <= b[1] and b[0] <= a[1]


def _fmt(q: Quantity | None) -> str:
    if q is None:
        return "absent"
    leaf = q.leaf
    if isinstance(leaf, Rate):
        return fmt_rate(leaf)
    if isinstance(leaf, Spread):
        return fmt_spread(leaf, q.unit, n=True, scale=q.scale)
    return fmt_mean(leaf, q.unit) + f" (n={leaf.n})"


def _signed(x: float, ref: float | None = None) -> str:
    return ("+" if x >= 0 else "−") + fmt_num(abs(x), abs(ref) if ref else None)


def _change(a: Quantity, b: Quantity) -> tuple[str, bool, dict[str, Any]]:
    la, lb = a.leaf, b.leaf
    if isinstance(la, Rate) and isinstance(lb, Rate):
        if not la.n or not lb.n:
            return "no trials", False, {}
        d, lo, hi = newcombe_difference(la.k, la.n, lb.k, lb.n)
        flag = not _overlap(la.interval, lb.interval)
        text = f"{100 * d:+.0f} pp (95 % CI {100 * lo:+.0f} to {100 * hi:+.0f} pp)"
        return text, flag, {"difference": d, "difference_lo": lo, "difference_hi": hi}
    if isinstance(la, Spread) and isinstance(lb, Spread):
        if (la.median is None or lb.median is None or la.q1 is None or la.q3 is None
                or lb.q1 is None or lb.q3 is None):
            return "no values", False, {}
        d = (la.median - lb.median) * a.scale
        flag = not _overlap((la.q1, la.q3), (lb.q1, lb.q3))
        ratio = la.median / lb.median if lb.median else None
        text = f"{_signed(d)} {a.unit}".rstrip()
        if ratio is not None:
            text += f" (× {ratio:.2f})"
        return text + "; IQRs " + ("apart" if flag else "overlap"), flag, {
            "difference": d, "ratio": ratio}
    if isinstance(la, MeanStd) and isinstance(lb, MeanStd):
        if la.mean is None or lb.mean is None or la.std is None or lb.std is None:
            return "no values", False, {}
        d = (la.mean - lb.mean) * a.scale
        half = 1.959964 * (la.std ** 2 / la.n + lb.std ** 2 / lb.n) ** 0.5 * a.scale
        flag = not _overlap(la.interval, lb.interval)
        text = f"{_signed(d)} ± {fmt_num(half, d or half)} {a.unit}".rstrip()
        return text, flag, {"difference": d, "difference_half_width": half}
    return "different kinds", False, {}


def changes(agg_a: Aggregates, agg_b: Aggregates) -> list[Change]:
    """Every number of either store, with its change from B to A."""
    qa, qb = quantities(agg_a), quantities(agg_b)
    order = {s: i for i, s in enumerate(_SECTIONS)}
    keys = list(dict.fromkeys([*qa, *qb]))
    keys.sort(key=lambda k: order.get(k[0], len(order)))  # stable: A's order within a section
    out = []
    for key in keys:
        a, b = qa.get(key), qb.get(key)
        if a is None or b is None:
            text, flag, raw = ("only in this store" if b is None else "only in the other store",
                               False, {})
        else:
            text, flag, raw = _change(a, b)
        out.append(Change(*key, this=a, other=b, change=text, flagged=flag, raw=raw))
    return out


def _slug(section: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in section.lower()).strip("_")


def compare_aggregates(agg_a: Aggregates, agg_b: Aggregates, name_a: str = "this",
                       name_b: str = "other") -> list[Table]:
    """The comparison tables: a summary (per section, numbers compared, flagged, in one store
    only), then one table per section with every number."""
    cs = changes(agg_a, agg_b)
    sections = list(dict.fromkeys(c.section for c in cs))
    summary_rows, tables = [], []
    for sec in sections:
        these = [c for c in cs if c.section == sec]
        both = [c for c in these if c.this is not None and c.other is not None]
        flagged = [c for c in both if c.flagged]
        summary_rows.append([sec, str(len(both)), str(len(flagged)),
                             str(sum(c.other is None for c in these)),
                             str(sum(c.this is None for c in these)),
                             "; ".join(f"{c.row} {c.quantity}" for c in flagged[:4])
                             + (" …" if len(flagged) > 4 else "") or "—"])
        rows, raw = [], []
        for c in these:
            rows.append([c.row, c.quantity, _fmt(c.this), _fmt(c.other), c.change,
                         FLAG if c.flagged else ""])
            raw.append({"section": c.section, "row": c.row, "quantity": c.quantity,
                        "this": _fmt(c.this), "other": _fmt(c.other), "change": c.change,
                        "flagged": c.flagged, **c.raw})
        tables.append(Table(f"compare_{_slug(sec)}", f"Comparison, {sec}: {name_a} vs {name_b}",
                            ["Row", "Quantity", f"This ({name_a})", f"Other ({name_b})",
                             "Change (this − other)", "Flag"], rows,
                            [f"'{FLAG}': the two intervals (Wilson for rates, IQR for medians, "
                             "95 % for means) do not overlap. Change: rates in percentage points "
                             "with Newcombe's 95 % interval; medians with the ratio; means ± the "
                             "95 % half-width of the difference. Means are shown as mean ± "
                             "std."], raw))
    summary = Table("compare", f"Comparison: {name_a} vs {name_b}",
                    ["Section", "Compared", "Flagged", f"Only in {name_a}", f"Only in {name_b}",
                     "Flagged numbers"], summary_rows,
                    [f"this = {name_a} (A), other = {name_b} (B); a change is A − B. Rates: "
                     "Newcombe's interval of the difference; medians: both IQRs; means: "
                     "normal-approximation intervals."])
    return [summary, *tables]


def compare(records_a: Sequence[TrialRecord], records_b: Sequence[TrialRecord],
            name_a: str = "this", name_b: str = "other") -> list[Table]:
    """The change of every number of the tables from store B (``records_b``, other) to
    store A (``records_a``, this): :func:`compare_aggregates` of their aggregates."""
    return compare_aggregates(aggregate(records_a), aggregate(records_b), name_a, name_b)
