"""Straight-line motions in task space: approach, retreat, lift out of a holder.

The hand follows a sequence of poses (a straight line sampled finely); each pose's IK solution
is seeded from the previous configuration, and consecutive configurations must stay close in
joint space (no jumps to another IK branch) and collision-free, checked at the space's
resolution. Pure: IK and collision come in as functions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tooluse.planners.space import Space

__all__ = ["MAX_JOINT_STEP", "CartesianResult", "cartesian_path", "straight_line"]

Array = NDArray[np.float64]

MAX_JOINT_STEP = 0.25
"""Largest joint change (rad, max-norm) between consecutive poses of a straight motion; more
is a jump to another IK branch."""


@dataclass(frozen=True)
class CartesianResult:
    """A joint path along task-space poses, or the reason there is none."""

    ok: bool
    reason: str
    path: Array | None  # (k, n), the start configuration first


def straight_line(T_start: Array, offset_world: Array, step_m: float = 0.005) -> Array:
    """Poses (k, 4, 4) translating ``T_start`` by ``offset_world`` (m), at most ``step_m``
    apart, the start excluded."""
    offset = np.asarray(offset_world, dtype=float)
    k = max(1, int(np.ceil(np.linalg.norm(offset) / step_m)))
    poses = np.repeat(np.asarray(T_start, float)[None], k, axis=0)
    poses[:, :3, 3] += np.linspace(1.0 / k, 1.0, k)[:, None] * offset
    return poses


def cartesian_path(q_start: Array, poses: Array, ik_fn: Callable[[Array, Array], Array | None],
                   space: Space, max_joint_step: float = MAX_JOINT_STEP) -> CartesianResult:
    """Follow ``poses`` (k, 4, 4) from ``q_start``.

    ``ik_fn(T, seed)`` returns the IK solution of T nearest ``seed`` (or None). A step whose
    largest joint change exceeds ``max_joint_step`` (rad) counts as a branch jump. The start
    configuration and every edge are collision-checked.
    """
    path = [np.asarray(q_start, dtype=float)]
    if space.collides(path[0]):
        return CartesianResult(False, "the start configuration collides", None)
    for i, T in enumerate(poses):
        q = ik_fn(T, path[-1])
        if q is None:
            return CartesianResult(False, f"no IK solution at step {i + 1} of {len(poses)}",
                                   None)
        if float(np.max(np.abs(q - path[-1]))) > max_joint_step:
            return CartesianResult(False, f"IK jumps {float(np.max(np.abs(q - path[-1]))):.2f} "
                                   f"rad at step {i + 1} of {len(poses)}", None)
        if not space.edge_free(path[-1], q):
            return CartesianResult(False, f"collision at step {i + 1} of {len(poses)}", None)
        path.append(q)
    return CartesianResult(True, "", np.asarray(path))
