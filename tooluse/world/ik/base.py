"""What every IK solver shares: tolerances, the result type, the solver protocol and helpers.

A solver finds arm configurations ``q`` (rad, shape ``(n,)``, the arm joint order of the
:class:`~tooluse.world.kinematics.KinematicModel`) whose end-effector link has the world pose
``T_target`` (4x4, ``T_world_link``, m). Every solution a solver returns is inside the joint
limits and has been checked with forward kinematics to :data:`POSITION_TOL_M` and
:data:`ORIENTATION_TOL_RAD`. Failure is a value: an :class:`IKResult` with no solutions and a
``reason``, never an exception and never ``None``.

Solutions are *distinct*: any two differ by more than :data:`DISTINCT_TOL_RAD` in at least one
joint (the max-norm of their difference). That threshold is well above the solvers' numerical
noise (< 1e-6 rad) and well below the spacing of genuinely different IK branches (they differ
by ~pi in some joint), so it keeps one representative of each nearby cluster while still
returning several members of a redundant robot's continuous self-motion family.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.world.kinematics import KinematicModel

__all__ = [
    "DISTINCT_TOL_RAD",
    "ORIENTATION_TOL_RAD",
    "POSITION_TOL_M",
    "IKResult",
    "IKSolver",
    "order_and_select",
    "pose_error",
    "pose_errors",
    "random_configurations",
    "within_tolerance",
]

Array = NDArray[np.float64]

POSITION_TOL_M = 1e-4  # m, distance between the reached and the target link origin
ORIENTATION_TOL_RAD = 1e-3  # rad, geodesic angle between the reached and the target rotation
DISTINCT_TOL_RAD = 0.1  # rad, max |dq| above which two solutions count as distinct


@dataclass(frozen=True)
class IKResult:
    """The outcome of one IK query.

    ``solutions`` (k, n), k >= 0: joint vectors (rad) inside the joint limits, verified by FK to
    the tolerances above, pairwise distinct (max |dq| > :data:`DISTINCT_TOL_RAD`), ordered by
    distance to the seed when a seed was given. ``reason`` is ``""`` when k > 0, else why
    nothing was found. ``evaluations`` counts the candidate configurations the solver
    evaluated (closed-form candidates, or iterate-evaluations of an iterative solver).
    """

    solutions: np.ndarray
    reason: str
    evaluations: int

    @property
    def ok(self) -> bool:
        """Whether at least one solution was found."""
        return len(self.solutions) > 0

    @property
    def best(self) -> np.ndarray | None:
        """The first solution (closest to the seed when seeded), or None."""
        return self.solutions[0] if len(self.solutions) else None


@runtime_checkable
class IKSolver(Protocol):
    """An IK solver for one (model, end-effector link) pair."""

    name: str

    def solve(self, T_target: np.ndarray, rng: np.random.Generator,
              seed: np.ndarray | None = None, max_solutions: int = 1) -> IKResult:
        """Configurations putting the end effector at world pose ``T_target`` (4x4).

        ``rng`` is the only source of randomness. ``seed`` (n,) rad, when given, is tried
        first and the solutions are ordered by their distance to it. At most
        ``max_solutions`` distinct solutions are returned.
        """
        ...


def check_query(T_target: ArrayLike, seed: ArrayLike | None,
                n: int) -> tuple[Array, Array | None, IKResult | None]:
    """``(T, seed)`` as float arrays, or a failed :class:`IKResult` saying what is wrong with
    the query (a non-finite or non-4x4 target, a seed of the wrong shape)."""
    T = np.asarray(T_target, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        return T, None, IKResult(np.empty((0, n)), f"T_target: expected a finite 4x4 pose, got "
                                 f"shape {T.shape}", 0)
    if seed is None:
        return T, None, None
    q = np.asarray(seed, dtype=float)
    if q.shape != (n,):
        return T, None, IKResult(np.empty((0, n)), f"seed: expected shape ({n},), got "
                                 f"{q.shape}", 0)
    return T, q, None


def pose_errors(T_a: ArrayLike, T_b: ArrayLike) -> tuple[Array, Array]:
    """Position error (m) and geodesic orientation error (rad) between poses, batched.

    ``T_a`` and ``T_b`` are (..., 4, 4) and broadcast against each other; returns two arrays of
    the broadcast batch shape. The angle is ``atan2(|vee(R_a^T R_b - R_b^T R_a)|, tr - 1)``,
    accurate near 0 and near pi.
    """
    T_a = np.asarray(T_a, dtype=float)
    T_b = np.asarray(T_b, dtype=float)
    pos = np.linalg.norm(T_a[..., :3, 3] - T_b[..., :3, 3], axis=-1)
    R = np.swapaxes(T_a[..., :3, :3], -1, -2) @ T_b[..., :3, :3]
    w0 = R[..., 2, 1] - R[..., 1, 2]
    w1 = R[..., 0, 2] - R[..., 2, 0]
    w2 = R[..., 1, 0] - R[..., 0, 1]
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    ang = np.arctan2(np.sqrt(w0 * w0 + w1 * w1 + w2 * w2), tr - 1.0)
    return pos, ang


def pose_error(T_a: ArrayLike, T_b: ArrayLike) -> tuple[float, float]:
    """(position error m, orientation error rad as the geodesic angle) between two 4x4 poses."""
    pos, ang = pose_errors(T_a, T_b)
    return float(pos), float(ang)


def within_tolerance(T: ArrayLike, T_target: ArrayLike) -> NDArray[np.bool_]:
    """Whether poses T (..., 4, 4) match ``T_target`` to the IK tolerances (bool array)."""
    pos, ang = pose_errors(T, T_target)
    return (pos <= POSITION_TOL_M) & (ang <= ORIENTATION_TOL_RAD)


def random_configurations(model: KinematicModel, rng: np.random.Generator, n: int) -> Array:
    """``n`` configurations (n, dof) drawn uniformly inside the joint limits (infinite limits
    are replaced by [-pi, pi])."""
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    return rng.uniform(lo, hi, size=(n, model.n))


def order_and_select(Q: ArrayLike, seed: ArrayLike | None, max_solutions: int,
                     rng: np.random.Generator | None = None,
                     distinct_tol: float = DISTINCT_TOL_RAD) -> Array:
    """Order verified solutions and keep at most ``max_solutions`` distinct ones.

    ``Q`` (k, n) are valid solutions. With a ``seed`` (n,) they are sorted by Euclidean
    distance to it; without one they are shuffled with ``rng`` (kept in order when ``rng`` is
    None). Then they are taken greedily in that order, skipping any within ``distinct_tol``
    (max-norm, rad) of one already taken. Returns (m, n), m <= max_solutions.
    """
    Q = np.asarray(Q, dtype=float)
    if len(Q) == 0 or max_solutions <= 0:
        return Q[:0]
    if seed is not None:
        d = np.sum((Q - np.asarray(seed, dtype=float)) ** 2, axis=1)
        if max_solutions == 1:
            return Q[[int(np.argmin(d))]]
        Q = Q[np.argsort(d, kind="stable")]
    elif rng is not None:
        if max_solutions == 1:
            return Q[[int(rng.integers(len(Q)))]]
        Q = Q[rng.permutation(len(Q))]
    if max_solutions == 1:
        return Q[:1]
    kept = []
    rest = Q
    while len(rest) and len(kept) < max_solutions:
        kept.append(rest[0])
        rest = rest[np.max(np.abs(rest - rest[0]), axis=1) > distinct_tol]
    return np.array(kept)
