"""The discrete Fréchet distance (Eiter & Mannila 1994) and pose-curve helpers, in pure numpy.

The discrete Fréchet distance between two sequences ``P = (p_0, ..., p_{m-1})`` and
``Q = (q_0, ..., q_{k-1})`` is the smallest, over all *couplings*, of the largest distance
between coupled points. A coupling is a sequence of index pairs ``(i, j)`` that starts at
``(0, 0)``, ends at ``(m-1, k-1)`` and advances each step by ``(1, 0)``, ``(0, 1)`` or
``(1, 1)``: both curves are walked forwards only (the monotonicity that distinguishes it from
the Hausdorff distance). It satisfies the recursion

    ``c(i, j) = max(d(p_i, q_j), min(c(i-1, j), c(i, j-1), c(i-1, j-1)))``,

with ``c(0, 0) = d(p_0, q_0)`` and ``c = inf`` outside the grid; the distance is
``c(m-1, k-1)``. It is symmetric, and always lies between the Hausdorff distance and the
largest index-wise distance ``max_i d(p_i, q_i)`` of equally long sequences (the identity
coupling is one coupling).

Poses (see :mod:`tooluse.geometry.se3`) are 4x4 matrices, lengths in metres, angles in
radians. :func:`pose_curve_distance` combines the two as ``sqrt(|dp|^2 + (w * angle)^2)``
with ``w`` metres per radian (0.1 m/rad by default, i.e. 1 rad of orientation error counts as
much as 10 cm of position error).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.geometry.se3 import rotation_log

__all__ = [
    "aligned_frechet",
    "discrete_frechet",
    "frechet_from_matrix",
    "interpolate_poses",
    "pose_curve_distance",
    "pose_distance_matrix",
]

Array = NDArray[np.float64]
DistFn = Callable[[np.ndarray, np.ndarray], ArrayLike]


def frechet_from_matrix(D: ArrayLike) -> float:
    """Discrete Fréchet distance from a precomputed ``(m, k)`` matrix ``D[i, j] = d(p_i, q_j)``.

    The O(m k) dynamic programme runs over anti-diagonals ``i + j = s``: every cell of one
    anti-diagonal depends only on the two before it, so each is one vectorised numpy step
    (``m + k - 1`` Python iterations in all, no loop over cells). ``m, k >= 1``; NaN entries
    are not allowed.
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] < 1 or D.shape[1] < 1:
        raise ValueError(f"frechet_from_matrix: expected a non-empty (m, k) matrix, got {D.shape}")
    if np.isnan(D).any():
        raise ValueError("frechet_from_matrix: the distance matrix contains NaN")
    m, k = D.shape
    # C[i + 1, j + 1] = c(i, j); the border is +inf except C[0, 0] = -inf, so that the
    # recursion gives c(0, 0) = D[0, 0] with no special case.
    C = np.full((m + 1, k + 1), np.inf)
    C[0, 0] = -np.inf
    for s in range(m + k - 1):
        i = np.arange(max(0, s - k + 1), min(m - 1, s) + 1)
        j = s - i
        best_prev = np.minimum(np.minimum(C[i, j + 1], C[i + 1, j]), C[i, j])
        C[i + 1, j + 1] = np.maximum(D[i, j], best_prev)
    return float(C[m, k])


def aligned_frechet(P: ArrayLike, Q: ArrayLike, dist: DistFn | None = None,
                    band: int = 8) -> float:
    """Exact discrete Fréchet distance of two sequences of one length ``m`` that are sampled
    alike (a path and its reference at the same parameters), without the full matrix.

    The identity coupling gives an upper bound; the dynamic programme runs on the band
    ``|i - j| <= K`` of the matrix only, giving ``F_K`` (an upper bound of the distance). Every
    coupling that leaves the band passes a cell with ``|i - j| = K + 1``, so when each of those
    is at least ``F_K`` away no coupling does better and ``F_K`` is the distance; otherwise
    ``K`` doubles (the full matrix once the band covers it). Cost ``O(m K)`` instead of
    ``O(m^2)``; the result equals :func:`discrete_frechet`.

    Args:
        P, Q: (m, ...) sequences, m >= 1.
        dist: elementwise distance ``dist(A, B)`` of equally long (n, ...) arrays -> (n,)
            (:func:`pose_curve_distance` for poses); ``None``: Euclidean on the flattened
            elements.
        band: the first ``K`` (>= 1).
    """
    P = np.asarray(P, dtype=float)
    Q = np.asarray(Q, dtype=float)
    if P.ndim == 0 or Q.ndim == 0 or len(P) != len(Q) or len(P) == 0:
        raise ValueError(f"aligned_frechet: expected two non-empty sequences of one length, "
                         f"got shapes {P.shape}, {Q.shape}")
    m = len(P)

    def pair(i: np.ndarray, j: np.ndarray) -> Array:
        if dist is None:
            d = P[i].reshape(len(i), -1) - Q[j].reshape(len(j), -1)
            return np.sqrt(np.einsum("ij,ij->i", d, d))
        return np.asarray(dist(P[i], Q[j]), dtype=float).reshape(len(i))

    K = max(1, int(band))
    while m > 2 * K + 1:
        offs = np.arange(-K - 1, K + 2)
        i = np.repeat(np.arange(m), len(offs))
        j = i + np.tile(offs, m)
        inside = (j >= 0) & (j < m)
        i, j = i[inside], j[inside]
        d = pair(i, j)
        if np.isnan(d).any():
            raise ValueError("aligned_frechet: a distance is NaN")
        edge = np.abs(i - j) == K + 1
        D = np.full((m, m), np.inf)
        D[i[~edge], j[~edge]] = d[~edge]
        F = _frechet_band(D, K)
        if not edge.any() or float(np.min(d[edge])) >= F:
            return F
        K *= 2
    i, j = np.divmod(np.arange(m * m), m)
    return frechet_from_matrix(pair(i, j).reshape(m, m))


