"""The plain numbers every experiment's aggregation is made of, and how records are grouped.

Pure functions of the records (no I/O, no randomness). Every aggregate row carries the
:class:`Tally` of the trials it summarises (``n``, ``ok``, ``failed``, ``errors``,
``timeouts``): a trial that failed, raised or timed out is counted and shown, never dropped.
Two conventions, stated in the tables' notes too:

- what a trial *measures about a grasp* (Table 6.1, Table 6.6, the binding sweep, Table 6.3)
  is counted over the trials that measured it (``status`` ok or failed with a result); a trial
  that raised or timed out is "not measured" and shown as such;
- what a trial *tries to achieve* (a plan, a path, an IK solution) is a success only when it
  did: a trial that raised or timed out counts as not successful, out of all trials.

Units: times in s, path lengths in rad of joint space, distances in m.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from tooluse.bench.record import TrialRecord
from tooluse.report.stats import mean_interval, mean_std, median_iqr, wilson
from tooluse.report.thesis import TASKS

__all__ = ["Counted", "MeanStd", "Rate", "Spread", "Tally", "finished", "group", "missing",
           "ordered_tasks"]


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

    def __add__(self, other: Tally) -> Tally:
        return Tally(self.n + other.n, self.ok + other.ok, self.failed + other.failed,
                     self.errors + other.errors, self.timeouts + other.timeouts)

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


def _finite(values: Iterable[float | None]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(float(v))]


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
        vals = _finite(values)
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
        vals = _finite(values)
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


@dataclass(frozen=True, kw_only=True)
class Counted:
    """A row of an aggregate: its task and the tally of the trials behind it."""

    task: str
    tally: Tally

    @property
    def n(self) -> int:
        return self.tally.n


def ordered_tasks(tasks: Iterable[str]) -> list[str]:
    """Tasks in the thesis's order (Table 6.1), then any others alphabetically; a task on
    another robot (``task@robot``) after the task on its own."""
    order = {t: i for i, t in enumerate(TASKS)}

    def key(t: str) -> tuple[int, str, str]:
        base, _, robot = t.partition("@")
        return (order.get(base, len(order)), base, robot)

    return sorted(set(tasks), key=key)


def group(records: Iterable[TrialRecord], *keys: Callable[[TrialRecord], str]
          ) -> dict[tuple[str, ...], list[TrialRecord]]:
    """Records grouped by ``keys`` (the first the task), in the thesis's task order and then
    by the other keys; store order within a group."""
    out: dict[tuple[str, ...], list[TrialRecord]] = defaultdict(list)
    for r in records:
        out[tuple(k(r) for k in keys)].append(r)
    order = {t: i for i, t in enumerate(ordered_tasks(k[0] for k in out))}
    return {k: out[k] for k in sorted(out, key=lambda k: (order[k[0]], *k[1:]))}


def missing(records: Sequence[TrialRecord], expected: int | None) -> int:
    """How many of the trial indices ``0 .. expected - 1`` have no record (0 when the params
    do not say how many to expect)."""
    have = {r.index for r in records}
    return sum(1 for i in range(expected or 0) if i not in have)


def finished(records: Sequence[TrialRecord]) -> list[Any]:
    """The results of the trials that have one (ok, or failed having measured something)."""
    return [r.result for r in records if r.result is not None]
