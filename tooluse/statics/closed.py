"""Critical load scales in closed form, for a hand wrench that the load fixes (``reaction:
none``): the thesis's grasp models (eq. 4.1 and its two-pad and soft-finger variants) and the
joint torques.

The external wrench on the tool is ``fixed + s work`` (contact axes about the contact origin,
N and N·m); ``s*`` is the largest ``s`` in ``[0, S_MAX]`` up to which the model holds, 0 when it
does not hold at ``s = 0``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tooluse.statics.socp import S_MAX, TORSION_PER_RADIUS

__all__ = ["MODELS", "ball_scale", "grasp_scale", "soft_fingers_value", "torque_scale"]

Array = NDArray[np.float64]
MODELS = ("one_pad", "two_pads", "soft_fingers")
SCAN = 400
"""Scales tried (log-spaced in [1e-4, S_MAX], and 0) before bisecting the first crossing of
the soft-finger model, which is not convex in s."""


def ball_scale(a: Array, b: Array) -> Array:
    """The largest ``s`` in ``[0, S_MAX]`` with ``||a + s b|| <= 1`` for rows ``a``, ``b`` (K, d)
    (0 where ``||a|| > 1``)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    aa, ab, bb = (a * a).sum(1), (a * b).sum(1), (b * b).sum(1)
    disc = np.maximum(ab * ab - bb * (aa - 1.0), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(bb > 0, (-ab + np.sqrt(disc)) / bb, np.inf)
    return np.where(aa > 1.0, 0.0, np.clip(s, 0.0, S_MAX))


def _ellipsoid_axes(w: Array, n_eff: float, mu: float, r: float) -> Array:
    """``(f_x, f_z, m_y / k) / (mu n)`` of wrenches (K, 6): eq. 4.1's ellipsoid as a ball."""
    k = TORSION_PER_RADIUS * r
    return np.stack([w[:, 0], w[:, 2], w[:, 4] / k], axis=1) / (mu * n_eff)


def soft_fingers_value(w: Array, N: float, mu: float, r: float, width_m: float) -> Array:
    """The soft-finger limit-surface value of wrenches ``w`` (K, 6) (< 1 holds; infinite
    where a pad lifts off), as :func:`tooluse.constraints.stability.limit_surface_value`."""
    k = TORSION_PER_RADIUS * r
    n1, n2 = N + 0.5 * w[:, 1], N - 0.5 * w[:, 1]
    out = np.full(len(w), np.inf)
    for sign, n in ((1.0, n1), (-1.0, n2)):
        tx = 0.5 * w[:, 0] - sign * w[:, 5] / width_m
        tz = 0.5 * w[:, 2] + sign * w[:, 3] / width_m
        share = w[:, 4] * n / (n1 + n2)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = (tx * tx + tz * tz) / (mu * n) ** 2 + share ** 2 / (k * mu * n) ** 2
        v = np.where(n > 0, v, np.inf)
        out = np.where(np.isinf(out), v, np.maximum(out, v))
    return out


def grasp_scale(model: str, fixed: Array, work: Array, N: float, mu: float, r: float,
                width_m: float) -> Array:
    """``s*`` (K,) of grasp ``model`` (:data:`MODELS`) for external wrenches ``fixed + s work``
    (K, 6): a ball for ``one_pad`` (``N``) and ``two_pads`` (``2 N``), the first crossing of
    the value 1 (scan, then bisection to 1e-9 relative) for ``soft_fingers``."""
    fixed, work = np.atleast_2d(fixed), np.atleast_2d(work)
    if model in ("one_pad", "two_pads"):
        n_eff = N * (2.0 if model == "two_pads" else 1.0)
        return ball_scale(_ellipsoid_axes(fixed, n_eff, mu, r),
                          _ellipsoid_axes(work, n_eff, mu, r))
    if model != "soft_fingers":
        raise ValueError(f"model: expected one of {', '.join(MODELS)}, got {model!r}")
    grid = np.concatenate([[0.0], np.geomspace(1e-4, S_MAX, SCAN)])
    K = len(fixed)
    v = soft_fingers_value((fixed[:, None, :] + grid[None, :, None] * work[:, None, :])
                           .reshape(-1, 6), N, mu, r, width_m).reshape(K, len(grid))
    bad = ~(v < 1.0)
    j = np.where(bad.any(axis=1), np.argmax(bad, axis=1), len(grid))  # first crossing
    out = np.where(j == len(grid), S_MAX, 0.0)
    live = np.flatnonzero((j > 0) & (j < len(grid)))  # bisect these, all at once
    lo, hi = grid[j[live] - 1], grid[j[live]]
    for _ in range(60):
        if not len(live):
            break
        mid = 0.5 * (lo + hi)
        ok = soft_fingers_value(fixed[live] + mid[:, None] * work[live], N, mu, r,
                                width_m) < 1.0
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        done = hi - lo <= 1e-9 * hi
        out[live[done]] = lo[done]
        live, lo, hi = live[~done], lo[~done], hi[~done]
    out[live] = lo
    return out


def torque_scale(tau_fixed: Array, tau_work: Array, lim: Array) -> Array:
    """``s*`` (K,) of joint torques ``tau_fixed + s tau_work`` (K, n) within ``+-lim`` (n,)."""
    a, b = np.atleast_2d(tau_fixed), np.atleast_2d(tau_work)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(b > 0, (lim - a) / b, np.where(b < 0, (-lim - a) / b, np.inf))
    s = np.min(s, axis=1)
    return np.where(np.any(np.abs(a) > lim, axis=1), 0.0, np.clip(s, 0.0, S_MAX))
