"""SE(3) and SO(3) helpers on numpy arrays.

Conventions (used throughout tooluse):

- ``T_a_b`` is the pose of frame b expressed in frame a, a 4x4 homogeneous matrix, so
  ``T_a_c = T_a_b @ T_b_c`` and a point ``p_b`` maps to ``p_a = T_a_b @ [p_b, 1]``.
- Roll-pitch-yaw are fixed-axis X-Y-Z angles in radians: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``
  (the URDF and PyBullet convention).
- Quaternions are ``(x, y, z, w)``, the PyBullet order, only at boundaries.
- Wrenches are ``[f_x, f_y, f_z, m_x, m_y, m_z]`` (N, N·m), force first.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "adjoint",
    "axis_angle_to_matrix",
    "invert",
    "make_pose",
    "matrix_to_quat_xyzw",
    "matrix_to_rpy",
    "quat_xyzw_to_matrix",
    "rotation_log",
    "rpy_to_matrix",
    "skew",
]

Array = NDArray[np.float64]


def skew(v: ArrayLike) -> Array:
    """The 3x3 cross-product matrix of a 3-vector: ``skew(a) @ b == np.cross(a, b)``."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rpy_to_matrix(rpy: ArrayLike) -> Array:
    """Rotation matrix (3x3) of fixed-axis roll, pitch, yaw (rad): ``Rz(y) Ry(p) Rx(r)``."""
    r, p, y = np.asarray(rpy, dtype=float)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(R: ArrayLike) -> Array:
    """Fixed-axis roll, pitch, yaw (rad) of a 3x3 rotation; pitch in [-pi/2, pi/2]."""
    R = np.asarray(R, dtype=float)
    pitch = np.arcsin(np.clip(-R[2, 0], -1.0, 1.0))
    if abs(np.cos(pitch)) < 1e-9:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = np.arctan2(-R[0, 1], R[1, 1])
    else:
        roll = np.arctan2(R[2, 1], R[2, 2])
        yaw = np.arctan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def quat_xyzw_to_matrix(q: ArrayLike) -> Array:
    """Rotation matrix (3x3) of a quaternion ``(x, y, z, w)``; normalised first."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat_xyzw(R: ArrayLike) -> Array:
    """Unit quaternion ``(x, y, z, w)`` with ``w >= 0`` of a 3x3 rotation matrix."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s,
                      0.25 * s])
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = np.empty(4)
        q[i] = 0.25 * s
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
        q[3] = (R[k, j] - R[j, k]) / s
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def axis_angle_to_matrix(axis: ArrayLike, angle: float) -> Array:
    """Rotation matrix (3x3) of ``angle`` rad about ``axis`` (normalised here; Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = skew(a)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def make_pose(xyz: ArrayLike = (0.0, 0.0, 0.0), R: ArrayLike | None = None) -> Array:
    """4x4 homogeneous pose from a translation (m) and a 3x3 rotation (identity by default)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(xyz, dtype=float)
    return T


def invert(T: ArrayLike) -> Array:
    """Inverse of a 4x4 rigid transform, without a general matrix inverse."""
    T = np.asarray(T, dtype=float)
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def adjoint(T_a_b: ArrayLike) -> Array:
    """6x6 adjoint of ``T_a_b`` acting on twists ``[v, w]`` (linear first).

    A twist in frame b maps to frame a as ``V_a = adjoint(T_a_b) @ V_b``. Its transpose of the
    inverse moves wrenches: a wrench ``[f, m]`` given in frame a (at a's origin) is the wrench
    ``adjoint(T_a_b).T @ w_a`` in frame b (at b's origin).
    """
    T_a_b = np.asarray(T_a_b, dtype=float)
    R, p = T_a_b[:3, :3], T_a_b[:3, 3]
    Ad = np.zeros((6, 6))
    Ad[:3, :3] = R
    Ad[:3, 3:] = skew(p) @ R
    Ad[3:, 3:] = R
    return Ad


def rotation_log(R: ArrayLike) -> Array:
    """Rotation vector (3,) (unit axis times angle in [0, pi], rad) of a 3x3 rotation; exact
    near the identity and near a half turn."""
    R = np.asarray(R, dtype=float)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = 0.5 * float(np.linalg.norm(v))
    c = 0.5 * (float(np.trace(R)) - 1.0)
    theta = math.atan2(s, c)
    if s > 1e-6 or c > 0.0:
        # theta / sin(theta) -> 1 as theta -> 0
        factor = 0.5 if s < 1e-12 else 0.5 * theta / s
        return factor * v
    # near pi: the axis from the symmetric part, R + I ~ 2 a a^T
    M = 0.5 * (R + np.eye(3))
    i = int(np.argmax(np.diag(M)))
    axis = M[:, i] / math.sqrt(max(M[i, i], 1e-300))
    if float(axis @ v) < 0.0:
        axis = -axis
    return theta * axis / float(np.linalg.norm(axis))
