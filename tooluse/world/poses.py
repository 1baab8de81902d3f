"""Pose composition in plain floats, for the PyBullet boundary (positions m, quaternions xyzw).

PyBullet's ``multiplyTransforms`` rounds to about 1e-7; a held tool follows the hand through
this composition instead, which agrees with ``fk(q) @ T_ee_tool`` to ~1e-15 m.
"""

from __future__ import annotations

from collections.abc import Sequence

from tooluse.geometry.grip import grip_width

__all__ = ["compose_xyzw", "grip_width"]


def compose_xyzw(p: Sequence[float], q: Sequence[float], p2: Sequence[float],
             q2: Sequence[float]) -> tuple[list[float], list[float]]:
    """The pose (p, q) * (p2, q2): positions in m, quaternions xyzw (unit), in plain floats."""
    x, y, z, w = q
    x2, y2, z2, w2 = q2
    # p + R(q) p2, with R(q) v = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    vx, vy, vz = p2
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    rx = vx + w * tx + (y * tz - z * ty)
    ry = vy + w * ty + (z * tx - x * tz)
    rz = vz + w * tz + (x * ty - y * tx)
    return ([p[0] + rx, p[1] + ry, p[2] + rz],
            [w * x2 + x * w2 + y * z2 - z * y2,
             w * y2 - x * z2 + y * w2 + z * x2,
             w * z2 + x * y2 - y * x2 + z * w2,
             w * w2 - x * x2 - y * y2 - z * z2])
