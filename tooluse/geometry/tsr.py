"""Task Space Regions (Berenson, Srinivasa, Ferguson, Kuffner, ICRA 2009) on numpy arrays: the
single TSR (:class:`Tsr`) and the pose helpers it needs. Chains of TSRs (Berenson, Srinivasa,
Kuffner, IJRR 2011) and unions of chains are in :mod:`tooluse.geometry.tsr_chain`.

Conventions (see :mod:`tooluse.geometry.se3`): ``T_a_b`` is the 4x4 pose of frame b in frame a;
roll-pitch-yaw are fixed-axis X-Y-Z angles, ``R = Rz(yaw) Ry(pitch) Rx(roll)``; lengths in
metres, angles in radians.

A TSR is three things: ``T0_w``, the pose of its frame w in a reference frame; ``Tw_e``, the pose
of the end frame e in w; and ``Bw``, a (6, 2) array of bounds ``[lower, upper]`` on the
displacement ``d = [x, y, z, roll, pitch, yaw]`` expressed in w. Its poses are

    ``T_ref_e = T0_w @ B(d) @ Tw_e``,  ``B(d) = make_pose(d[:3], rpy_to_matrix(d[3:]))``,

for every ``d`` inside ``Bw``.

Distance to a TSR (:meth:`Tsr.distance`). Following Berenson 2009, a pose ``T`` is mapped to
its displacement in w, ``A = T0_w^-1 @ T @ Tw_e^-1`` (the pose that frame w would need for e to
be at ``T``), with ``d_w = displacement(A)``. Each component of ``d_w`` is clamped to ``Bw``
(angles first moved by multiples of 2*pi into the bounds when an equivalent lies inside them,
else to the equivalent nearest the interval, see :func:`wrap_into`), giving ``c``. The residual
is measured between the poses ``A`` and ``B(c)``, both in frame w::

    pos = ||A[:3, 3] - c[:3]||                      (m)
    rot = angle(R(c)^T @ A[:3, :3])                  (rad, geodesic angle in [0, pi])
    distance = sqrt((w_pos * pos)^2 + (w_rot * rot)^2),   weights (w_pos, w_rot) = (1, 1)

so by default 1 m counts as much as 1 rad. ``pos`` is the distance between the origin of frame
w carried rigidly with e (the point ``Tw_e^-1`` in e) and its projection; when ``Tw_e`` has no
translation it is the distance between the e origins of ``T`` and of :meth:`Tsr.project`. For
an offset along a single rotation axis the geodesic angle equals Berenson's roll-pitch-yaw
difference; for mixed offsets it is the true angle between the two orientations, so the
distance always equals :func:`pose_distance` between ``T @ Tw_e^-1`` and the projection's.

Angle wrap and the roll-pitch-yaw gimbal. One rotation has two roll-pitch-yaw triples,
``(r, p, y)`` and ``(r + pi, pi - p, y + pi)``, and at pitch ``+-pi/2`` a one-parameter family
(only ``roll - yaw`` at ``+pi/2``, or ``roll + yaw`` at ``-pi/2``, matters). Bounds on pitch
around ``pi/2`` therefore contain orientations whose principal triple (pitch in
``[-pi/2, pi/2]``, as :func:`~tooluse.geometry.se3.matrix_to_rpy` returns it) lies outside them.
The closed form handles this by building a few candidate displacements, each inside ``Bw``: the
clamped principal triple, the clamped alternative triple, and, when ``|cos(pitch)| < 1e-4``, a
triple at the clamped pitch whose roll and yaw are chosen inside their bounds to reproduce the
observed ``roll -+ yaw``. Each candidate ``c`` is judged by the pose residual between ``B(c)``
and ``A`` above, never by comparing angles, and the best one wins. Every candidate is a member
of the TSR, so a reported distance is always achieved by a real member pose (it is an upper
bound on the exact set distance, and equals Berenson's value on single-axis offsets), and
:meth:`Tsr.contains` never accepts a pose that is not within tolerance of a member.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.geometry.se3 import invert, matrix_to_rpy

__all__ = [
    "Tsr",
    "displacement",
    "displacement_pose",
    "pose_distance",
    "pose_residual",
    "rotation_angle",
    "wrap_into",
]

Array = NDArray[np.float64]
Weights = tuple[float, float]

TWO_PI = 2.0 * math.pi
GIMBAL_TOL = 1e-4
"""``|cos(pitch)|`` below which the gimbal-family candidate is also tried (see module doc)."""

_BOUND_ROWS = ("x", "y", "z", "roll", "pitch", "yaw")


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def wrap_into(angle: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> Array | float:
    """The angle equivalent to ``angle`` (mod 2*pi) that lies in ``[lo, hi]`` if one exists,
    else the equivalent nearest the interval (just below ``lo`` or just above ``hi``).

    Vectorised: ``angle``, ``lo`` and ``hi`` broadcast together (rad). Returns a float for
    scalar input, else an array of the broadcast shape. ``wrap_into(-3.1, 3.0, 3.3)`` is
    ``2*pi - 3.1 = 3.183...``. The result is not clamped; clamp it with ``np.clip`` if needed.
    """
    a = np.asarray(angle, dtype=float)
    lo_a = np.asarray(lo, dtype=float)
    hi_a = np.asarray(hi, dtype=float)
    up = lo_a + np.mod(a - lo_a, TWO_PI)  # in [lo, lo + 2 pi)
    above = up - hi_a  # > 0 when outside: distance above hi
    below = lo_a + TWO_PI - up  # distance below lo of the equivalent up - 2 pi
    out = np.where((up <= hi_a) | (above <= below), up, up - TWO_PI)
    return float(out) if out.ndim == 0 else out


def displacement(T: ArrayLike) -> Array:
    """``[x, y, z, roll, pitch, yaw]`` (m, rad) of a pose: its translation and its principal
    roll-pitch-yaw (pitch in ``[-pi/2, pi/2]``, via ``matrix_to_rpy``).

    ``T`` is (4, 4) -> (6,), or (n, 4, 4) -> (n, 6). Inverse of :func:`displacement_pose`
    up to the roll-pitch-yaw ambiguity.
    """
    T = np.asarray(T, dtype=float)
    if T.shape == (4, 4):
        return np.concatenate([T[:3, 3], matrix_to_rpy(T[:3, :3])])
    if T.ndim == 3 and T.shape[1:] == (4, 4):
        return np.array([displacement(t) for t in T]).reshape(len(T), 6)
    raise ValueError(f"displacement: expected a (4, 4) or (n, 4, 4) pose, got shape {T.shape}")


def _rpy_matrices(rpy: Array) -> Array:
    """Rotation matrices (..., 3, 3) of roll-pitch-yaw triples (..., 3); same formula as
    ``rpy_to_matrix``, vectorised."""
    r, p, y = rpy[..., 0], rpy[..., 1], rpy[..., 2]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    R = np.empty((*rpy.shape[:-1], 3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def displacement_pose(d: ArrayLike) -> Array:
    """``B(d)``: the pose (4, 4) of displacement ``d = [x, y, z, roll, pitch, yaw]`` (m, rad),
    ``make_pose(d[:3], rpy_to_matrix(d[3:]))``. Vectorised: (..., 6) -> (..., 4, 4)."""
    d = np.asarray(d, dtype=float)
    if d.shape[-1:] != (6,):
        raise ValueError(f"displacement_pose: expected shape (..., 6), got {d.shape}")
    B = np.zeros((*d.shape[:-1], 4, 4))
    B[..., :3, :3] = _rpy_matrices(d[..., 3:])
    B[..., :3, 3] = d[..., :3]
    B[..., 3, 3] = 1.0
    return B


def rotation_angle(R: ArrayLike) -> float:
    """Geodesic angle (rad, in ``[0, pi]``) of a 3x3 rotation; accurate near 0 and pi."""
    R = np.asarray(R, dtype=float)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return float(math.atan2(0.5 * float(np.linalg.norm(v)), 0.5 * (float(np.trace(R)) - 1.0)))


def pose_residual(T_a: ArrayLike, T_b: ArrayLike) -> tuple[float, float]:
    """``(pos, rot)`` between two (4, 4) poses in one frame: the distance between their
    origins (m) and the geodesic angle between their orientations (rad)."""
    T_a = np.asarray(T_a, dtype=float)
    T_b = np.asarray(T_b, dtype=float)
    pos = float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3]))
    rot = rotation_angle(T_a[:3, :3].T @ T_b[:3, :3])
    return pos, rot


def _combine(pos: float, rot: float, weights: Weights) -> float:
    return math.hypot(weights[0] * pos, weights[1] * rot)


def _check_weights(weights: Sequence[float]) -> Weights:
    w = tuple(float(x) for x in weights)
    if len(w) != 2 or not all(math.isfinite(x) and x >= 0.0 for x in w):
        raise ValueError(
            f"weights: expected (w_pos per m, w_rot per rad), two finite numbers >= 0, got {w}"
        )
    return w  # type: ignore[return-value]


def pose_distance(T_a: ArrayLike, T_b: ArrayLike, weights: Sequence[float] = (1.0, 1.0)) -> float:
    """``sqrt((w_pos * pos)^2 + (w_rot * rot)^2)`` of :func:`pose_residual`; with the default
    weights 1 m counts as 1 rad."""
    pos, rot = pose_residual(T_a, T_b)
    return _combine(pos, rot, _check_weights(weights))


def _as_pose(T: ArrayLike, what: str) -> Array:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"{what}: expected a (4, 4) pose, got shape {T.shape}")
    return T


def _rigid(T: ArrayLike, what: str) -> Array:
    T = np.array(T, dtype=float)  # a copy
    if T.shape != (4, 4):
        raise ValueError(f"{what}: expected shape (4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError(f"{what}: expected finite numbers")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise ValueError(f"{what}: expected the last row [0, 0, 0, 1], got {T[3].tolist()}")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
        raise ValueError(f"{what}: expected a rotation (orthonormal, det +1) in [:3, :3]")
    T.setflags(write=False)
    return T


# --------------------------------------------------------------------------------------------
# a single TSR
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Tsr:
    """One Task Space Region: poses ``T_ref_e = T0_w @ B(d) @ Tw_e`` for ``d`` inside ``Bw``.

    Attributes:
        T0_w: (4, 4) pose of frame w in the reference frame.
        Tw_e: (4, 4) pose of the end frame e in frame w.
        Bw: (6, 2) bounds ``[lower, upper]`` on ``x, y, z`` (m) and ``roll, pitch, yaw`` (rad)
            of the displacement in frame w; ``lower <= upper``. Angle ranges wider than 2*pi
            simply allow every angle.

    The arrays are copied and made read-only. Raises ``ValueError`` on wrong shapes, non-finite
    values, non-rigid poses or a lower bound above its upper bound.
    """

    T0_w: Array
    Tw_e: Array
    Bw: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "T0_w", _rigid(self.T0_w, "Tsr.T0_w"))
        object.__setattr__(self, "Tw_e", _rigid(self.Tw_e, "Tsr.Tw_e"))
        Bw = np.array(self.Bw, dtype=float)
        if Bw.shape != (6, 2):
            raise ValueError(
                f"Tsr.Bw: expected shape (6, 2), rows x, y, z, roll, pitch, yaw of "
                f"[lower, upper], got {Bw.shape}"
            )
        if not np.all(np.isfinite(Bw)):
            raise ValueError("Tsr.Bw: expected finite bounds")
        for i, (lo, hi) in enumerate(Bw):
            if lo > hi:
                raise ValueError(
                    f"Tsr.Bw row {i} ({_BOUND_ROWS[i]}): expected lower <= upper, got [{lo}, {hi}]"
                )
        Bw.setflags(write=False)
        object.__setattr__(self, "Bw", Bw)

    # -- construction helpers ----------------------------------------------------------------

    @classmethod
    def from_bounds(
        cls,
        Bw: ArrayLike,
        T0_w: ArrayLike | None = None,
        Tw_e: ArrayLike | None = None,
    ) -> Tsr:
        """A TSR from its bounds (6, 2), with identity poses by default."""
        return cls(
            np.eye(4) if T0_w is None else np.asarray(T0_w, dtype=float),
            np.eye(4) if Tw_e is None else np.asarray(Tw_e, dtype=float),
            np.asarray(Bw, dtype=float),
        )

    @property
    def lower(self) -> Array:
        """(6,) lower bounds (m, rad)."""
        return self.Bw[:, 0]

    @property
    def upper(self) -> Array:
        """(6,) upper bounds (m, rad)."""
        return self.Bw[:, 1]

    def volume(self) -> float:
        """Product of the non-zero bound ranges (m and rad mixed; 1.0 if all are zero)."""
        w = self.upper - self.lower
        return float(np.prod(w[w > 0.0]))

    # -- sampling and composition ------------------------------------------------------------

    def sample_displacements(self, rng: np.random.Generator, n: int | None = None) -> Array:
        """Displacements drawn uniformly inside ``Bw``: (6,) if ``n`` is None, else (n, 6)."""
        size = (6,) if n is None else (int(n), 6)
        return rng.uniform(self.lower, self.upper, size=size)

    def pose(self, d: ArrayLike) -> Array:
        """``T0_w @ B(d) @ Tw_e`` for ``d`` (6,) -> (4, 4) or (n, 6) -> (n, 4, 4). ``d`` is not
        checked against ``Bw``."""
        d = np.asarray(d, dtype=float)
        if d.shape[-1:] != (6,) or d.ndim > 2:
            raise ValueError(f"Tsr.pose: expected d of shape (6,) or (n, 6), got {d.shape}")
        return self.T0_w @ displacement_pose(d) @ self.Tw_e

    def sample(self, rng: np.random.Generator, n: int | None = None) -> Array:
        """Poses ``T_ref_e`` drawn with ``d`` uniform in ``Bw``: (4, 4), or (n, 4, 4)."""
        return self.pose(self.sample_displacements(rng, n))

    # -- membership, distance, projection (closed form) --------------------------------------

    def w_displacement(self, T_ref_e: ArrayLike) -> Array:
        """``A = T0_w^-1 @ T_ref_e @ Tw_e^-1`` (4, 4): where frame w would be for e at
        ``T_ref_e``, in frame w; ``displacement(A)`` is Berenson's ``d_w``."""
        T = _as_pose(T_ref_e, "T_ref_e")
        return invert(self.T0_w) @ T @ invert(self.Tw_e)

    def _candidates(self, d: Array) -> list[Array]:
        """Displacements inside ``Bw`` that may reproduce the pose of raw displacement ``d``."""
        lo, hi = self.lower, self.upper
        t = np.clip(d[:3], lo[:3], hi[:3])
        r, p, y = (float(v) for v in d[3:])
        out = []
        for rpy in ((r, p, y), (r + math.pi, math.pi - p, y + math.pi)):
            a = np.clip(wrap_into(np.array(rpy), lo[3:], hi[3:]), lo[3:], hi[3:])
            out.append(np.concatenate([t, a]))
        if abs(math.cos(p)) < GIMBAL_TOL:
            for pc in {float(out[0][4]), float(out[1][4])}:
                # at pitch +pi/2 only roll - yaw matters, at -pi/2 only roll + yaw
                sigma = -1.0 if math.sin(pc) >= 0.0 else 1.0
                rc, yc = _split_sum(r + sigma * y, sigma, lo[3], hi[3], lo[5], hi[5], r)
                out.append(np.concatenate([t, [rc, pc, yc]]))
        return out

    def _closest(self, T_ref_e: ArrayLike, weights: Weights) -> tuple[Array, float, float]:
        """``(c, pos, rot)``: the best candidate displacement (6,) and its residuals."""
        A = self.w_displacement(T_ref_e)
        d = displacement(A)
        best: tuple[Array, float, float] | None = None
        best_score = math.inf
        for c in self._candidates(d):
            Rc = _rpy_matrices(c[3:])
            pos = float(np.linalg.norm(A[:3, 3] - c[:3]))
            rot = rotation_angle(Rc.T @ A[:3, :3])
            score = _combine(pos, rot, weights)
            if score < best_score:
                best, best_score = (c, pos, rot), score
        assert best is not None
        return best

    def closest(
        self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)
    ) -> tuple[Array, float]:
        """``(c, distance)``: the displacement (6,) inside ``Bw`` of the projection of
        ``T_ref_e`` (4, 4) and the distance (see module doc) to it."""
        w = _check_weights(weights)
        c, pos, rot = self._closest(T_ref_e, w)
        return c, _combine(pos, rot, w)

    def distance(self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)) -> float:
        """Berenson's distance of a pose (4, 4) to this TSR, >= 0 (module doc: clamped
        displacement in w; ``sqrt((w_pos * m)^2 + (w_rot * rad)^2)``)."""
        return self.closest(T_ref_e, weights)[1]

    def project(self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)) -> Array:
        """The member pose (4, 4) ``T0_w @ B(c) @ Tw_e`` nearest ``T_ref_e`` in the sense of
        :meth:`distance`."""
        return self.pose(self.closest(T_ref_e, weights)[0])

    def contains(self, T_ref_e: ArrayLike, tol_pos: float = 1e-6, tol_rot: float = 1e-6) -> bool:
        """Whether ``T_ref_e`` (4, 4) is a member: some candidate ``c`` inside ``Bw`` has
        ``||A_t - c_t|| <= tol_pos`` (m) and ``angle(R(c)^T A_R) <= tol_rot`` (rad)."""
        A = self.w_displacement(T_ref_e)
        for c in self._candidates(displacement(A)):
            pos = float(np.linalg.norm(A[:3, 3] - c[:3]))
            if pos > tol_pos:
                return False  # the same for every candidate
            if rotation_angle(_rpy_matrices(c[3:]).T @ A[:3, :3]) <= tol_rot:
                return True
        return False


def _split_sum(
    target: float, sigma: float, rl: float, rh: float, yl: float, yh: float, r_hint: float
) -> tuple[float, float]:
    """Roll in ``[rl, rh]`` and yaw in ``[yl, yh]`` with ``roll + sigma * yaw == target``
    (mod 2*pi) when possible, else as close as the bounds allow (``sigma`` is +-1)."""
    ul, uh = (yl, yh) if sigma > 0 else (-yh, -yl)  # u = sigma * yaw in [ul, uh]
    s_lo, s_hi = rl + ul, rh + uh
    s = float(np.clip(wrap_into(target, s_lo, s_hi), s_lo, s_hi))
    a, b = max(rl, s - uh), min(rh, s - ul)
    if a > b:  # rounding only
        a = b = min(max(0.5 * (a + b), rl), rh)
    roll = float(np.clip(wrap_into(r_hint, a, b), a, b))
    u = float(np.clip(s - roll, ul, uh))
    return roll, sigma * u
