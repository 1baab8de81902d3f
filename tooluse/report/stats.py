"""The statistics of the report: Wilson score intervals for rates, medians with quartiles,
means with a normal-approximation interval, and the Newcombe interval of a difference of two
rates. Pure functions of their arguments; no randomness (no bootstrap)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["Z95", "mean_interval", "mean_std", "median_iqr", "newcombe_difference", "wilson"]

Z95 = 1.959964
"""The two-sided 95 % quantile of the standard normal distribution."""


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval ``(lo, hi)`` (fractions in [0, 1]) of ``k`` successes in
    ``n`` trials at ``z`` standard deviations (95 % by default); ``(0, 1)`` when ``n == 0``.

    ``p = k / n``, ``centre = (p + z²/2n) / (1 + z²/n)``,
    ``half = z / (1 + z²/n) · sqrt(p (1 - p) / n + z² / 4n²)``.
    """
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"wilson: need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n))
    lo = 0.0 if k == 0 else max(0.0, centre - half)  # exactly 0 and 1 at the ends, which
    hi = 1.0 if k == n else min(1.0, centre + half)  # rounding would miss by an ulp
    return (lo, hi)


def newcombe_difference(k1: int, n1: int, k2: int, n2: int,
                        z: float = Z95) -> tuple[float, float, float]:
    """The difference ``p1 - p2`` of two independent rates and its interval ``(d, lo, hi)``
    (fractions) by Newcombe's hybrid score method (his method 10), from the two Wilson
    intervals: ``lo = d - sqrt((p1 - l1)² + (u2 - p2)²)``,
    ``hi = d + sqrt((u1 - p1)² + (p2 - l2)²)``. A rate of no trials counts as p = 0.5 with
    the interval (0, 1)."""
    p1 = k1 / n1 if n1 else 0.5
    p2 = k2 / n2 if n2 else 0.5
    l1, u1 = wilson(k1, n1, z)
    l2, u2 = wilson(k2, n2, z)
    d = p1 - p2
    lo = d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2)
    hi = d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)
    return (d, max(-1.0, lo), min(1.0, hi))


def _array(values: Iterable[float]) -> np.ndarray:
    arr = np.asarray(list(values), dtype=float)
    if arr.ndim != 1:
        raise ValueError("expected a flat sequence of numbers")
    return arr


def median_iqr(values: Iterable[float]) -> tuple[float, float, float]:
    """``(median, q1, q3)`` of ``values`` (same unit as the values): numpy percentiles 50, 25
    and 75 with linear interpolation. Raises ``ValueError`` on no values."""
    arr = _array(values)
    if arr.size == 0:
        raise ValueError("median_iqr of no values")
    q1, med, q3 = np.percentile(arr, [25.0, 50.0, 75.0], method="linear")
    return (float(med), float(q1), float(q3))


def mean_std(values: Sequence[float] | Iterable[float]) -> tuple[float, float]:
    """``(mean, std)`` of ``values``; the sample standard deviation (ddof = 1), 0 for one
    value. Raises ``ValueError`` on no values."""
    arr = _array(values)
    if arr.size == 0:
        raise ValueError("mean_std of no values")
    std = float(arr.std(ddof=1)) if arr.size > 1 else 0.0
    return (float(arr.mean()), std)


def mean_interval(mean: float, std: float, n: int, z: float = Z95) -> tuple[float, float]:
    """The normal-approximation interval of a mean: ``mean ± z · std / sqrt(n)``; the whole
    line when ``n == 0``."""
    if n <= 0:
        return (-math.inf, math.inf)
    half = z * std / math.sqrt(n)
    return (mean - half, mean + half)
