"""Cells for people and raw numbers for machines, shared by every experiment's tables.

A median with its quartiles ``"0.41 s [0.30, 0.52]"``, a rate with its 95 % Wilson interval
``"45/50 (90 %, 95 % CI 79-96 %)"``, a mean with its standard deviation ``"8.70 ± 0.95"``;
where the thesis has the number, ``"ours / thesis"``. The ``*_raw`` helpers give the same
numbers unformatted for a table's CSV.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from tooluse.report.rows import MeanStd, Rate, Spread, Tally
from tooluse.report.table import Table

__all__ = ["DASH", "MEASURED_NOTE", "SUCCESS_NOTE", "Col", "fmt_mean", "fmt_num", "fmt_rate",
           "fmt_spread", "mean_raw", "pct", "plural", "rate_raw", "spread_raw", "tabulate",
           "tally_cell", "tally_raw"]

DASH = "—"
MEASURED_NOTE = ("Counted over the grasps measured (trials ok or failed with a result); trials "
                 "that raised or timed out are 'not measured' and listed, and 'missing' are "
                 "grasp indices below params n_grasps with no record.")
SUCCESS_NOTE = ("A trial that raised or timed out counts as not successful: rates are out of "
                "all trials. Rates with their 95 % Wilson score interval; times as median "
                "[quartiles] over the trials that reported them.")


def plural(n: int, word: str, words: str | None = None) -> str:
    """``"1 trial"``, ``"2 trials"`` (``words``: the plural when it is not ``word + "s"``)."""
    return f"{n} {word if n == 1 else (words or word + 's')}"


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


def pct(x: float) -> str:
    return f"{100 * x:.0f}"


def fmt_rate(r: Rate, ci: bool = True) -> str:
    """``"45/50 (90 %, 95 % CI 79-96 %)"``; without ``ci`` ``"45/50 (90 %)"``; ``"0/0"`` for
    no trials."""
    if r.n == 0 or r.p is None:
        return f"{r.k}/0"
    if not ci:
        return f"{r.k}/{r.n} ({pct(r.p)} %)"
    lo, hi = r.interval
    return f"{r.k}/{r.n} ({pct(r.p)} %, 95 % CI {pct(lo)}-{pct(hi)} %)"


def fmt_mean(m: MeanStd, unit: str = "") -> str:
    """``"8.70 ± 0.95"`` (mean ± sample std); a dash for no values."""
    if m.n == 0 or m.mean is None or m.std is None:
        return DASH
    u = f" {unit}" if unit else ""
    return f"{fmt_num(m.mean)} ± {fmt_num(m.std, m.mean)}{u}"


def tally_cell(t: Tally) -> str:
    """``"25 trials, 1 failed"``: the trials and those not ok."""
    parts = [plural(t.n, "trial")]
    parts += [f"{v} {name}" for v, name in ((t.failed, "failed"), (t.errors, "error"),
                                             (t.timeouts, "timeout")) if v]
    return ", ".join(parts)


def tally_raw(t: Tally) -> dict[str, int]:
    return {"trials": t.n, "ok": t.ok, "failed": t.failed, "errors": t.errors,
            "timeouts": t.timeouts}


def rate_raw(prefix: str, r: Rate) -> dict[str, Any]:
    lo, hi = r.interval
    return {f"{prefix}_k": r.k, f"{prefix}_n": r.n, f"{prefix}_p": r.p,
            f"{prefix}_lo": lo if r.n else None, f"{prefix}_hi": hi if r.n else None}


def spread_raw(prefix: str, s: Spread) -> dict[str, Any]:
    return {f"{prefix}_n": s.n, f"{prefix}_median": s.median, f"{prefix}_q1": s.q1,
            f"{prefix}_q3": s.q3}


def mean_raw(prefix: str, m: MeanStd) -> dict[str, Any]:
    return {f"{prefix}_n": m.n, f"{prefix}_mean": m.mean, f"{prefix}_std": m.std}


@dataclass(frozen=True)
class Col:
    """A column of a table: its header, the prefix of its raw CSV fields and how to get its
    value from a row. A value is shown and kept by its kind: a :class:`Rate` (``fmt_rate``,
    ``ci``), a :class:`Spread` (``fmt_spread`` in ``unit`` times ``scale``, ``decimals``), a
    :class:`MeanStd` (``fmt_mean``), a :class:`Tally` (``tally_cell``), an int as it is, a
    float by ``fmt_num``, a string as it is, None as a dash."""

    header: str
    key: str
    get: Callable[[Any], Any]
    unit: str = "s"
    scale: float = 1.0
    ci: bool = True
    decimals: int | None = None

    def cell(self, row: Any) -> str:
        v = self.get(row)
        if isinstance(v, Rate):
            return fmt_rate(v, ci=self.ci)
        if isinstance(v, Spread):
            return fmt_spread(v, self.unit, scale=self.scale, decimals=self.decimals)
        if isinstance(v, MeanStd):
            return fmt_mean(v)
        if isinstance(v, Tally):
            return tally_cell(v)
        if isinstance(v, int) and not isinstance(v, bool):
            return str(v)
        if isinstance(v, float):
            return fmt_num(v)
        return DASH if v is None or v == "" else str(v)

    def raw(self, row: Any) -> dict[str, Any]:
        v = self.get(row)
        if isinstance(v, Rate):
            return rate_raw(self.key, v)
        if isinstance(v, Spread):
            return spread_raw(self.key, v)
        if isinstance(v, MeanStd):
            return mean_raw(self.key, v)
        if isinstance(v, Tally):
            return tally_raw(v)
        return {self.key: v}


def tabulate(key: str, title: str, cols: Sequence[Col], rows: Iterable[Any],
             notes: Sequence[str] = ()) -> Table:
    """A :class:`~tooluse.report.table.Table` of ``rows`` with one cell per column, the raw
    numbers of every column for its CSV, and its rates, spreads and means as the table's
    ``numbers``: the row named by its string cells, the quantity by its column's header."""
    rows = list(rows)
    numbers = []
    for r in rows:
        values = [(c, c.get(r)) for c in cols]
        label = " ".join(v for _, v in values if isinstance(v, str) and v)
        numbers += [(label, c.header, v, c.unit if isinstance(v, Spread) else "", c.scale)
                    for c, v in values if isinstance(v, Rate | Spread | MeanStd)]
    return Table(key, title, [c.header for c in cols], [[c.cell(r) for c in cols] for r in rows],
                 list(notes), [{k: v for c in cols for k, v in c.raw(r).items()} for r in rows],
                 numbers)
