"""Discrete Fréchet distance and pose-curve helpers (tooluse.geometry.frechet)."""

from __future__ import annotations

import math
import sys
from functools import cache

import numpy as np
import pytest

from tooluse.geometry.frechet import (
    aligned_frechet,
    discrete_frechet,
    frechet_from_matrix,
    interpolate_poses,
    pose_curve_distance,
    pose_distance_matrix,
)
from tooluse.geometry.se3 import axis_angle_to_matrix, make_pose, rpy_to_matrix
from tooluse.geometry.tsr import pose_residual, rotation_angle


def naive_frechet(P: np.ndarray, Q: np.ndarray) -> float:
    """Eiter & Mannila's recursive definition, memoised, on Euclidean points."""
    P = np.asarray(P, dtype=float).reshape(len(P), -1)
    Q = np.asarray(Q, dtype=float).reshape(len(Q), -1)

    @cache
    def c(i: int, j: int) -> float:
        d = float(np.linalg.norm(P[i] - Q[j]))
        if i == 0 and j == 0:
            return d
        if i == 0:
            return max(c(0, j - 1), d)
        if j == 0:
            return max(c(i - 1, 0), d)
        return max(min(c(i - 1, j), c(i - 1, j - 1), c(i, j - 1)), d)

    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 10_000))
    try:
        return c(len(P) - 1, len(Q) - 1)
    finally:
        sys.setrecursionlimit(old)


def hausdorff(P: np.ndarray, Q: np.ndarray) -> float:
    D = np.linalg.norm(P[:, None] - Q[None], axis=-1)
    return float(max(D.min(axis=1).max(), D.min(axis=0).max()))


# --------------------------------------------------------------------------------------------
# discrete Fréchet
# --------------------------------------------------------------------------------------------


def test_parallel_lines_offset_by_one() -> None:
    x = np.linspace(0.0, 5.0, 11)
    P = np.stack([x, np.zeros_like(x)], axis=1)
    Q = np.stack([x, np.ones_like(x)], axis=1)
    assert discrete_frechet(P, Q) == pytest.approx(1.0)
    # a twice-denser Q: discrete, so Q's extra points (half-way between P's, 0.25 m along)
    # must each be coupled with a P point: sqrt(1 + 0.25^2), not the continuous value 1
    Q2 = np.stack([np.linspace(0.0, 5.0, 21), np.ones(21)], axis=1)
    assert discrete_frechet(P, Q2) == pytest.approx(math.hypot(1.0, 0.25))


def test_sequence_versus_itself_is_zero() -> None:
    rng = np.random.default_rng(0)
    P = rng.normal(size=(17, 3))
    assert discrete_frechet(P, P) == 0.0


def test_frechet_exceeds_hausdorff_on_a_backtracking_curve() -> None:
    # Q visits the same points as P but goes to 2, back to 1, then to 2: Hausdorff 0, but a
    # monotone walk must pair the back-tracked point 1 with P's 2 or Q's 2 with P's 1.
    P = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    Q = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert hausdorff(P, Q) == 0.0
    assert discrete_frechet(P, Q) == pytest.approx(1.0)


def test_reordering_changes_the_distance() -> None:
    P = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    assert discrete_frechet(P, P) == 0.0
    # reversed: the start points must be coupled, so the distance is their separation
    assert discrete_frechet(P, P[::-1]) == pytest.approx(3.0)
    swapped = P[[0, 2, 1, 3]]
    assert discrete_frechet(P, swapped) == pytest.approx(1.0)
    assert hausdorff(P, swapped) == 0.0


def test_scalar_sequences_and_single_points() -> None:
    assert discrete_frechet([0.0, 1.0, 2.0], [0.5]) == pytest.approx(1.5)
    assert discrete_frechet([[1.0, 2.0]], [[4.0, 6.0]]) == pytest.approx(5.0)


def test_symmetry_and_agreement_with_naive_recursion() -> None:
    rng = np.random.default_rng(1)
    for _ in range(200):
        m, k = rng.integers(1, 9, size=2)
        d = int(rng.integers(1, 4))
        P = rng.normal(size=(m, d))
        Q = rng.normal(size=(k, d))
        f = discrete_frechet(P, Q)
        assert f == pytest.approx(naive_frechet(P, Q), abs=1e-12)
        assert f == pytest.approx(discrete_frechet(Q, P), abs=1e-12)
        # bounds: Hausdorff <= Fréchet, and both endpoint distances are coupled
        assert hausdorff(P, Q) <= f + 1e-12
        assert f >= np.linalg.norm(P[0] - Q[0]) - 1e-12
        assert f >= np.linalg.norm(P[-1] - Q[-1]) - 1e-12


