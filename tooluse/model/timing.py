"""The timing law of an execution, the same in every simulator: a path's configurations are
joined by straight joint motions, stopping where the path turns, each stretch between stops a
rest-to-rest trapezoidal profile of its max-norm arc length (at most the speed asked and
:data:`ACCEL_RAD_S2`); through the straighter waypoints between stops the motion flows on a
parabolic blend, so the commanded joint velocity is continuous; and the times an execution
holds still and ramps its load. Pure numpy. Units: s, rad.

Path parameter ``s`` (rad): the max-norm arc length of the polyline, segment ``k`` from
waypoint ``k`` to ``k + 1`` with direction ``d_k = D_k / max|D_k|`` (max-norm 1). A flowed
waypoint ``i`` is replaced, for ``|s - s_i| <= w_i``, by the quadratic Bezier from
``Q_i - w_i d_{i-1}`` through control point ``Q_i`` to ``Q_i + w_i d_i``: its tangent
``dq/ds`` goes linearly from ``d_{i-1}`` to ``d_i`` (max-norm at most 1, so no joint is
faster than ``ds/dt``) and its curvature is ``d2q/ds2 = (d_i - d_{i-1}) / (2 w_i)``. The
half-width ``w_i = v^2 max|d_i - d_{i-1}| / (2 a)`` makes the turning acceleration
``(ds/dt)^2 d2q/ds2`` at most ``a`` in every joint at the cruise speed ``v``, unless half
of either adjacent segment is shorter (then the blend is that wide and its turning
acceleration larger: :func:`peak_motions` counts it). The blend leaves the polyline by
at most ``w_i max|d_i - d_{i-1}| / 4`` rad at ``Q_i`` (:func:`blend_deviation`): a few
1e-5 rad at the default speed. Before the blends (issue 23) the velocity turned within one
step at such waypoints and the motors' feedback spiked there (validate measured joint 6 at
0.95 of its limit where the static torque and the margin were 0.73).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ACCEL_RAD_S2", "CORNER_COS", "MODEL_RESERVE", "RAMP_S", "SATURATION_RATIO",
           "SETTLE_S", "SPEED_RAD_S", "blend_deviation", "peak_motions", "segment_motions", "timed",
           "trapezoid"]

Array = NDArray[np.float64]

SPEED_RAD_S = 0.5
"""The fastest joint's peak speed of an execution unless asked otherwise (``tooluse simulate
--speed``), rad/s; the torque check's dynamic margin is for it."""
ACCEL_RAD_S2 = 1.5
"""Peak joint acceleration, rad/s^2: the inertial torques it asks stay a few per cent of the
Panda's limits, so the execution is close to quasi-static."""
RAMP_S = 0.5
"""Time over which the task wrench rises from 0 to its full value at the start of the
action (and falls back after its end), s."""
SETTLE_S = 0.3
"""Time held still at the start, after each gripper change and at the end, s."""
SATURATION_RATIO = 0.999
"""A joint whose torque reaches this fraction of its limit is saturated: the simulators' torque
fault (:data:`tooluse.sim.result.FAULT_RATIO` is this), and the bound of the torque check
with its dynamic margin, so that a plan it passes does not fault by definition."""
MODEL_RESERVE = 0.03
"""The fraction of each torque limit the torque check with its dynamic margin holds back for
what its model leaves out (the motors' feedback on the tracking error, the torques between
the sampled configurations): the check's bound is ``SATURATION_RATIO - MODEL_RESERVE``.
Sized from a measurement: validate's ``torque_on`` plans of screw_driving, wrench_turning and
knife_cutting (55 plans, made at 4 x hard by the check with velocity products and blends,
reserve 0) executed in both simulators: the execution's peak less the check's bound, at the
joint the check puts nearest its limit, was at most +0.021 with the URDF's inertias, the
ones the check models (the wrench's median +0.016). With Gaz et al.'s identified inertias,
an arm the check does not model, it reached +0.028 there and +0.034 in the store's plans:
the reserve is for the modelled arm. The report's ``validate_engines`` table ("Over the
check") shows it for the plans in the store."""
CORNER_COS = math.cos(math.radians(3.0))
"""Where a path turns by more than 3 degrees (in joint space) at a waypoint, it stops there;
through straighter waypoints (a straight motion's many short edges) it flows at speed, on a
blend."""


def trapezoid(L: float, v: float, a: float) -> tuple[float, Any]:
    """Duration and ``s(t) -> (s, sdot)`` of a rest-to-rest trapezoidal profile over ``L``."""
    if v * v / a >= L:  # triangular
        tp = math.sqrt(L / a)
        T = 2 * tp

        def tri(t: float) -> tuple[float, float]:
            if t < tp:
                return 0.5 * a * t * t, a * t
            r = max(T - t, 0.0)
            return L - 0.5 * a * r * r, a * r

        return T, tri
    ta = v / a
    T = L / v + ta

    def trap(t: float) -> tuple[float, float]:
        if t < ta:
            return 0.5 * a * t * t, a * t
        if t < T - ta:
            return 0.5 * a * ta * ta + v * (t - ta), v
        r = max(T - t, 0.0)
        return L - 0.5 * a * r * r, a * r

    return T, trap


