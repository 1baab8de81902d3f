"""Force-aware path following on a layered graph of IK solutions (thesis §4.4, Fig. 4.3).

After Holladay, Salzman & Srinivasa, "Minimizing task space Fréchet error via efficient
incremental graph search" (RA-L 2019), without the densification step, with the thesis'
modifications: half of each layer's IK solutions are seeded from the previous layer, and an IK
solution is a vertex only if it passes a filter (the torque check of eq. 4.2, collisions, ...).

The planner is pure: it takes functions and a ``numpy.random.Generator``.

Why one module over 400 lines: the layers, the edge costs, the bottleneck search and its
report are one algorithm on one set of arrays, documented step by step below.

Conventions: poses are 4x4 ``T_world_ee`` (:mod:`tooluse.geometry.se3`), lengths in metres,
angles and joint values in radians; layer and waypoint indices are 0-based.

Algorithm
---------
1. **Layers.** Waypoint ``i`` of the reference ``(T_0, ..., T_{m-1})`` gets up to ``k`` IK
   solutions. For ``i > 0`` the first ``ceil(k/2)`` come from ``ceil(k/2)`` calls
   ``ik_fn(T_i, rng, seed=q, k=1)``, ``q`` running over the kept solutions of layer ``i-1`` in
   order (cycling when there are fewer); the remaining ``k - ceil(k/2)`` from one call
   ``ik_fn(T_i, rng, None, k - ceil(k/2))``. Layer 0, and a layer after an empty one, is all
   random (one call with ``k``). Solutions closer than ``1e-3`` rad (max-norm) to an earlier one
   are dropped as duplicates; the rest are filtered by ``valid_fn``. A :class:`LayerReport`
   records, per layer, the unique solutions (``ik_solutions == kept + sum(rejected)``).
2. **Edges.** Every pair ``(q_a in layer i, q_b in layer i+1)`` is a candidate edge. Its
   *cost* is the task-space deviation of the straight joint motion from the reference segment,

       ``cost(a, b) = max_{s in linspace(0, 1, S)} d(fk(q_a + s (q_b - q_a)),
       interp(T_i, T_{i+1}, s))``,

   with ``S = interpolation_steps``, ``d`` = :func:`~tooluse.geometry.frechet.pose_curve_distance`
   (``sqrt(|dp|^2 + (w angle)^2)``, ``w = rotation_weight_m`` m/rad) and ``interp`` =
   :func:`~tooluse.geometry.frechet.interpolate_poses` (lerp + slerp). The end points ``s = 0,
   1`` are included, so a vertex's own IK error counts. All candidate edges of a transition go
   through ONE batched ``fk_fn`` call. An edge is invalid when ``max |q_b - q_a| >
   max_joint_step`` (reason ``"joint_step"``), when its cost exceeds ``max_deviation_m``
   (``"deviation"``), when its cost is not finite (``"nonfinite"``), or when
   ``edge_fn(q_a, q_b, i)`` returns a reason.

   With ``max_sample_step`` (rad), an edge's cost is instead its *refined* cost: the same
   maximum over ``n = (S-1) r + 1`` samples, ``r = max(1, ceil(max|q_b - q_a| / ((S-1)
   max_sample_step)))``, so that consecutive samples are at most ``max_sample_step`` apart
   (max-norm) and the ``S`` coarse samples are among them. The coarse cost is then a lower
   bound of the refined one; the search (3.) runs on the bounds and refines the edges of the
   current best path lazily, as it checks ``edge_fn``: a refined cost that is larger replaces
   the bound (an edge over ``max_deviation_m`` is invalid) and the search is repeated. Since a
   bound never exceeds its cost, the path found is optimal for the refined costs.
3. **Search.** Among paths with one vertex per layer, minimise lexicographically (bottleneck
   cost = the largest edge cost, then total joint length ``sum |q_{i+1} - q_i|_2``). This is
   done exactly in two passes over the DAG: a min-max DP gives the optimal bottleneck ``B*``;
   then a shortest-path DP on the edges with ``cost <= B* + 1e-9`` gives the shortest of the
   bottleneck-optimal paths. (A single DP keeping a lexicographic best per vertex would not be
   exact: a prefix with a worse bottleneck but a shorter length can win once a later, larger
   edge dominates the bottleneck.) With ``lazy_edges`` (default), ``edge_fn`` is called only on
   the edges of the current best path (first failing edge invalidated, search repeated, as in
   LazySP); the result is the same as checking every edge up front, with far fewer calls. On
   failure every remaining edge is checked so the diagnostics are complete (unless
   ``complete_diagnostics`` is off).
4. **Fréchet error.** The dense path is the chosen joint path sampled at the same points per
   edge as its cost (``S``, or the refined ``n`` with ``max_sample_step``; shared end points
   once: ``M = (m-1)(S-1)+1`` rows without refinement), the dense reference is the reference
   sampled identically (:func:`dense_samples`); ``frechet_m`` is the discrete Fréchet
   distance (pose metric ``d`` above) between ``fk(dense_path)`` and the dense reference. The
   result is ``ok`` only if ``frechet_m <= tolerance_m``.

   Because both dense curves have the same length ``M`` and the index-wise coupling is one of
   the couplings, ``max(d_first, d_last) <= frechet_m <= bottleneck_m``: the Fréchet error
   never exceeds the bottleneck cost of the chosen path (equality is typical, it can be
   smaller when a re-timing of the curves matches better), and it is 0 on a path whose dense
   samples coincide with the reference.

Failures are values: a :class:`FollowResult` with ``ok=False`` and a reason. Exceptions are
raised only for malformed arguments (``ValueError``) or from the callbacks themselves.

Why one module of ~550 lines: it is one algorithm whose parts (layers, transitions, the two
exact dynamic programmes, lazy edge checks, diagnostics) share private data structures and are
only meaningful together; about 70 of its lines are this description.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tooluse.geometry.frechet import aligned_frechet, interpolate_poses, pose_curve_distance

__all__ = [
    "BOTTLENECK_TOL",
    "DUPLICATE_TOL",
    "EdgeFn",
    "FkFn",
    "FollowResult",
    "IkFn",
    "LayerReport",
    "ValidFn",
    "dense_samples",
    "edge_samples",
    "follow_path",
]

Array = NDArray[np.float64]

IkFn = Callable[[Array, np.random.Generator, "Array | None", int], Array]
"""``(T (4, 4), rng, seed (n,) | None, k) -> (k', n)`` IK solutions, ``k' <= k``."""
FkFn = Callable[[Array], Array]
"""``(Q (N, n)) -> (N, 4, 4)`` end-effector poses in the world frame."""
ValidFn = Callable[[Array, int], str]
"""``(q (n,), i) -> ""`` if acceptable at waypoint ``i``, else a short reason key."""
EdgeFn = Callable[[Array, Array, int], str]
"""``(q_a, q_b, i) -> ""`` if the motion between waypoints ``i`` and ``i+1`` is acceptable."""

DUPLICATE_TOL = 1e-3
"""Two IK solutions closer than this (rad, max-norm) are one."""
BOTTLENECK_TOL = 1e-9
"""Bottleneck costs (m) within this of the optimum count as ties, broken by joint length."""


@dataclass(frozen=True)
class LayerReport:
    """What happened at one waypoint.

    Attributes:
        index: waypoint (layer) index, 0-based.
        ik_solutions: distinct IK solutions found (after removing duplicates, before the
            filter); ``ik_solutions == kept + sum(rejected.values())``.
        kept: solutions that passed ``valid_fn`` (the layer's vertices).
        rejected: reason -> count, e.g. ``{"torque": 7, "collision": 1}``.
    """

    index: int
    ik_solutions: int
    kept: int
    rejected: dict[str, int]


@dataclass(frozen=True)
class FollowResult:
    """Outcome of :func:`follow_path`.

    Attributes:
        ok: a path was found and its Fréchet error is within the tolerance.
        reason: ``""`` when ok, else a human-readable explanation naming the layer, transition
            or error that failed.
        path: (m, n) one configuration per waypoint, or ``None`` when no path exists (it is
            returned when only the Fréchet tolerance fails).
        dense_path: (M, n) the path including the interpolated points used for checking,
            ``M = (m-1)(S-1)+1``, or ``None``.
        frechet_m: discrete Fréchet distance (m) between FK of ``dense_path`` and the densely
            interpolated reference; ``inf`` when there is no path.
        joint_length: ``sum_i |q_{i+1} - q_i|_2`` (rad) of ``path``; ``inf`` when no path.
        layers: one :class:`LayerReport` per waypoint.
        empty_layers: indices of the layers with no valid vertex.
        broken_transitions: ``(i, i+1)`` pairs with no valid edge at all (only evaluated when
            no layer is empty).
        seconds: wall-clock time of the call.
        bottleneck_m: the largest edge cost (m) along ``path`` (``inf`` when no path);
            ``frechet_m <= bottleneck_m``.
    """

    ok: bool
    reason: str
    path: Array | None
    dense_path: Array | None
    frechet_m: float
    joint_length: float
    layers: tuple[LayerReport, ...]
    empty_layers: tuple[int, ...]
    broken_transitions: tuple[tuple[int, int], ...]
    seconds: float
    bottleneck_m: float = math.inf


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def _format_counts(counts: Counter[str] | dict[str, int]) -> str:
    """``"torque: 7, collision: 1"``, most frequent first (ties alphabetical)."""
    items = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
    return ", ".join(f"{key}: {n}" for key, n in items)


def _as_solutions(raw: object, limit: int, n: int | None, where: str) -> Array:
    """IK output as an ``(k', n)`` array of finite rows, at most ``limit`` of them."""
    arr = np.asarray(raw, dtype=float)
    if arr.size == 0:
        return np.zeros((0, n if n is not None else 0))
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2:
        raise ValueError(f"{where}: ik_fn must return a (k, n) array, got shape {arr.shape}")
    if n is not None and arr.shape[1] != n:
        raise ValueError(f"{where}: ik_fn returned {arr.shape[1]} joints, expected {n}")
    arr = arr[np.all(np.isfinite(arr), axis=1)]
    return arr[:limit]


def _dedupe(Q: Array, tol: float = DUPLICATE_TOL) -> Array:
    """Rows of ``Q`` (N, n) in order, dropping each row within ``tol`` (max-norm) of a kept one."""
    kept: list[Array] = []
    for q in Q:
        if kept and float(np.min(np.max(np.abs(np.asarray(kept) - q), axis=1))) < tol:
            continue
        kept.append(q)
    return np.asarray(kept).reshape(len(kept), Q.shape[1])


def edge_samples(q_a: Array, q_b: Array, steps: int, max_sample_step: float | None) -> Array:
    """The interpolation parameters ``s`` (n,) in [0, 1] of one edge ``q_a -> q_b``.

    ``linspace(0, 1, steps)`` without ``max_sample_step``; with it, ``n = (steps-1) r + 1``
    evenly spaced values, ``r`` the smallest integer >= 1 for which consecutive samples are at
    most ``max_sample_step`` (rad, max-norm) apart. The ``steps`` coarse values are among them.
    """
    r = 1
    if max_sample_step is not None:
        span = float(np.max(np.abs(np.asarray(q_b, dtype=float) - np.asarray(q_a, dtype=float))))
        r = max(1, math.ceil(span / ((steps - 1) * float(max_sample_step)) - 1e-12))
    return np.linspace(0.0, 1.0, (steps - 1) * r + 1)


def dense_samples(path: Array, reference: Array, steps: int,
                  max_sample_step: float | None = None) -> tuple[Array, Array]:
    """A joint path and its reference sampled alike along each edge (:func:`edge_samples`).

    Args:
        path: (m, n) one configuration per waypoint (rad).
        reference: (m, 4, 4) the waypoint poses; between waypoints it is interpolated by
            :func:`~tooluse.geometry.frechet.interpolate_poses` (lerp + slerp).
        steps: samples per edge without refinement (>= 2, end points included).
        max_sample_step: optional largest joint change (rad, max-norm) between samples.

    Returns:
        ``(Q (M, n), T (M, 4, 4))``: the straight-line joint samples and the reference poses at
        the same parameters, each waypoint once.
    """
    path = np.asarray(path, dtype=float)
    reference = np.asarray(reference, dtype=float)
    Qs, Ts = [path[:1]], [reference[:1]]
    for t in range(len(path) - 1):
        s = edge_samples(path[t], path[t + 1], steps, max_sample_step)[1:]
        Qs.append(path[t] + s[:, None] * (path[t + 1] - path[t]))
        Ts.append(interpolate_poses(reference[t], reference[t + 1], s))
    return np.concatenate(Qs, axis=0), np.concatenate(Ts, axis=0)


@dataclass
class _Transition:
    """Candidate edges between layers ``i`` and ``i+1`` (mutable, internal).

    ``cost`` (a, b) is the deviation (m), ``inf`` where invalid (a lower bound until
    ``refined``); ``length`` (a, b) the joint distance; ``checked`` marks the edges whose
    ``edge_fn`` verdict is known (or not needed); ``refined`` those whose cost is final."""

    index: int
    cost: Array
    length: Array
    checked: NDArray[np.bool_]
    rejected: Counter[str]
    refined: NDArray[np.bool_]

    @property
    def candidates(self) -> int:
        return int(self.cost.size)

    def invalidate(self, a: int, b: int, reason: str) -> None:
        self.cost[a, b] = math.inf
        self.checked[a, b] = True
        self.rejected[reason] += 1


def _build_transition(
    i: int,
    A: Array,
    B: Array,
    T0: Array,
    T1: Array,
    s: Array,
    fk_fn: FkFn,
    w: float,
    max_joint_step: float | None,
    max_deviation_m: float | None,
) -> _Transition:
    """Costs of every edge ``A[a] -> B[b]``, one batched FK call for those still valid."""
    a, b = len(A), len(B)
    dq = B[None, :, :] - A[:, None, :]  # (a, b, n)
    length = np.linalg.norm(dq, axis=-1)
    cost = np.full((a, b), math.inf)
    checked = np.zeros((a, b), dtype=bool)
    rejected: Counter[str] = Counter()
    alive = np.ones((a, b), dtype=bool)
    if max_joint_step is not None:
        too_far = np.max(np.abs(dq), axis=-1) > max_joint_step
        alive &= ~too_far
        if too_far.any():
            rejected["joint_step"] += int(too_far.sum())
    ia, ib = np.nonzero(alive)
    if ia.size:
        S = len(s)
        Q = A[ia][:, None, :] + s[None, :, None] * dq[ia, ib][:, None, :]  # (E, S, n)
        poses = np.asarray(fk_fn(Q.reshape(-1, A.shape[1])), dtype=float)
        if poses.shape != (ia.size * S, 4, 4):
            raise ValueError(
                f"fk_fn returned shape {poses.shape} for {ia.size * S} configurations, "
                f"expected ({ia.size * S}, 4, 4)"
            )
        ref = interpolate_poses(T0, T1, s)  # (S, 4, 4)
        dev = pose_curve_distance(poses.reshape(ia.size, S, 4, 4), ref[None], w)  # (E, S)
        c = np.max(dev, axis=1)
        bad = ~np.all(np.isfinite(dev), axis=1)
        if bad.any():
            rejected["nonfinite"] += int(bad.sum())
        good = ~bad
        if max_deviation_m is not None:
            over = good & (c > max_deviation_m)
            if over.any():
                rejected["deviation"] += int(over.sum())
            good &= ~over
        cost[ia[good], ib[good]] = c[good]
    checked[~np.isfinite(cost)] = True
    return _Transition(i, cost, length, checked, rejected, ~np.isfinite(cost))


def _edge_cost(q_a: Array, q_b: Array, T0: Array, T1: Array, s: Array, fk_fn: FkFn,
               w: float) -> float:
    """Largest deviation (m) of the straight motion ``q_a -> q_b`` from the reference segment
    at the parameters ``s``; ``inf`` when not finite."""
    Q = q_a[None] + s[:, None] * (q_b - q_a)[None]
    poses = np.asarray(fk_fn(Q), dtype=float).reshape(len(s), 4, 4)
    dev = pose_curve_distance(poses, interpolate_poses(T0, T1, s), w)
    return float(np.max(dev)) if np.all(np.isfinite(dev)) else math.inf


def _search(trans: Sequence[_Transition], n0: int) -> tuple[list[int] | None, int, float]:
    """Lexicographic (bottleneck, joint length) optimum through the layers.

    Returns ``(vertex index per layer, -1, bottleneck)`` on success, or ``(None, t, inf)`` where
    ``t`` is the first transition after which no vertex is reachable."""
    bn = np.zeros(n0)
    for t, tr in enumerate(trans):
        bn = np.min(np.maximum(bn[:, None], tr.cost), axis=0)
        if not np.isfinite(bn).any():
            return None, t, math.inf
    best = float(np.min(bn))
    length = np.zeros(n0)
    back: list[NDArray[np.intp]] = []
    for tr in trans:
        allowed = tr.cost <= best + BOTTLENECK_TOL
        cand = np.where(allowed, length[:, None] + tr.length, math.inf)
        arg = np.argmin(cand, axis=0)
        length = cand[arg, np.arange(cand.shape[1])]
        back.append(arg)
    v = int(np.argmin(length))
    idx = [v]
    for arg in reversed(back):
        v = int(arg[v])
        idx.append(v)
    idx.reverse()
    return idx, -1, best


def _fail(
    reason: str,
    layers: list[LayerReport],
    empty: list[int],
    broken: list[tuple[int, int]],
    t_start: float,
) -> FollowResult:
    return FollowResult(
        ok=False,
        reason=reason,
        path=None,
        dense_path=None,
        frechet_m=math.inf,
        joint_length=math.inf,
        layers=tuple(layers),
        empty_layers=tuple(empty),
        broken_transitions=tuple(broken),
        seconds=time.perf_counter() - t_start,
    )


# --------------------------------------------------------------------------------------------
# the planner
# --------------------------------------------------------------------------------------------


def follow_path(
    reference: np.ndarray,
    *,
    ik_fn: IkFn,
    fk_fn: FkFn,
    valid_fn: ValidFn,
    edge_fn: EdgeFn | None = None,
    rng: np.random.Generator,
    k: int = 10,
    interpolation_steps: int = 8,
    rotation_weight_m: float = 0.1,
    tolerance_m: float = 0.01,
    max_joint_step: float | None = None,
    max_deviation_m: float | None = None,
    lazy_edges: bool = True,
    complete_diagnostics: bool = True,
    max_sample_step: float | None = None,
) -> FollowResult:
    """Plan a joint path whose end effector follows ``reference`` (see the module doc).

    Args:
        reference: (m, 4, 4) end-effector waypoint poses ``T_world_ee``, m >= 1.
        ik_fn: ``(T (4, 4), rng, seed (n,) | None, k) -> (k', n)`` IK solutions (``k' <= k``,
            0 rows when none; extra rows are ignored, non-finite rows dropped).
        fk_fn: ``(Q (N, n)) -> (N, 4, 4)`` end-effector poses, world frame.
        valid_fn: ``(q (n,), i) -> ""`` if ``q`` is acceptable at waypoint ``i``, else a short
            reason key (``"torque"``, ``"collision"``, ...).
        edge_fn: optional ``(q_a, q_b, i) -> ""`` if the straight joint motion ``q_a -> q_b``
            between waypoints ``i`` and ``i+1`` is acceptable, else a reason key.
        rng: the only source of randomness (passed to ``ik_fn``).
        k: IK solutions requested per layer (thesis: 10), >= 1.
        interpolation_steps: ``S >= 2`` samples per edge (end points included) for the edge
            deviation and the Fréchet evaluation.
        rotation_weight_m: metres per radian in the pose distance.
        tolerance_m: accepted Fréchet error (m).
        max_joint_step: optional bound (rad) on ``max |q_b - q_a|`` of an edge.
        max_deviation_m: optional bound (m) on an edge's cost; ``None`` keeps every edge (the
            bottleneck search already prefers small deviations).
        lazy_edges: call ``edge_fn`` only on the edges of candidate best paths (same result,
            fewer calls); ``False`` checks every candidate edge up front.
        complete_diagnostics: on failure, check every remaining edge so the reason names
            every broken transition (``False``: the reason is from the edges checked so far,
            which is cheaper when ``edge_fn`` is dear).
        max_sample_step: optional largest joint change (rad, max-norm) between the samples at
            which an edge's deviation and the Fréchet error are evaluated (refined lazily,
            see the module doc); ``None``: ``interpolation_steps`` samples per edge.

    Returns:
        A :class:`FollowResult`; planning failures are reported in it, never raised.
    """
    t_start = time.perf_counter()
    ref = np.asarray(reference, dtype=float)
    if ref.ndim != 3 or ref.shape[1:] != (4, 4) or len(ref) < 1:
        raise ValueError(f"follow_path: expected reference of shape (m, 4, 4), got {ref.shape}")
    if int(k) < 1:
        raise ValueError(f"follow_path: expected k >= 1, got {k}")
    if int(interpolation_steps) < 2:
        raise ValueError(
            f"follow_path: expected interpolation_steps >= 2, got {interpolation_steps}"
        )
    if max_sample_step is not None and not float(max_sample_step) > 0:
        raise ValueError(f"follow_path: expected max_sample_step > 0, got {max_sample_step}")
    k = int(k)
    m = len(ref)
    S = int(interpolation_steps)
    w = float(rotation_weight_m)
    s = np.linspace(0.0, 1.0, S)

    # ---- 1. layers ---------------------------------------------------------------------------
    layers: list[Array] = []
    reports: list[LayerReport] = []
    empty: list[int] = []
    n_dof: int | None = None
    n_seeded = math.ceil(k / 2)
    for i in range(m):
        T = ref[i]
        prev = layers[i - 1] if i > 0 else None
        chunks: list[Array] = []
        where = f"waypoint {i}"
        if prev is not None and len(prev):
            for j in range(n_seeded):
                seed = prev[j % len(prev)].copy()
                sol = _as_solutions(ik_fn(T, rng, seed, 1), 1, n_dof, where)
                chunks.append(sol)
                if sol.size and n_dof is None:
                    n_dof = sol.shape[1]
            n_random = k - n_seeded
        else:
            n_random = k
        if n_random > 0:
            sol = _as_solutions(ik_fn(T, rng, None, n_random), n_random, n_dof, where)
            chunks.append(sol)
            if sol.size and n_dof is None:
                n_dof = sol.shape[1]
        nonempty = [c for c in chunks if c.size]
        Q = _dedupe(np.concatenate(nonempty, axis=0)) if nonempty else np.zeros((0, n_dof or 0))
        rejected: Counter[str] = Counter()
        keep = []
        for q in Q:
            verdict = valid_fn(q.copy(), i)
            if verdict:
                rejected[str(verdict)] += 1
            else:
                keep.append(q)
        kept = np.asarray(keep).reshape(len(keep), Q.shape[1])
        layers.append(kept)
        reports.append(LayerReport(i, len(Q), len(kept), dict(rejected)))
        if not len(kept):
            empty.append(i)

    if empty:
        i0 = empty[0]
        rep = reports[i0]
        if rep.ik_solutions == 0:
            detail = "no IK solution"
        else:
            detail = (
                f"{rep.ik_solutions} IK solution{'s' if rep.ik_solutions != 1 else ''}, "
                f"all rejected ({_format_counts(rep.rejected)})"
            )
        more = f"; empty layers: {empty}" if len(empty) > 1 else ""
        return _fail(f"layer {i0} of {m} is empty: {detail}{more}", reports, empty, [], t_start)

    # ---- 2. edges ----------------------------------------------------------------------------
    trans = [
        _build_transition(
            t,
            layers[t],
            layers[t + 1],
            ref[t],
            ref[t + 1],
            s,
            fk_fn,
            w,
            max_joint_step,
            max_deviation_m,
        )
        for t in range(m - 1)
    ]

    def check(tr: _Transition, a: int, b: int) -> bool:
        """Run ``edge_fn`` on one unchecked edge; True if it is valid."""
        tr.checked[a, b] = True
        verdict = edge_fn(layers[tr.index][a].copy(), layers[tr.index + 1][b].copy(), tr.index)
        if verdict:
            tr.invalidate(a, b, str(verdict))
            return False
        return True

    def check_all() -> None:
        if edge_fn is None:
            return
        for tr in trans:
            for a, b in zip(*np.nonzero(~tr.checked), strict=True):
                check(tr, int(a), int(b))

    def refine(tr: _Transition, a: int, b: int) -> bool:
        """Replace the lower bound of one edge by its refined cost; True if it did not grow."""
        tr.refined[a, b] = True
        qa, qb = layers[tr.index][a], layers[tr.index + 1][b]
        s_ab = edge_samples(qa, qb, S, max_sample_step)
        if len(s_ab) == S:
            return True
        c = _edge_cost(qa, qb, ref[tr.index], ref[tr.index + 1], s_ab, fk_fn, w)
        if not math.isfinite(c):
            tr.invalidate(a, b, "nonfinite")
            return False
        if max_deviation_m is not None and c > max_deviation_m:
            tr.invalidate(a, b, "deviation")
            return False
        grew = c > tr.cost[a, b] + BOTTLENECK_TOL
        tr.cost[a, b] = max(c, float(tr.cost[a, b]))
        return not grew

    if max_sample_step is None:
        for tr in trans:
            tr.refined[:] = True
    if edge_fn is None:
        for tr in trans:
            tr.checked[:] = True
    elif not lazy_edges:
        check_all()

    # ---- 3. search ---------------------------------------------------------------------------
    if m == 1:
        poses = np.asarray(fk_fn(layers[0]), dtype=float).reshape(len(layers[0]), 4, 4)
        dev = np.nan_to_num(pose_curve_distance(poses, ref[0][None], w), nan=math.inf)
        idx: list[int] | None = [int(np.argmin(dev))]
        bottleneck = float(dev[idx[0]])
        t_fail = -1
    else:
        while True:
            idx, t_fail, bottleneck = _search(trans, len(layers[0]))
            if idx is None:
                break
            changed = False
            for tr in trans:
                a, b = idx[tr.index], idx[tr.index + 1]
                if not tr.refined[a, b] and not refine(tr, a, b):
                    changed = True
                    break
                if not tr.checked[a, b] and not check(tr, a, b):
                    changed = True
                    break
            if not changed:
                break

    if idx is None:
        if complete_diagnostics:
            check_all()
        broken = [(tr.index, tr.index + 1) for tr in trans if not np.isfinite(tr.cost).any()]
        if broken:
            tr = trans[broken[0][0]]
            more = f"; broken transitions: {broken}" if len(broken) > 1 else ""
            reason = (
                f"no valid edge between layers {tr.index} and {tr.index + 1} of {m} "
                f"({tr.candidates} candidate edge{'s' if tr.candidates != 1 else ''}, "
                f"all rejected: {_format_counts(tr.rejected)}){more}"
            )
        else:
            _, t_fail, _ = _search(trans, len(layers[0]))
            reason = (
                f"no connected path: no configuration of layer {t_fail + 1} of {m} is reachable "
                f"through valid edges from layer 0 (every transition has some valid edge)"
            )
        return _fail(reason, reports, [], broken, t_start)

    # ---- 4. dense path and Fréchet error -----------------------------------------------------
    path = np.stack([layers[i][v] for i, v in enumerate(idx)])
    dense, dense_ref = dense_samples(path, ref, S, max_sample_step)
    fk_dense = np.asarray(fk_fn(dense), dtype=float).reshape(len(dense), 4, 4)
    frechet = aligned_frechet(fk_dense, dense_ref, lambda a, b: np.nan_to_num(
        pose_curve_distance(a, b, w), nan=math.inf))
    joint_length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    ok = frechet <= tolerance_m
    reason = (
        "" if ok else (f"Fréchet error {frechet:.3g} m exceeds the tolerance {tolerance_m:.3g} m")
    )
    return FollowResult(
        ok=ok,
        reason=reason,
        path=path,
        dense_path=dense,
        frechet_m=frechet,
        joint_length=joint_length,
        layers=tuple(reports),
        empty_layers=(),
        broken_transitions=(),
        seconds=time.perf_counter() - t_start,
        bottleneck_m=bottleneck,
    )