def test_agreement_on_longer_and_lopsided_inputs() -> None:
    rng = np.random.default_rng(2)
    for m, k in ((1, 40), (40, 1), (3, 60), (57, 31)):
        P = np.cumsum(rng.normal(size=(m, 2)), axis=0)
        Q = np.cumsum(rng.normal(size=(k, 2)), axis=0)
        assert discrete_frechet(P, Q) == pytest.approx(naive_frechet(P, Q), abs=1e-12)


def test_index_coupling_is_an_upper_bound() -> None:
    rng = np.random.default_rng(3)
    P = rng.normal(size=(25, 3))
    Q = P + 0.1 * rng.normal(size=(25, 3))
    assert discrete_frechet(P, Q) <= np.max(np.linalg.norm(P - Q, axis=1)) + 1e-12


def test_custom_dist_is_called_once_vectorised() -> None:
    calls: list[tuple[tuple[int, ...], tuple[int, ...]]] = []

    def manhattan(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        calls.append((a.shape, b.shape))
        return np.abs(a - b).sum(axis=-1)

    P = np.array([[0.0, 0.0], [1.0, 1.0]])
    Q = np.array([[0.0, 1.0], [1.0, 2.0], [1.0, 1.0]])
    assert discrete_frechet(P, Q, dist=manhattan) == pytest.approx(1.0)
    assert calls == [((2, 1, 2), (1, 3, 2))]


def test_bad_inputs_raise() -> None:
    with pytest.raises(ValueError):
        discrete_frechet(np.zeros((0, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError):
        discrete_frechet(np.zeros((2, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        discrete_frechet(np.zeros((2, 2)), np.zeros((3, 2)), dist=lambda a, b: np.zeros(3))
    with pytest.raises(ValueError):
        frechet_from_matrix(np.array([[np.nan]]))


def test_frechet_from_matrix_matches() -> None:
    rng = np.random.default_rng(4)
    D = rng.uniform(size=(6, 9))
    P = rng.normal(size=(6, 2))
    Q = rng.normal(size=(9, 2))
    D = np.linalg.norm(P[:, None] - Q[None], axis=-1)
    assert frechet_from_matrix(D) == pytest.approx(naive_frechet(P, Q), abs=1e-12)


# --------------------------------------------------------------------------------------------
# pose helpers
# --------------------------------------------------------------------------------------------


def random_pose(rng: np.random.Generator) -> np.ndarray:
    R = axis_angle_to_matrix(rng.normal(size=3), float(rng.uniform(0.0, math.pi)))
    return make_pose(rng.normal(size=3), R)


def test_pose_curve_distance_matches_pose_residual() -> None:
    rng = np.random.default_rng(5)
    A = np.stack([random_pose(rng) for _ in range(10)])
    B = np.stack([random_pose(rng) for _ in range(10)])
    d = pose_curve_distance(A, B, rotation_weight_m=0.1)
    assert d.shape == (10,)
    for a, b, di in zip(A, B, d, strict=True):
        pos, rot = pose_residual(a, b)
        assert di == pytest.approx(math.hypot(pos, 0.1 * rot), abs=1e-12)
    # broadcasting: a (10, 10) matrix; the same as pose_distance_matrix (also in small blocks)
    M = pose_curve_distance(A[:, None], B[None], 0.3)
    assert M.shape == (10, 10)
    np.testing.assert_allclose(pose_distance_matrix(A, B, 0.3), M, atol=1e-14)
    np.testing.assert_allclose(pose_distance_matrix(A, B, 0.3, block_pairs=7), M, atol=1e-14)
    assert float(pose_curve_distance(A[0], A[0])) == 0.0


def test_pose_curve_distance_units() -> None:
    T0 = make_pose([0.0, 0.0, 0.0])
    T1 = make_pose([0.3, 0.4, 0.0])  # 0.5 m apart
    T2 = make_pose([0.0, 0.0, 0.0], axis_angle_to_matrix([0, 0, 1], 2.0))  # 2 rad apart
    assert float(pose_curve_distance(T0, T1)) == pytest.approx(0.5)
    assert float(pose_curve_distance(T0, T2)) == pytest.approx(0.2)  # 0.1 m per rad
    assert float(pose_curve_distance(T0, T2, rotation_weight_m=1.0)) == pytest.approx(2.0)
    assert float(pose_curve_distance(T1, T2)) == pytest.approx(math.hypot(0.5, 0.2))
    # accurate near a half turn
    T3 = make_pose([0.0, 0.0, 0.0], axis_angle_to_matrix([1, 1, 0], math.pi))
    assert float(pose_curve_distance(T0, T3, 1.0)) == pytest.approx(math.pi, abs=1e-9)


def test_interpolate_poses_end_points_and_geodesic() -> None:
    rng = np.random.default_rng(6)
    for _ in range(20):
        T0, T1 = random_pose(rng), random_pose(rng)
        s = np.linspace(0.0, 1.0, 7)
        X = interpolate_poses(T0, T1, s)
        assert X.shape == (7, 4, 4)
        np.testing.assert_allclose(X[0], T0, atol=1e-9)
        np.testing.assert_allclose(X[-1], T1, atol=1e-9)
        # rigid transforms
        for T in X:
            np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-9)
            assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
            np.testing.assert_allclose(T[3], [0, 0, 0, 1])
        # positions on the segment, rotation angle proportional to s (constant angular speed)
        np.testing.assert_allclose(
            X[:, :3, 3], (1 - s)[:, None] * T0[:3, 3] + s[:, None] * T1[:3, 3], atol=1e-12
        )
        total = rotation_angle(T0[:3, :3].T @ T1[:3, :3])
        for si, T in zip(s, X, strict=True):
            assert rotation_angle(T0[:3, :3].T @ T[:3, :3]) == pytest.approx(si * total, abs=1e-9)
            assert rotation_angle(T[:3, :3].T @ T1[:3, :3]) == pytest.approx(
                (1 - si) * total, abs=1e-9
            )


def test_interpolate_poses_about_z_and_near_pi() -> None:
    T0 = make_pose([0.0, 0.0, 0.0])
    T1 = make_pose([2.0, 0.0, 0.0], axis_angle_to_matrix([0, 0, 1], math.pi / 2))
    X = interpolate_poses(T0, T1, [0.5])
    np.testing.assert_allclose(X[0][:3, :3], axis_angle_to_matrix([0, 0, 1], math.pi / 4))
    np.testing.assert_allclose(X[0][:3, 3], [1.0, 0.0, 0.0])
    # a half turn: the midpoint is a quarter turn about the same axis (either sense is fine)
    T2 = make_pose([0.0, 0.0, 0.0], axis_angle_to_matrix([0, 1, 0], math.pi))
    mid = interpolate_poses(T0, T2, [0.5])[0]
    assert rotation_angle(mid[:3, :3]) == pytest.approx(math.pi / 2, abs=1e-9)
    assert rotation_angle(mid[:3, :3].T @ T2[:3, :3]) == pytest.approx(math.pi / 2, abs=1e-9)


def test_aligned_frechet_equals_the_full_dynamic_programme() -> None:
    """On curves sampled alike, the banded computation with its certificate gives exactly
    the full O(m^2) value: small and large deviations (where the band must grow), every
    starting band, lengths 1-80, and pose curves."""
    rng = np.random.default_rng(12)
    grown = 0
    for _ in range(300):
        m = int(rng.integers(1, 80))
        t = np.cumsum(rng.uniform(0.0, 1.0, m))
        base = np.stack([t, np.zeros(m)], axis=1)
        P = base + rng.normal(0.0, rng.choice([0.01, 0.5, 3.0]), (m, 2))
        Q = base + rng.normal(0.0, rng.choice([0.01, 0.5, 3.0]), (m, 2))
        band = int(rng.integers(1, 6))
        assert aligned_frechet(P, Q, band=band) == pytest.approx(discrete_frechet(P, Q),
                                                                 abs=1e-12)
        grown += 2 * band + 1 < m
    assert grown > 100
    s = np.linspace(0.0, 1.0, 120)
    A = interpolate_poses(np.eye(4), make_pose([0.1, 0.0, 0.0], rpy_to_matrix([0, 0, 1.5])), s)
    B = A.copy()
    B[:, :3, 3] += rng.normal(0.0, 0.002, (120, 3))
    assert aligned_frechet(A, B, pose_curve_distance) == pytest.approx(
        discrete_frechet(A, B, pose_curve_distance), abs=1e-12)
    with pytest.raises(ValueError):
        aligned_frechet(A, B[:-1], pose_curve_distance)
