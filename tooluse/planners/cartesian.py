"""Straight-line motions in task space: approach, retreat, lift out of a holder.

The hand follows a sequence of poses (a straight line sampled finely); each pose's IK solution
is seeded from the previous configuration, and consecutive configurations must stay close in
joint space (no jumps to another IK branch), collision-free (the space's guarantee), and on
the line *between* them too: the straight joint motion between two configurations is sampled
at joint steps of at most ``SAMPLE_STEP_RAD`` (the middle at least) and the hand must stay
within ``max_deviation_m`` of the line segment and of the line's orientation (pose metric:
position, and 0.1 m per radian of rotation); where it strays, the step is halved (a pose
inserted in the middle), up to ``MAX_HALVINGS`` times. Pure: IK, FK and collision come in as
functions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tooluse.planners.space import Space

__all__ = ["MAX_DEVIATION_M", "MAX_JOINT_STEP", "CartesianResult", "cartesian_path",
           "line_deviation", "straight_line"]

Array = NDArray[np.float64]

MAX_JOINT_STEP = 0.25
"""Largest joint change (rad, max-norm) between consecutive poses of a straight motion; more
is a jump to another IK branch."""
MAX_DEVIATION_M = 5e-4
"""How far (pose metric, m) the hand may stray from its straight line between two poses: half
of what the independent referee (tests/referee.py) accepts."""
SAMPLE_STEP_RAD = 0.005
"""Joint step (rad, max-norm) at which the motion between two poses is checked for straying
(the spacing of the action's deviation check, engine/action.py)."""
MAX_HALVINGS = 6
"""How often a step of a straight motion may be halved to keep it on its line (5 mm poses
become 0.08 mm apart at most)."""
ROTATION_WEIGHT_M = 0.1
"""Metres per radian in the pose metric (that of
:func:`tooluse.geometry.frechet.pose_curve_distance`)."""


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


def line_deviation(frames: Array, T_a: Array, T_b: Array) -> float:
    """The largest pose-metric distance (m) of ``frames`` (k, 4, 4) from the straight motion
    ``T_a -> T_b`` (the segment between their origins, at ``T_a``'s orientation)."""
    a, b = T_a[:3, 3], T_b[:3, 3]
    ab = b - a
    L2 = float(ab @ ab)
    p = frames[:, :3, 3]
    t = np.clip((p - a) @ ab / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(p))
    off = np.linalg.norm(p - (a + t[:, None] * ab), axis=1)
    R = np.einsum("ji,kjl->kil", T_a[:3, :3], frames[:, :3, :3])  # R_a^T R_k
    c = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.max(np.hypot(off, ROTATION_WEIGHT_M * np.arccos(c))))


def cartesian_path(q_start: Array, poses: Array, ik_fn: Callable[[Array, Array], Array | None],
                   space: Space, fk_fn: Callable[[Array], Array],
                   max_joint_step: float = MAX_JOINT_STEP,
                   max_deviation_m: float = MAX_DEVIATION_M) -> CartesianResult:
    """Follow ``poses`` (k, 4, 4) from ``q_start`` (its pose ``fk_fn(q_start)`` the line's
    start).

    ``ik_fn(T, seed)`` returns the IK solution of T nearest ``seed`` (or None); ``fk_fn(Q)``
    the hand poses (N, 4, 4) of configurations (N, n). A step whose largest joint change
    exceeds ``max_joint_step`` (rad) counts as a branch jump. The start configuration and
    every edge are collision-checked; every edge keeps the hand within ``max_deviation_m`` of
    its stretch of the line (halving the step where it does not, see the module doc).
    """
    path = [np.asarray(q_start, dtype=float)]
    if space.collides(path[0]):
        return CartesianResult(False, "the start configuration collides", None)
    T_prev = np.asarray(fk_fn(path[0]), dtype=float).reshape(4, 4)
    todo = [(np.asarray(T, dtype=float), 0, i) for i, T in enumerate(poses)][::-1]
    steps: list[str] = []  # where each edge of the path ends
    failure = ""
    while todo:
        T, depth, i = todo.pop()
        where = f"step {i + 1} of {len(poses)}"
        q = ik_fn(T, path[-1])
        if q is None:
            failure = f"no IK solution at {where}"
            break
        jump = float(np.max(np.abs(q - path[-1])))
        if jump > max_joint_step:
            failure = f"IK jumps {jump:.2f} rad at {where}"
            break
        n = max(2, int(np.ceil(jump / SAMPLE_STEP_RAD)))  # the middle at least
        Q = path[-1] + np.linspace(0.0, 1.0, n + 1)[1:, None] * (q - path[-1])
        off = line_deviation(np.asarray(fk_fn(Q), dtype=float).reshape(n, 4, 4), T_prev, T)
        if off > max_deviation_m:
            if depth >= MAX_HALVINGS:
                failure = f"the hand leaves its line by {off * 1e3:.2f} mm at {where}"
                break
            T_mid = T.copy()
            T_mid[:3, 3] = 0.5 * (T_prev[:3, 3] + T[:3, 3])
            todo += [(T, depth + 1, i), (T_mid, depth + 1, i)]  # the middle first
            continue
        path.append(q)
        steps.append(where)
        T_prev = T
    # the edges walked so far, certified at once; the first failure along the line is the one
    # reported (a collision before the step where the walk stopped comes first)
    if len(path) > 1:
        P = np.asarray(path)
        for where, hit in zip(steps, space.blocked_edges(P[:-1], P[1:]), strict=True):
            if hit is not None:
                return CartesianResult(False, f"collision at {where}", None)
    if failure:
        return CartesianResult(False, failure, None)
    return CartesianResult(True, "", np.asarray(path))