@dataclass(frozen=True)
class _Polyline:
    """A path's geometry as the timing law sees it: the waypoints ``Q`` (m, n) left after
    dropping zero-length segments, their indices ``kept`` (m,) in the path given, the
    segments' max-norm lengths ``seg`` (m - 1,) and cumulative ``cum`` (m,), directions
    ``D`` (m - 1, n) and ``d = D / seg``, the stops (waypoint indices, the ends among them)
    and the blend half-widths ``w`` (m,) (0 at stops)."""

    Q: Array
    kept: NDArray[np.intp]
    seg: Array
    cum: Array
    D: Array
    d: Array
    stops: list[int]
    w: Array


def _polyline(Q: Array, speed: float, accel: float) -> _Polyline:
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    D = np.diff(Q, axis=0)
    seg = np.max(np.abs(D), axis=1) if len(D) else np.zeros(0)
    keep = seg > 1e-12
    kept = np.concatenate([[0], np.flatnonzero(keep) + 1]).astype(np.intp)
    Q, D, seg = Q[kept], D[keep], seg[keep]
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    d = D / seg[:, None] if len(seg) else D
    w = np.zeros(len(Q))
    if len(seg) < 2:
        return _Polyline(Q, kept, seg, cum, D, d, [0, len(seg)], w)
    u = D / np.linalg.norm(D, axis=1)[:, None]
    turns = np.einsum("ij,ij->i", u[:-1], u[1:]) < CORNER_COS
    stops = [0, *(np.flatnonzero(turns) + 1).tolist(), len(seg)]
    flowed = np.flatnonzero(~turns) + 1
    turn = np.max(np.abs(d[flowed] - d[flowed - 1]), axis=1)
    w[flowed] = np.minimum(speed * speed * turn / (2 * accel),
                           0.5 * np.minimum(seg[flowed - 1], seg[flowed]))
    return _Polyline(Q, kept, seg, cum, D, d, stops, w)


def blend_deviation(Q: Array, speed: float = SPEED_RAD_S) -> float:
    """The farthest (max-norm, rad) the timed motion along polyline ``Q`` (m, n) leaves it:
    a blend's midpoint, ``w_i max|d_i - d_{i-1}| / 4`` from its waypoint."""
    p = _polyline(Q, speed, ACCEL_RAD_S2)
    i = np.flatnonzero(p.w > 0)
    if not len(i):
        return 0.0
    return float(np.max(p.w[i] * np.max(np.abs(p.d[i] - p.d[i - 1]), axis=1) / 4))


