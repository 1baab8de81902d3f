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
from tooluse.report.analysis import Analysis, analyse
from tooluse.report.fmt import fmt_mean, fmt_num, fmt_rate, fmt_spread
from tooluse.report.rows import MeanStd, Rate, Spread
from tooluse.report.stats import newcombe_difference
from tooluse.report.table import Table
from tooluse.report.view import Quantity, views

__all__ = ["FLAG", "Change", "changes", "compare", "compare_analyses", "quantities"]

FLAG = "no overlap"


def quantities(a: Analysis) -> dict[tuple[str, str, str], Quantity]:
    """Every number of ``a`` by (section, row, quantity): the trials per experiment and task
    (section ``trials``), then each experiment's view's quantities (section: the experiment's
    name)."""
    q: dict[tuple[str, str, str], Quantity] = {}
    for s in a.status:
        q[("trials", f"{s.experiment} {s.task}", "ok of trials")] = Quantity(
            Rate(s.tally.ok, s.n))
    for v, agg in a.parts:
        for (row, quantity), value in v.quantities(agg).items():
            q[(v.experiment, row, quantity)] = value
    return q


def _titles() -> dict[str, str]:
    """Section -> its title, in catalogue order."""
    return {"trials": "Trials", **{v.experiment: v.title for v in views()}}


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


def changes(a: Analysis, b: Analysis) -> list[Change]:
    """Every number of either store, with its change from B to A (sections in catalogue
    order)."""
    qa, qb = quantities(a), quantities(b)
    order = {s: i for i, s in enumerate(_titles())}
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


def compare_analyses(a: Analysis, b: Analysis, name_a: str = "this",
                     name_b: str = "other") -> list[Table]:
    """The comparison tables: a summary (per section, numbers compared, flagged, in one store
    only), then one table per section with every number."""
    cs = changes(a, b)
    sections = list(dict.fromkeys(c.section for c in cs))
    titles = _titles()
    summary_rows, tables = [], []
    for sec in sections:
        these = [c for c in cs if c.section == sec]
        both = [c for c in these if c.this is not None and c.other is not None]
        flagged = [c for c in both if c.flagged]
        summary_rows.append([titles.get(sec, sec), str(len(both)), str(len(flagged)),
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
        tables.append(Table(f"compare_{sec}",
                            f"Comparison, {titles.get(sec, sec)}: {name_a} vs {name_b}",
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
    store A (``records_a``, this): :func:`compare_analyses` of their analyses."""
    return compare_analyses(analyse(records_a), analyse(records_b), name_a, name_b)