def _frechet_band(D: Array, K: int) -> float:
    """:func:`frechet_from_matrix` of a square ``D`` that is ``inf`` outside ``|i - j| <= K``,
    visiting only the band of each anti-diagonal."""
    m = D.shape[0]
    C = np.full((m + 1, m + 1), np.inf)
    C[0, 0] = -np.inf
    for s in range(2 * m - 1):
        lo = max(0, s - m + 1, (s - K + 1) // 2)
        hi = min(m - 1, s, (s + K) // 2)
        i = np.arange(lo, hi + 1)
        j = s - i
        best_prev = np.minimum(np.minimum(C[i, j + 1], C[i + 1, j]), C[i, j])
        C[i + 1, j + 1] = np.maximum(D[i, j], best_prev)
    return float(C[m, m])


def _pairwise_euclidean(P: np.ndarray, Q: np.ndarray) -> Array:
    """(m, k) Euclidean distances between the flattened elements of P (m, ...) and Q (k, ...)."""
    Pf = P.reshape(P.shape[0], -1)
    Qf = Q.reshape(Q.shape[0], -1)
    if Pf.shape[1] != Qf.shape[1]:
        raise ValueError(f"discrete_frechet: element shapes differ: {P.shape[1:]} vs {Q.shape[1:]}")
    diff = Pf[:, None, :] - Qf[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))


def discrete_frechet(P: ArrayLike, Q: ArrayLike, dist: DistFn | None = None) -> float:
    """Discrete Fréchet distance between the sequences ``P`` (m, ...) and ``Q`` (k, ...).

    Args:
        P, Q: the sequences, indexed along axis 0 (a 1-D array is a sequence of scalars);
            both non-empty.
        dist: the point distance. ``None`` is the Euclidean distance between the flattened
            elements (so ``(m, d)`` arrays are curves of points in R^d). A custom ``dist`` is
            called ONCE, vectorised, as ``dist(P[:, None], Q[None, :])`` and must return the
            ``(m, k)`` matrix of distances, i.e. it must broadcast over leading axes as
            :func:`pose_curve_distance` does (``dist=pose_curve_distance`` compares pose curves
            of shape ``(m, 4, 4)`` and ``(k, 4, 4)``).

    Returns:
        The distance, in the units of ``dist``. Symmetric in ``P`` and ``Q`` when ``dist`` is.
    """
    P = np.asarray(P, dtype=float)
    Q = np.asarray(Q, dtype=float)
    if P.ndim == 0 or Q.ndim == 0 or len(P) == 0 or len(Q) == 0:
        raise ValueError(
            f"discrete_frechet: expected two non-empty sequences, got shapes {P.shape}, {Q.shape}"
        )
    if dist is None:
        D = _pairwise_euclidean(P, Q)
    else:
        D = np.asarray(dist(P[:, None], Q[None, :]), dtype=float)
        if D.shape != (len(P), len(Q)):
            raise ValueError(
                f"discrete_frechet: dist(P[:, None], Q[None, :]) must return shape "
                f"({len(P)}, {len(Q)}), got {D.shape}"
            )
    return frechet_from_matrix(D)


def _rotation_angles(R: np.ndarray) -> Array:
    """Geodesic angles (..., ) in [0, pi] of rotations (..., 3, 3); accurate near 0 and pi."""
    v0 = R[..., 2, 1] - R[..., 1, 2]
    v1 = R[..., 0, 2] - R[..., 2, 0]
    v2 = R[..., 1, 0] - R[..., 0, 1]
    s = 0.5 * np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(s, c)


def pose_curve_distance(Ta: ArrayLike, Tb: ArrayLike, rotation_weight_m: float = 0.1) -> Array:
    """Pose distance ``sqrt(|p_a - p_b|^2 + (w * angle(R_a^T R_b))^2)`` in metres.

    Args:
        Ta, Tb: poses (..., 4, 4) in one common frame; the leading axes broadcast.
        rotation_weight_m: ``w``, metres per radian of geodesic orientation error (>= 0).

    Returns:
        Array of the broadcast leading shape (0-d for two single poses), metres.
    """
    Ta = np.asarray(Ta, dtype=float)
    Tb = np.asarray(Tb, dtype=float)
    if Ta.shape[-2:] != (4, 4) or Tb.shape[-2:] != (4, 4):
        raise ValueError(
            f"pose_curve_distance: expected (..., 4, 4) poses, got {Ta.shape}, {Tb.shape}"
        )
    w = float(rotation_weight_m)
    if not (math.isfinite(w) and w >= 0.0):
        raise ValueError(f"rotation_weight_m: expected a finite number >= 0, got {w}")
    dp = Ta[..., :3, 3] - Tb[..., :3, 3]
    pos2 = np.sum(dp * dp, axis=-1)
    R_rel = np.swapaxes(Ta[..., :3, :3], -1, -2) @ Tb[..., :3, :3]
    ang = _rotation_angles(R_rel)
    return np.sqrt(pos2 + (w * ang) ** 2)


def pose_distance_matrix(
    Ta: ArrayLike, Tb: ArrayLike, rotation_weight_m: float = 0.1, block_pairs: int = 1 << 16
) -> Array:
    """(m, k) matrix of :func:`pose_curve_distance` between every pose of ``Ta`` (m, 4, 4) and
    of ``Tb`` (k, 4, 4), metres; computed in blocks of rows of about ``block_pairs`` pairs so
    the memory stays bounded for long curves. Feed it to :func:`frechet_from_matrix`."""
    Ta = np.asarray(Ta, dtype=float)
    Tb = np.asarray(Tb, dtype=float)
    if Ta.ndim != 3 or Tb.ndim != 3 or Ta.shape[1:] != (4, 4) or Tb.shape[1:] != (4, 4):
        raise ValueError(
            f"pose_distance_matrix: expected (m, 4, 4) and (k, 4, 4), got {Ta.shape}, {Tb.shape}"
        )
    m, k = len(Ta), len(Tb)
    out = np.empty((m, k))
    rows = max(1, int(block_pairs) // max(k, 1))
    for r0 in range(0, m, rows):
        out[r0 : r0 + rows] = pose_curve_distance(
            Ta[r0 : r0 + rows, None], Tb[None], rotation_weight_m
        )
    return out


def _exp_so3(w: np.ndarray) -> Array:
    """Rotations (k, 3, 3) of rotation vectors (k, 3) (Rodrigues, vectorised)."""
    theta = np.linalg.norm(w, axis=-1)
    small = theta < 1e-12
    safe = np.where(small, 1.0, theta)
    a = w / safe[:, None]
    K = np.zeros((len(w), 3, 3))
    K[:, 0, 1], K[:, 0, 2] = -a[:, 2], a[:, 1]
    K[:, 1, 0], K[:, 1, 2] = a[:, 2], -a[:, 0]
    K[:, 2, 0], K[:, 2, 1] = -a[:, 1], a[:, 0]
    st = np.where(small, 0.0, np.sin(theta))[:, None, None]
    ct = np.where(small, 0.0, 1.0 - np.cos(theta))[:, None, None]
    return np.eye(3)[None] + st * K + ct * (K @ K)


def interpolate_poses(T0: ArrayLike, T1: ArrayLike, s: ArrayLike) -> Array:
    """Poses (k, 4, 4) between ``T0`` and ``T1`` (both (4, 4), one frame) at fractions ``s`` (k,).

    Positions are interpolated linearly, ``p = (1 - s) p0 + s p1``; rotations along the
    geodesic, ``R = R0 exp(s log(R0^T R1))`` (slerp, the shorter way round; at exactly pi the
    axis is chosen from the symmetric part). ``s`` outside [0, 1] extrapolates.
    """
    T0 = np.asarray(T0, dtype=float)
    T1 = np.asarray(T1, dtype=float)
    if T0.shape != (4, 4) or T1.shape != (4, 4):
        raise ValueError(f"interpolate_poses: expected (4, 4) poses, got {T0.shape}, {T1.shape}")
    s = np.atleast_1d(np.asarray(s, dtype=float))
    if s.ndim != 1:
        raise ValueError(f"interpolate_poses: expected s of shape (k,), got {s.shape}")
    R0 = T0[:3, :3]
    w = rotation_log(R0.T @ T1[:3, :3])
    out = np.zeros((len(s), 4, 4))
    out[:, :3, :3] = R0[None] @ _exp_so3(s[:, None] * w[None])
    out[:, :3, 3] = (1.0 - s)[:, None] * T0[:3, 3][None] + s[:, None] * T1[:3, 3][None]
    out[:, 3, 3] = 1.0
    return out