def peak_motions(Q: Array, accel: float = ACCEL_RAD_S2,
                 speed: float = SPEED_RAD_S) -> tuple[Array, Array]:
    """The joint accelerations (rad/s^2) and velocities (rad/s) the timing law may ask
    together at each configuration of polyline ``Q`` (m, n): two arrays (m, 10, n), pair ``k``
    of each the same instant (the inertial torque ``M qdd + C(q, qd) qd`` keeps its size when
    both flip only where the velocity is zero: ``(-a d, 0)`` is ``(a d, 0)`` in size, and
    the pairs in motion are listed with either sign of ``qdd``):

    - ``(a d_{i-1}, 0)``, ``(a d_i, 0)``: the path parameter starting or stopping along the
      segment before or after (zero where there is none);
    - ``(±a d_{i-1} + c_i, v d_{i-1})``, ``(±a d_i + c_i, v d_i)``: at the cruise speed
      ``v = speed`` while speeding up or slowing down, with ``c_i = v^2 d2q/ds2`` the
      blend's turning acceleration at a flowed waypoint (zero at stops);
    - ``(±a d_{i-1}, v d_{i-1})``, ``(±a d_i, v d_i)``: the same on the straight stretches
      either side of the blend, where there is no turning acceleration (at a flowed waypoint
      ``M c_i`` can cancel the velocity product, so the blend's pairs alone do not bound the
      cruise next to it).

    Along a blend the acceleration is ``t(lam) sddot + c_i sdot^2 / v^2``, the velocity
    ``t(lam) sdot``, with the tangent ``t`` linear in ``lam`` between ``d_{i-1}`` and
    ``d_i``, ``|sddot| <= a`` and ``sdot <= v``; the torque is linear in (``sddot``,
    ``sdot^2``), so each joint's largest ``|M qdd + C qd|`` over that box is at its corners,
    listed here for ``lam`` = 0 and 1 (``M qdd`` is also convex in ``lam``, so for it these are
    a bound; the velocity product, quadratic in ``t``, is taken at the blend's ends, which
    differ by less than 3 degrees)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    acc_out, vel_out = np.zeros((2, len(Q), 10, Q.shape[1]))
    p = _polyline(Q, speed, accel)
    if not len(p.seg):
        return acc_out, vel_out
    acc, vel = np.zeros((2, len(p.Q), 10, Q.shape[1]))
    acc[1:, 0] = accel * p.d
    acc[:-1, 1] = accel * p.d
    c = np.zeros((len(p.Q), Q.shape[1]))
    i = np.flatnonzero(p.w > 0)
    c[i] = speed * speed * (p.d[i] - p.d[i - 1]) / (2 * p.w[i, None])
    acc[:, 2], acc[:, 3] = acc[:, 0] + c, -acc[:, 0] + c
    acc[:, 4], acc[:, 5] = acc[:, 1] + c, -acc[:, 1] + c
    acc[:, 6], acc[:, 7] = acc[:, 0], -acc[:, 0]
    acc[:, 8], acc[:, 9] = acc[:, 1], -acc[:, 1]
    vel[1:, 2] = vel[1:, 3] = vel[1:, 6] = vel[1:, 7] = speed * p.d
    vel[:-1, 4] = vel[:-1, 5] = vel[:-1, 8] = vel[:-1, 9] = speed * p.d
    acc[0, 2:4] = 0.0  # no segment before the first waypoint, none after the last
    acc[-1, 4:6] = 0.0
    # a dropped duplicate waypoint is where the kept one before it is
    fill = np.maximum.accumulate(np.where(np.isin(np.arange(len(Q)), p.kept),
                                          np.arange(len(Q)), 0))
    acc_out[p.kept], vel_out[p.kept] = acc, vel
    return acc_out[fill], vel_out[fill]


def segment_motions(Q: Array, accel: float = ACCEL_RAD_S2,
                    speed: float = SPEED_RAD_S) -> tuple[Array, Array]:
    """The accelerations and velocities the timing law may ask together inside each
    straight segment of polyline ``Q`` (m, n), away from the blends: two arrays
    (m - 1, 3, n), the pairs ``(a d, 0)``, ``(a d, v d)``, ``(-a d, v d)`` with ``d`` the
    segment's direction over its max-norm (zero for a segment of no length). A segment
    shorter than twice its blends' half-widths is all blend: its midpoint is where two blends
    meet, whose turning accelerations these pairs leave out (the waypoints' own pairs hold
    them, at the waypoints' configurations)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    D = np.diff(Q, axis=0)
    seg = np.max(np.abs(D), axis=1, keepdims=True) if len(D) else np.zeros((0, 1))
    d = np.divide(D, seg, out=np.zeros_like(D), where=seg > 1e-12)
    acc = np.stack([accel * d, accel * d, -accel * d], axis=1)
    vel = np.stack([np.zeros_like(d), speed * d, speed * d], axis=1)
    return acc, vel


def timed(Q: Array, speed: float) -> tuple[float, Any]:
    """Duration (s) and ``at(t) -> (q, qd)`` of polyline ``Q`` (k, n): the path parameter
    (max-norm arc length, rad) follows a trapezoidal profile between stops (the ends, and
    waypoints where the path turns: ``CORNER_COS``), at most ``speed`` and ``ACCEL_RAD_S2``;
    through the other waypoints the configuration follows a blend (module docstring), so
    ``qd`` is continuous and no joint is faster than ``speed``."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    p = _polyline(Q, speed, ACCEL_RAD_S2)
    if not len(p.seg):
        return 0.0, lambda t: (Q[-1], np.zeros(Q.shape[1]))
    Qk, cum, seg, D, d, w = p.Q, p.cum, p.seg, p.D, p.d, p.w
    sections = []  # (t_start, s_start, duration, profile)
    t = 0.0
    for a, b in itertools.pairwise(p.stops):
        T, prof = trapezoid(float(cum[b] - cum[a]), speed, ACCEL_RAD_S2)
        sections.append((t, float(cum[a]), T, prof))
        t += T
    total = t
    starts = np.array([x[0] for x in sections])
    last = len(seg) - 1

    def at(t: float) -> tuple[Array, Array]:
        if t >= total:
            return Qk[-1], np.zeros(Q.shape[1])
        t0, s0, _, prof = sections[int(np.searchsorted(starts, t, side="right")) - 1]
        sl, sd = prof(t - t0)
        x = s0 + sl
        k = int(np.clip(np.searchsorted(cum, x, side="right") - 1, 0, last))
        # the blend of the waypoint nearer x, if x is inside it
        i = k if x - cum[k] < cum[k + 1] - x else k + 1
        if w[i] > 0 and abs(x - cum[i]) < w[i]:
            lam = (x - cum[i] + w[i]) / (2 * w[i])
            a, c = Qk[i] - w[i] * d[i - 1], Qk[i] + w[i] * d[i]
            q = (1 - lam) ** 2 * a + 2 * lam * (1 - lam) * Qk[i] + lam * lam * c
            return q, sd * ((1 - lam) * d[i - 1] + lam * d[i])
        return Qk[k] + (x - cum[k]) / seg[k] * D[k], sd * d[k]

    return total, at
