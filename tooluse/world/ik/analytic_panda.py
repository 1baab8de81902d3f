"""Closed-form geometric IK of the Franka Emika Panda, with q7 as the free parameter.

After He & Liu, "Analytical Inverse Kinematics for Franka Emika Panda - a Geometrical Solver
for 7-DOF Manipulators with Unconventional Design" (ICCMA 2021): fix the redundancy by choosing
q7, then solve the remaining six joints in closed form, with every branch.

Geometry (modified Denavit-Hartenberg, ``T_{k-1,k} = RotX(alpha_k) TransX(a_k) RotZ(q_k)
TransZ(d_k)``), all read from the :class:`~tooluse.world.kinematics.KinematicModel` (the URDF
joint origins), never hard-coded; the solver refuses a robot that does not have this shape::

    k      1    2      3     4     5      6     7
    alpha  -    -pi/2  pi/2  pi/2  -pi/2  pi/2  pi/2
    a      -    0      0     a4    a5     0     a7       (Panda: a4 = 0.0825, a5 = -a4,
    d      d1   0      d3    0     d5     0     0         a7 = 0.088, d1 = 0.333, d3 = 0.316,
                                                         d5 = 0.384)

plus the fixed transform ``T_7_ee`` from panda_link7 to the end-effector link (for PyBullet's
panda_grasptarget: the 0.107 m flange, the hand's -pi/4 about z and the 0.105 m grasp offset).
Joint 1's frame at q1 = 0 (``T_world_shoulder``, which holds the base pose and d1) is the
frame S the geometry is solved in; its origin is the shoulder O2 (joints 1 and 2 intersect).

For one q7 (frames k are the link frames, ``W`` = O5 = O6 the wrist centre):

1. frame 6 is known: ``R_S6 = R_S7 RotZ(-q7) RotX(-pi/2)`` and
   ``W = O7 - a7 R_S7 (cos q7, -sin q7, 0)``; the shoulder in frame 6 is ``V = R_S6^T (O2 - W)``.
2. q4 from the elbow triangle O2-O4-W (sides ``sqrt(d3² + a4²)``, ``sqrt(a5² + d5²)``,
   ``|V|``): two branches ``q4 = off ± acos(...)``.
3. q6: the joint-5 axis ``z5 = (sin q6, cos q6, 0)`` (frame 6) through W lies in the elbow
   plane at the fixed signed offset ``h(q4) = a4 sin q4 - d3 cos q4 - d5`` from the foot of O2,
   so ``V . z5 = h``: two branches ``q6 = asin(h / r) - phi`` and ``pi - asin(h / r) - phi``.
4. q5 from ``x4 = (V - h z5) / l(q4)``, ``l = -a4 cos q4 - d3 sin q4 - a5``.
5. ``z3 = sin q4 x4 + cos q4 z5`` and ``R_S3 = RotZ(q1) RotY(q2) RotZ(q3)`` give the two shoulder
   branches (q1, q2, q3) and (q1 + pi, -q2, q3 + pi). At the shoulder singularity (q2 = 0,
   joint 1 and 3 axes aligned) only q1 + q3 is determined; q1 is taken from the seed (or 0).

That is 8 candidates per q7 value. q7 is swept over a grid inside its limits (containing the
seed's q7 when seeded), all (q7, branch) candidates are computed at once in numpy, wrapped into
the joint limits, filtered, verified by forward kinematics (a batched product of the same
joint transforms, cross-checked against the KinematicModel to 1e-9 when the solver is built),
polished by a Newton step in the rare case they miss the tolerance by a little, made distinct
and ordered. When a grid finds nothing, a finer one is tried.

Why one module over 400 lines: the closed form is one derivation (geometry from the URDF, the
elbow, shoulder and wrist solutions, the q7 sweep, the batched verification) whose steps use
each other's intermediate quantities; splitting it would scatter the derivation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tooluse.errors import ToolUseError
from tooluse.geometry.se3 import invert
from tooluse.world.ik.base import (
    ORIENTATION_TOL_RAD,
    POSITION_TOL_M,
    IKResult,
    check_query,
    order_and_select,
    pose_errors,
)
from tooluse.world.ik.dls import rotation_error
from tooluse.world.kinematics import KinematicModel

__all__ = ["AnalyticPandaIK", "PandaGeometry", "derive_panda_geometry"]

Array = NDArray[np.float64]
_HALF_PI = np.pi / 2
# alpha_k of joints 2..7 (joint 1's frame is absorbed into T_world_shoulder)
_PANDA_ALPHA = (-_HALF_PI, _HALF_PI, _HALF_PI, -_HALF_PI, _HALF_PI, _HALF_PI)
_STRUCTURE_TOL = 1e-9  # m and rad, in the decomposition of the joint origins
_TWO_PI = 2.0 * np.pi
_POS_TOL2 = POSITION_TOL_M ** 2
_TRACE_MIN = 1.0 + 2.0 * np.cos(ORIENTATION_TOL_RAD)  # trace(R_T^T R) at the tolerance
_TRACE_NEAR = 1.0 + 2.0 * np.cos(1e-2)  # near misses worth a Newton step: < 1 cm, < 0.01 rad


@dataclass(frozen=True)
class PandaGeometry:
    """The Panda's kinematic constants as read from a KinematicModel (m, rad).

    ``T_world_shoulder`` is joint 1's frame at q1 = 0 in the world (base pose and d1 included);
    ``T_7_ee`` the pose of the end-effector link in panda_link7 (flange, hand, grasp offset);
    ``origins`` the seven joint origins ``T_{k-1,k}`` at q = 0 (the first one in the world),
    each followed by a rotation q_k about its child frame's z axis.
    """

    d1: float
    d3: float
    d5: float
    a4: float
    a5: float
    a7: float
    T_world_shoulder: Array
    T_7_ee: Array
    origins: Array  # (7, 4, 4)
    child_links: tuple[str, ...]

    @property
    def flange_to_ee_m(self) -> float:
        """Distance along z7 from the joint-7 frame to the end-effector origin (m)."""
        return float(self.T_7_ee[2, 3])

    @property
    def reach_m(self) -> tuple[float, float]:
        """(min, max) shoulder-to-wrist-centre distance of the elbow triangle (m)."""
        l24 = np.hypot(self.d3, self.a4)
        l46 = np.hypot(self.d5, self.a5)
        return abs(l24 - l46), l24 + l46


def _refuse(why: str) -> ToolUseError:
    return ToolUseError(f"analytic IK: the robot's kinematics do not match the Panda structure "
                        f"(He & Liu geometry): {why}; use the 'dls' IK solver instead")


def _decompose(T: Array, k: int) -> tuple[float, float, float]:
    """(alpha, a, d) with ``T = RotX(alpha) TransX(a) TransZ(d)``; refuses otherwise."""
    R, t = T[:3, :3], T[:3, 3]
    if abs(R[0, 0] - 1.0) > _STRUCTURE_TOL:
        raise _refuse(f"joint {k}'s origin is not a rotation about x (R = "
                      f"{np.round(R, 3).tolist()})")
    alpha = float(np.arctan2(R[2, 1], R[1, 1]))
    sa, ca = np.sin(alpha), np.cos(alpha)
    d = float(-sa * t[1] + ca * t[2])
    if abs(ca * t[1] + sa * t[2]) > _STRUCTURE_TOL:
        raise _refuse(f"joint {k}'s origin offset {np.round(t, 4).tolist()} is not "
                      f"a-along-x plus d-along-z")
    return alpha, float(t[0]), d


def _angle_diff(a: float, b: float) -> float:
    return float(abs((a - b + np.pi) % _TWO_PI - np.pi))


def derive_panda_geometry(model: KinematicModel, link: str) -> PandaGeometry:
    """Read the Panda constants from ``model`` for end-effector ``link``; ToolUseError saying
    why when the structure differs (joint count, joint origins, axes, a moving end effector)."""
    if model.n != 7:
        raise _refuse(f"expected 7 arm joints, got {model.n}")
    try:
        model.link_index(link)
    except ValueError as exc:
        raise ToolUseError(str(exc)) from None
    children = model.arm_joint_links
    q0 = np.zeros(7)
    frames = np.array([model.fk(q0, c) for c in children])  # (7, 4, 4) world, at q = 0
    origins = np.empty((7, 4, 4))
    origins[0] = frames[0]
    for k in range(1, 7):
        origins[k] = invert(frames[k - 1]) @ frames[k]
    params = [_decompose(origins[k], k + 1) for k in range(1, 7)]
    for k, ((alpha, a, d), want) in enumerate(zip(params, _PANDA_ALPHA, strict=True), start=2):
        if _angle_diff(alpha, want) > 1e-6:
            raise _refuse(f"joint {k} twist alpha = {alpha:.4f} rad, expected {want:.4f}")
        if k in (2, 3, 6) and abs(a) > _STRUCTURE_TOL:
            raise _refuse(f"joint {k} has a link length a = {a:.4f} m, expected 0")
        if k in (2, 4, 6, 7) and abs(d) > _STRUCTURE_TOL:
            raise _refuse(f"joint {k} has an offset d = {d:.4f} m, expected 0")
    (_, _, _), (_, _, d3), (_, a4, _), (_, a5, d5), _, (_, a7, _) = params
    d1 = float((invert(model.T_world_base) @ frames[0])[2, 3])
    geo = PandaGeometry(d1=d1, d3=d3, d5=d5, a4=a4, a5=a5, a7=a7,
                        T_world_shoulder=frames[0].copy(),
                        T_7_ee=invert(frames[6]) @ model.fk(q0, link),
                        origins=origins, child_links=children)
    if min(abs(d3), abs(d5)) < 1e-6 or abs(a7) < 1e-6:
        raise _refuse(f"degenerate lengths d3 = {d3}, d5 = {d5}, a7 = {a7}")
    # The closed form assumes every joint turns about +z of its child frame and the end
    # effector is rigidly attached to link 7: check the whole chain against the model's FK.
    rng = np.random.default_rng(12345)
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    q = np.vstack([rng.uniform(lo, hi, size=(16, 7)), lo, hi])
    pos, ang = pose_errors(_ChainFK(geo).fk(q), model.fk(q, link))
    if max(pos.max(), ang.max()) > 1e-9:
        raise _refuse(f"FK of the Panda chain differs from the model by {pos.max():.2e} m / "
                      f"{ang.max():.2e} rad (joint axes not +z, or '{link}' not rigidly "
                      f"attached to {children[-1]})")
    return geo


class _ChainFK:
    """Batched FK ``T_world_ee(q)`` as ``prod_k origin_k RotZ(q_k)`` times ``T_7_ee``.

    Each factor is ``cos q_k P_k + sin q_k Q_k + C_k`` with constant (4, 4) matrices, so the
    seven factors of N configurations are built in three numpy operations and multiplied in a
    balanced tree (three batched matmuls).
    """

    def __init__(self, geo: PandaGeometry) -> None:
        Pz = np.diag([1.0, 1.0, 0.0, 0.0])
        Qz = np.zeros((4, 4))
        Qz[0, 1], Qz[1, 0] = -1.0, 1.0
        Cz = np.diag([0.0, 0.0, 1.0, 1.0])
        origins = geo.origins
        P, Q, C = origins @ Pz, origins @ Qz, origins @ Cz
        P[6], Q[6], C[6] = P[6] @ geo.T_7_ee, Q[6] @ geo.T_7_ee, C[6] @ geo.T_7_ee
        self._P, self._Q, self._C = P, Q, C

    def fk(self, q: Array) -> Array:
        """World poses (N, 4, 4) of the end effector for q (N, 7)."""
        c = np.cos(q)[:, :, None, None]
        s = np.sin(q)[:, :, None, None]
        A = c * self._P + s * self._Q + self._C  # (N, 7, 4, 4)
        B = A[:, 0:6:2] @ A[:, 1:6:2]  # (01) (23) (45)
        return (B[:, 0] @ B[:, 1]) @ (B[:, 2] @ A[:, 6])


class AnalyticPandaIK:
    """Closed-form Panda IK (He & Liu geometry), q7 swept over grids; see the module doc.

    ``grids`` are the numbers of q7 values tried in turn (the next, finer grid only when the
    previous one found no solution); each q7 value yields up to 8 candidates.
    ``newton_steps`` bounds the polishing of candidates that miss the tolerance slightly.
    """

    name = "analytic"

    def __init__(self, model: KinematicModel, link: str, *,
                 grids: Sequence[int] = (24, 192, 1536), newton_steps: int = 2) -> None:
        self.model = model
        self.link = link
        self.geometry = derive_panda_geometry(model, link)
        self.grids = tuple(int(g) for g in grids)
        if not self.grids or min(self.grids) < 1:
            raise ToolUseError(f"analytic IK: grids must be positive sizes, got {grids}")
        self.newton_steps = int(newton_steps)
        g = self.geometry
        self._fk = _ChainFK(g)
        self._inv_shoulder = invert(g.T_world_shoulder)
        self._inv_tail = invert(g.T_7_ee)
        self._lower = model.lower.copy()
        self._upper = model.upper.copy()
        self._lo_fin = np.where(np.isfinite(self._lower), self._lower, -np.pi)
        self._hi_fin = np.where(np.isfinite(self._upper), self._upper, np.pi)
        l24sq = g.d3 ** 2 + g.a4 ** 2
        l46sq = g.d5 ** 2 + g.a5 ** 2
        self._k1 = l24sq + l46sq
        self._k2 = 1.0 / (2.0 * np.sqrt(l24sq * l46sq))
        self._consts = (g.a4, g.a5, g.a7, g.d3, g.d5)
        self._q7_range = (float(self._lo_fin[6]), float(self._hi_fin[6]))
        self._grid_steps: dict[int, Array] = {}
        self._lo_col = self._lo_fin[:, None]
        self._up_col = self._upper[:, None]
        lo, hi = g.reach_m
        self._reach = (lo - 1e-9, hi + 1e-9)
        # q4 = off +- theta, theta the elbow angle at O4 between O4->O2 and O4->W
        self._off4 = float(np.arctan2(-g.d3, -g.a4) - np.arctan2(g.d5, g.a5))

    # -- the closed form ------------------------------------------------------------------

    def _q7_grid(self, size: int, seed: Array | None, rng: np.random.Generator) -> Array:
        lo, hi = self._q7_range
        steps = self._grid_steps.get(size)
        if steps is None:
            steps = self._grid_steps[size] = (hi - lo) / size * np.arange(size)
        step = (hi - lo) / size
        if seed is not None:
            start = lo + (min(max(float(seed[6]), lo), hi) - lo) % step
        else:
            start = lo + step * rng.random()
        return steps + start

    def _candidates(self, T_S7: Array, q7: Array, q1_singular: float) -> Array:
        """All closed-form candidates (7, 8 G) for the q7 values (G,), NaN where a branch
        does not exist (out of the elbow triangle, no q6), angles not yet wrapped.

        Frame-6 quantities (the module doc) in closed form: with ``v = (vx, vy, vz)`` the
        shoulder in frame 6, ``r² = vx² + vy²`` and ``D = sqrt(r² - h²)``, the two q6 branches
        are ``z5 = (s6, c6) = ((h vx -+ D vy), (+-D vx + h vy)) / r²`` and
        ``q5 = atan2(vz / l, +-D / l)``. In S, ``V_S = -W_S`` and ``z5_S = s6 x6 - c6 z7``.
        """
        a4, a5, a7, d3, d5 = self._consts
        G = q7.shape[0]
        R = T_S7[:3, :3]
        p = T_S7[:3, 3]
        ox, oy, oz = (p @ R).tolist()  # O7 in frame 7
        c7, s7 = np.cos(q7), np.sin(q7)
        vx = a7 - (c7 * ox - s7 * oy)  # the shoulder O2 in frame 6 (G,)
        vz = -(s7 * ox + c7 * oy)
        r2 = vx * vx + oz * oz  # vy = oz
        theta = np.arccos((self._k1 - r2 - vz * vz) * self._k2)  # NaN: out of reach
        # 3-vectors are stored component-first, (3, ..., G), so numpy's inner loops run over G
        x6 = R[:, 0, None] * c7 - R[:, 1, None] * s7  # (3, G) x6 in S
        W = p[:, None] - a7 * x6  # wrist centre in S (3, G)
        Q = np.empty((7, 2, 2, 2, G))  # (joints, shoulder, q6, q4 branches, G)
        q4 = Q[3, 0, 0]  # (2 q4 branches, G)
        np.add(theta, self._off4, out=q4[0])
        np.subtract(self._off4, theta, out=q4[1])
        c4, s4 = np.cos(q4), np.sin(q4)
        h = a4 * s4 - d3 * c4 - d5
        il = 1.0 / (-a4 * c4 - d3 * s4 - a5)
        Dpm = np.empty((2, 2, G))  # (2 q6 branches, 2 q4 branches, G)
        np.sqrt(r2 - h * h, out=Dpm[0])  # NaN: no q6
        np.negative(Dpm[0], out=Dpm[1])
        np.arctan2(vz * il, Dpm * il, out=Q[4, 0])
        inv_r2 = 1.0 / r2
        c6 = (Dpm * vx + h * oz) * inv_r2
        s6 = (h * vx - Dpm * oz) * inv_r2
        np.arctan2(s6, c6, out=Q[5, 0])
        z5 = s6 * x6[:, None, None] - c6 * R[:, 2, None, None, None]  # (3, 2, 2, G) in S
        alpha = s4 * il
        z3 = (c4 - h * alpha) * z5 - alpha * W[:, None, None]  # elbow axis in S
        c4il = c4 * il
        x3z = -(c4il * h + s4) * z5[2] - c4il * W[2]
        y3z = (z5[1] * W[0] - z5[0] * W[1]) * il
        z3x, z3y = z3[0], z3[1]
        sxy = np.hypot(z3x, z3y)
        q1 = np.arctan2(z3y, z3x, out=Q[0, 0])
        q3 = np.arctan2(y3z, -x3z, out=Q[2, 0])
        singular = sxy < 1e-9
        if singular.any():  # q2 = 0: R_S3 = RotZ(q1 + q3), x3 = (cos, sin, 0)(q1 + q3)
            x3 = -(c4il * h + s4) * z5 - c4il * W[:, None, None]
            q1[singular] = q1_singular
            q3[singular] = (np.arctan2(x3[1], x3[0]) - q1_singular)[singular]
        np.add(q1, np.pi, out=Q[0, 1])
        np.arctan2(sxy, z3[2], out=Q[1, 0])
        np.negative(Q[1, 0], out=Q[1, 1])
        np.add(q3, np.pi, out=Q[2, 1])
        Q[3, 0, 1] = q4  # q4 was written into Q[3, 0, 0]
        Q[3, 1] = Q[3, 0]
        Q[4:6, 1] = Q[4:6, 0]
        Q[6] = q7
        return Q.reshape(7, -1)

    def _wrap_valid(self, Q: Array) -> Array:
        """Candidates (7, M) wrapped into [lower, lower + 2 pi) and kept when inside the
        limits: (k, 7)."""
        Q = Q - _TWO_PI * np.floor((Q - self._lo_col) * (1.0 / _TWO_PI))
        return Q[:, np.all(self._up_col >= Q, axis=0)].T  # NaN columns fail the comparison

    # -- verification ---------------------------------------------------------------------

    def _verify(self, Q: Array, T: Array) -> Array:
        """The rows of Q (k, 7) that reach T within tolerance, polishing near misses.

        The orientation test uses ``trace(R_T^T R) >= 1 + 2 cos(tol)``, the same as
        ``angle <= tol`` for angles in [0, pi], without an arctan.
        """
        F = self._fk.fk(Q)
        d = F[:, :3, 3] - T[:3, 3]
        pos2 = (d * d).sum(axis=1)
        tr = (F[:, :3, :3] * T[:3, :3]).sum(axis=(1, 2))
        good = (pos2 <= _POS_TOL2) & (tr >= _TRACE_MIN)
        if good.all():
            return Q
        near = ~good & (pos2 < 1e-4) & (tr >= _TRACE_NEAR)
        out = Q[good]
        if near.any() and self.newton_steps > 0:
            fixed = self._newton(Q[near], T)
            if len(fixed):
                out = np.vstack([out, fixed])
        return out

    def _newton(self, Q: Array, T: Array) -> Array:
        """A few undamped Gauss-Newton steps (model Jacobian) on near misses; the ones that end
        inside the limits and the tolerance."""
        model, link = self.model, self.link
        for _ in range(self.newton_steps):
            F = model.fk(Q, link)
            err = np.concatenate([T[:3, 3] - F[:, :3, 3],
                                  rotation_error(F[:, :3, :3], T[:3, :3])], axis=1)
            dq = np.einsum("nij,nj->ni", np.linalg.pinv(model.jacobian(Q, link)), err)
            Q = np.clip(Q + dq, self._lower, self._upper)
        pos, ang = pose_errors(self._fk.fk(Q), T)
        return Q[(pos <= POSITION_TOL_M) & (ang <= ORIENTATION_TOL_RAD)]

    # -- the query ------------------------------------------------------------------------

    def solve(self, T_target: np.ndarray, rng: np.random.Generator,
              seed: np.ndarray | None = None, max_solutions: int = 1) -> IKResult:
        """Solutions (k, 7) for the end-effector world pose ``T_target`` (4x4); see the module
        doc. ``seed`` (7,) rad puts its q7 on the grid and orders the solutions; without a
        seed the grid offset and the order are drawn from ``rng``."""
        T, seed, bad = check_query(T_target, seed, 7)
        if bad is not None:
            return bad
        T_S7 = self._inv_shoulder @ T @ self._inv_tail
        # |W| lies in |O7| -+ a7 for every q7: beyond the elbow triangle's range, no grid helps
        x, y, z = T_S7[:3, 3].tolist()
        d7 = math.sqrt(x * x + y * y + z * z)
        if d7 - abs(self.geometry.a7) > self._reach[1] or \
                d7 + abs(self.geometry.a7) < self._reach[0]:
            return IKResult(np.empty((0, 7)), self._failure_reason(T_S7, 0), 0)
        q1_singular = float(seed[0]) if seed is not None else 0.0
        evaluations = 0
        found = np.empty((0, 7))
        with np.errstate(invalid="ignore", divide="ignore"):
            for size in self.grids:
                Q = self._candidates(T_S7, self._q7_grid(size, seed, rng), q1_singular)
                evaluations += Q.shape[1]
                Q = self._wrap_valid(Q)
                if not len(Q):
                    continue
                found = self._pick(Q, T, seed, max_solutions, rng)
                if len(found):
                    break
        if len(found):
            return IKResult(found, "", evaluations)
        return IKResult(np.empty((0, 7)), self._failure_reason(T_S7, evaluations), evaluations)

    def _pick(self, Q: Array, T: Array, seed: Array | None, max_solutions: int,
              rng: np.random.Generator) -> Array:
        """Verify candidates (in limits) and select up to ``max_solutions`` distinct ones."""
        if max_solutions == 1 and len(Q) > 2:  # verify only the best (or a random) one first
            if seed is not None:
                d = Q - seed
                first = Q[[int(np.argmin(np.einsum("ij,ij->i", d, d)))]]
            else:
                first = Q[[int(rng.random() * len(Q))]]
            if len(self._verify(first, T)):
                return first
        ok = self._verify(Q, T)
        return order_and_select(ok, seed, max_solutions, rng)

    def _failure_reason(self, T_S7: Array, evaluations: int) -> str:
        g = self.geometry
        q7 = np.linspace(self._lo_fin[6], self._hi_fin[6], 721)
        R, p = T_S7[:3, :3], T_S7[:3, 3]
        W = p[None] - g.a7 * (np.cos(q7)[:, None] * R[:, 0] - np.sin(q7)[:, None] * R[:, 1])
        dist = np.linalg.norm(W, axis=1)
        lo, hi = g.reach_m
        grids = ", ".join(str(s) for s in self.grids)
        if dist.min() > hi + 1e-9:
            return (f"target out of reach: wrist centre {dist.min():.3f} m from the shoulder, "
                    f"the arm reaches {hi:.3f} m")
        if dist.max() < lo - 1e-9:
            return (f"target out of reach (too close): wrist centre {dist.max():.3f} m from the "
                    f"shoulder, the elbow folds to {lo:.3f} m at least")
        return (f"no solution within joint limits after {evaluations} candidates "
                f"(q7 grids of {grids} values)")

