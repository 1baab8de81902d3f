"""Tool-path generators: waypoint poses of the action frame relative to its start pose.

Each function returns an array of shape ``(steps + 1, 4, 4)``; entry ``i`` is
``T_start_action(i)``, the pose of the moving action frame in the (fixed) frame of the action
frame at the start of the path, so entry 0 is the identity. Lengths in metres, angles in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.geometry.se3 import axis_angle_to_matrix, make_pose

__all__ = ["arc_path", "line_path", "roll_path", "screw_path"]


def _unit(v: ArrayLike, what: str) -> NDArray[np.float64]:
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise ValueError(f"{what}: expected a non-zero vector, got {a.tolist()}")
    return a / n


def screw_path(
    axis: ArrayLike, point: ArrayLike, angle_rad: float, advance_m: float, steps: int
) -> NDArray[np.float64]:
    """Rotate by ``angle_rad`` about the line through ``point`` along ``axis`` while translating
    ``advance_m`` along the axis, in ``steps`` equal increments. Frame: the start frame."""
    if steps < 1:
        raise ValueError(f"steps: expected at least 1, got {steps}")
    a = _unit(axis, "axis")
    p = np.asarray(point, dtype=float)
    out = np.empty((steps + 1, 4, 4))
    for i, s in enumerate(np.linspace(0.0, 1.0, steps + 1)):
        R = axis_angle_to_matrix(a, s * angle_rad)
        # rotation about a line through p: x -> R (x - p) + p, then advance along the axis
        out[i] = make_pose(p - R @ p + s * advance_m * a, R)
    return out


def arc_path(
    axis: ArrayLike, point: ArrayLike, angle_rad: float, steps: int
) -> NDArray[np.float64]:
    """Rotate by ``angle_rad`` about the line through ``point`` along ``axis`` (a pivot)."""
    return screw_path(axis, point, angle_rad, 0.0, steps)


def line_path(direction: ArrayLike, length_m: float, steps: int) -> NDArray[np.float64]:
    """Translate ``length_m`` along ``direction`` without rotating."""
    if steps < 1:
        raise ValueError(f"steps: expected at least 1, got {steps}")
    d = _unit(direction, "direction")
    out = np.repeat(np.eye(4)[None], steps + 1, axis=0)
    out[:, :3, 3] = np.linspace(0.0, 1.0, steps + 1)[:, None] * length_m * d
    return out


def roll_path(
    axis: ArrayLike, center: ArrayLike, contact: ArrayLike, angle_rad: float, steps: int
) -> NDArray[np.float64]:
    """Roll a circular profile without slipping on a plane (a claw hammer prying a nail).

    The profile is the circle about ``axis`` through ``center`` passing through ``contact``,
    the point where it touches the plane at the start (both in the start frame, m). Rolling by
    ``theta`` rotates about the line through ``center`` and moves the centre by
    ``-theta * rho * (axis x n)`` with ``n`` the unit vector from ``center`` to ``contact`` and
    ``rho`` their distance, so the material point in contact has zero velocity.
    """
    if steps < 1:
        raise ValueError(f"steps: expected at least 1, got {steps}")
    a = _unit(axis, "axis")
    c = np.asarray(center, dtype=float)
    radial = np.asarray(contact, dtype=float) - c
    radial -= a * (a @ radial)  # keep the part perpendicular to the axis
    rho = float(np.linalg.norm(radial))
    if rho < 1e-12:
        raise ValueError("contact: expected a point off the rolling axis")
    n = radial / rho
    out = np.empty((steps + 1, 4, 4))
    for i, s in enumerate(np.linspace(0.0, 1.0, steps + 1)):
        theta = s * angle_rad
        R = axis_angle_to_matrix(a, theta)
        out[i] = make_pose(c - R @ c - theta * rho * np.cross(a, n), R)
    return out


def roll_contacts(axis: ArrayLike, center: ArrayLike, contact: ArrayLike, angle_rad: float,
                  steps: int) -> NDArray[np.float64]:
    """Where the rolling profile of :func:`roll_path` touches the plane at each of its
    ``steps + 1`` waypoints (start frame, m), (steps + 1, 3): the centre, moved by
    ``-theta rho (axis x n)``, plus ``rho n``."""
    a = _unit(axis, "axis")
    c = np.asarray(center, dtype=float)
    radial = np.asarray(contact, dtype=float) - c
    radial -= a * (a @ radial)
    rho = float(np.linalg.norm(radial))
    if rho < 1e-12:
        raise ValueError("contact: expected a point off the rolling axis")
    n = radial / rho
    theta = np.linspace(0.0, 1.0, steps + 1)[:, None] * angle_rad
    return c + rho * n - theta * rho * np.cross(a, n)
