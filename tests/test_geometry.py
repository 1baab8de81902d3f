"""Properties of the pure-numpy SE(3) helpers and tool-path generators."""

from __future__ import annotations

import numpy as np
import pytest

from tooluse.geometry.paths import arc_path, line_path, roll_path, screw_path
from tooluse.geometry.se3 import (
    adjoint,
    axis_angle_to_matrix,
    invert,
    make_pose,
    matrix_to_quat_xyzw,
    matrix_to_rpy,
    quat_xyzw_to_matrix,
    rpy_to_matrix,
    skew,
)

RNG = np.random.default_rng(20261213)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return quat_xyzw_to_matrix(q / np.linalg.norm(q))


def test_rpy_matches_composition_of_elementary_rotations() -> None:
    for _ in range(50):
        r, p, y = RNG.uniform(-np.pi, np.pi, 3)
        Rx = axis_angle_to_matrix([1, 0, 0], r)
        Ry = axis_angle_to_matrix([0, 1, 0], p)
        Rz = axis_angle_to_matrix([0, 0, 1], y)
        np.testing.assert_allclose(rpy_to_matrix([r, p, y]), Rz @ Ry @ Rx, atol=1e-12)


def test_rpy_and_quaternion_round_trips() -> None:
    for _ in range(100):
        R = random_rotation(RNG)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(R), 1.0)
        np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(R)), R, atol=1e-9)
        np.testing.assert_allclose(quat_xyzw_to_matrix(matrix_to_quat_xyzw(R)), R, atol=1e-9)


def test_inverse_and_group_axioms() -> None:
    for _ in range(50):
        A = make_pose(RNG.normal(size=3), random_rotation(RNG))
        B = make_pose(RNG.normal(size=3), random_rotation(RNG))
        np.testing.assert_allclose(A @ invert(A), np.eye(4), atol=1e-12)
        np.testing.assert_allclose(invert(A @ B), invert(B) @ invert(A), atol=1e-12)


def test_adjoint_is_a_homomorphism_and_moves_wrenches_like_statics() -> None:
    A = make_pose(RNG.normal(size=3), random_rotation(RNG))
    B = make_pose(RNG.normal(size=3), random_rotation(RNG))
    np.testing.assert_allclose(adjoint(A @ B), adjoint(A) @ adjoint(B), atol=1e-12)
    # a pure force f at the origin of frame b, seen at the origin of frame a: f_a = R f,
    # m_a = p x (R f) (the moment of the force about a's origin)
    f_b = np.array([1.0, -2.0, 0.5])
    w_b = np.concatenate([f_b, np.zeros(3)])
    T_a_b = A
    w_a = np.linalg.inv(adjoint(T_a_b)).T @ w_b
    R, p = T_a_b[:3, :3], T_a_b[:3, 3]
    np.testing.assert_allclose(w_a[:3], R @ f_b, atol=1e-12)
    np.testing.assert_allclose(w_a[3:], np.cross(p, R @ f_b), atol=1e-12)
    np.testing.assert_allclose(skew([1, 2, 3]) @ [4, 5, 6], np.cross([1, 2, 3], [4, 5, 6]))


def test_arc_keeps_the_pivot_fixed_and_the_radius_constant() -> None:
    pivot = np.array([0.03, 0.0, -0.02])
    poses = arc_path([0, 1, 0], pivot, 0.6, 12)
    assert poses.shape == (13, 4, 4)
    np.testing.assert_allclose(poses[0], np.eye(4), atol=1e-12)
    for T in poses:
        np.testing.assert_allclose(T[:3, :3] @ pivot + T[:3, 3], pivot, atol=1e-12)
        assert np.isclose(np.linalg.norm(T[:3, 3] - pivot), np.linalg.norm(pivot))
    np.testing.assert_allclose(poses[-1][:3, :3], axis_angle_to_matrix([0, 1, 0], 0.6))


def test_line_and_screw_paths() -> None:
    poses = line_path([2, 0, 0], 0.08, 4)
    np.testing.assert_allclose(poses[:, :3, 3], [[0.02 * i, 0, 0] for i in range(5)], atol=1e-12)
    assert all(np.allclose(T[:3, :3], np.eye(3)) for T in poses)
    s = screw_path([0, 0, 1], [0, 0, 0], -np.pi, -0.0007, 10)
    assert np.isclose(s[-1][2, 3], -0.0007)
    np.testing.assert_allclose(s[-1][:3, :3], axis_angle_to_matrix([0, 0, 1], -np.pi), atol=1e-12)
    with pytest.raises(ValueError, match="non-zero"):
        line_path([0, 0, 0], 1.0, 3)


def test_roll_has_no_slip_at_the_contact_and_keeps_the_centre_height() -> None:
    center, contact = np.array([0.0, 0.0, 0.045]), np.array([0.0, 0.0, -0.005])
    rho = 0.05
    poses = roll_path([0, 1, 0], center, contact, -0.8, 400)
    for k in range(len(poses) - 1):
        # the material point touching the plane at step k barely moves over one small step
        R = poses[k][:3, :3]
        # material point (in the start body) that is lowest now: center + R^T (-rho z)
        p_body = center + R.T @ np.array([0.0, 0.0, -rho])
        before = poses[k][:3, :3] @ p_body + poses[k][:3, 3]
        after = poses[k + 1][:3, :3] @ p_body + poses[k + 1][:3, 3]
        assert np.linalg.norm(after - before) < 1e-5  # second order in the step: ~rho dθ²/2
        assert np.isclose(before[2], contact[2], atol=1e-12)
    c_end = poses[-1][:3, :3] @ center + poses[-1][:3, 3]
    assert np.isclose(c_end[2], center[2])  # the centre stays at height rho above the plane
    assert np.isclose(abs(c_end[0] - center[0]), 0.8 * rho)  # and travels rho * |theta|


def test_rotation_log_inverts_axis_angle_including_near_a_half_turn() -> None:
    from tooluse.geometry.se3 import rotation_log

    for angle in (0.0, 1e-9, 0.3, 2.0, np.pi - 1e-7, np.pi):
        for _ in range(5):
            axis = RNG.normal(size=3)
            axis /= np.linalg.norm(axis)
            w = rotation_log(axis_angle_to_matrix(axis, angle))
            np.testing.assert_allclose(axis_angle_to_matrix(w, np.linalg.norm(w))
                                       if np.linalg.norm(w) > 0 else np.eye(3),
                                       axis_angle_to_matrix(axis, angle), atol=1e-6)
            assert np.linalg.norm(w) == pytest.approx(angle, abs=1e-6)
