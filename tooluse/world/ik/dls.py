"""Batched damped-least-squares (Levenberg-Marquardt) IK for any KinematicModel.

Many starting configurations are iterated at once in numpy: the given seed (if any) plus
random configurations inside the joint limits. Each iteration evaluates forward kinematics and
the geometric Jacobian of the whole batch, takes the damped step
``dq = J^T (J J^T + lambda² I)^-1 e`` (``e`` the 6-vector of world position error, m, and
rotation-vector error, rad), clamps it into the joint limits and keeps it only when it lowers
the error; the damping ``lambda`` of each batch member shrinks after a good step and grows after
a bad one (adaptive damping). A round ends when enough distinct solutions are found or after
``iterations`` steps; then a new round restarts from fresh random configurations, up to
``restarts`` rounds. Every solution is checked with the model's FK before it is returned.

FK and the Jacobian are computed by :class:`JointChain`, a compact form of the model's chain to
the end-effector link in which every joint moves along or about z, so the whole batch is
updated with a few large numpy operations per joint. It is cross-checked against the
KinematicModel when the solver is built; if the model's internals ever disagree, the solver
falls back to the model's own (slower) ``fk`` and ``jacobian``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tooluse.errors import ToolUseError
from tooluse.world.ik.base import (
    IKResult,
    check_query,
    order_and_select,
    pose_errors,
    random_configurations,
    within_tolerance,
)
from tooluse.world.kinematics import KinematicModel

__all__ = ["DLSIK", "JointChain", "make_chain", "rotation_error"]

Array = NDArray[np.float64]


def _align_z(axis: Array) -> Array:
    """A rotation (3, 3) taking +z to the unit vector ``axis``."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, axis)
    s, c = float(np.linalg.norm(v)), float(axis @ z)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K * ((1.0 - c) / (s * s))


class JointChain:
    """FK and geometric Jacobian of one link, batched, with every joint about/along +z.

    Joint k's frame ``F_k = F_{k-1} M_k Z_k(q)`` (``Z`` a rotation about or a translation
    along z; ``F_0`` the world), so its z column is the joint axis in the world and its origin
    lies on it; the link pose is ``F_last @ tail``. Built from the model's compiled chain.
    """

    def __init__(self, model: KinematicModel, link: str) -> None:
        steps, tail = model.compiled_chain(model.link_index(link))
        n = model.n
        self.n = n
        self.var = np.array([jt.var for _, jt in steps], dtype=int)
        self.revolute = np.array([jt.kind == "revolute" for _, jt in steps])
        mats = []
        A_prev = np.eye(4)
        for i, (origin, jt) in enumerate(steps):
            A = np.eye(4)
            A[:3, :3] = _align_z(np.asarray(jt.axis, dtype=float))
            left = model.T_world_base if i == 0 else A_prev.T  # A is a rotation: A^-1 = A^T
            mats.append(left @ origin @ A)
            A_prev = A
        self._tail = A_prev.T @ tail if mats else model.T_world_base @ tail
        m = len(mats)
        Pz = np.diag([1.0, 1.0, 0.0, 0.0])
        Qz = np.zeros((4, 4))
        Qz[0, 1], Qz[1, 0] = -1.0, 1.0
        Cz = np.diag([0.0, 0.0, 1.0, 1.0])
        M = np.array(mats).reshape(m, 4, 4)
        self._P = np.empty((m, 4, 4))
        self._Q = np.empty((m, 4, 4))
        self._C = np.empty((m, 4, 4))
        for k in range(m):
            if self.revolute[k]:
                self._P[k], self._Q[k], self._C[k] = M[k] @ Pz, M[k] @ Qz, M[k] @ Cz
            else:  # prismatic: M TransZ(q) = M + q (M e_z) e_4^T
                self._P[k] = 0.0
                self._P[k][:, 3] = M[k][:, 2]
                self._Q[k] = 0.0
                self._C[k] = M[k]
        self._all_revolute = bool(self.revolute.all())

    def fk_jacobian(self, q: Array) -> tuple[Array, Array]:
        """World link poses (N, 4, 4) and world-frame Jacobians ``[v; w]`` (N, 6, n) of the
        link origin, for q (N, n)."""
        N = q.shape[0]
        qv = q[:, self.var]  # (N, m)
        if self._all_revolute:
            c = np.cos(qv)[:, :, None, None]
            s = np.sin(qv)[:, :, None, None]
            A = c * self._P + s * self._Q + self._C
        else:
            c = np.where(self.revolute, np.cos(qv), qv)[:, :, None, None]
            s = np.where(self.revolute, np.sin(qv), 0.0)[:, :, None, None]
            A = c * self._P + s * self._Q + self._C
        m = A.shape[1]
        F = np.empty((N, m, 4, 4))
        T = A[:, 0]
        F[:, 0] = T
        for k in range(1, m):
            T = T @ A[:, k]
            F[:, k] = T
        E = T @ self._tail if m else np.broadcast_to(self._tail, (N, 4, 4)).copy()
        z = F[:, :, :3, 2]  # (N, m, 3) joint axes
        r = E[:, None, :3, 3] - F[:, :, :3, 3]  # (N, m, 3) joint origin -> link origin
        J = np.zeros((N, 6, self.n))
        cols = np.empty((N, 6, m))
        zx, zy, zz = z[..., 0], z[..., 1], z[..., 2]
        rx, ry, rz = r[..., 0], r[..., 1], r[..., 2]
        cols[:, 0] = zy * rz - zz * ry
        cols[:, 1] = zz * rx - zx * rz
        cols[:, 2] = zx * ry - zy * rx
        cols[:, 3:] = np.swapaxes(z, 1, 2)
        if not self._all_revolute:
            pri = ~self.revolute
            cols[:, :3, pri] = np.swapaxes(z[:, pri], 1, 2)
            cols[:, 3:, pri] = 0.0
        J[:, :, self.var] = cols
        return E, J


def rotation_error(R: Array, R_target: Array) -> Array:
    """Rotation vectors (N, 3), world axes, of ``R_target R^T`` for R (N, 3, 3)."""
    E = R_target @ np.swapaxes(R, 1, 2)
    w0 = E[:, 2, 1] - E[:, 1, 2]
    w1 = E[:, 0, 2] - E[:, 2, 0]
    w2 = E[:, 1, 0] - E[:, 0, 1]
    s2 = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)  # 2 sin(angle)
    ang = np.arctan2(s2, E[:, 0, 0] + E[:, 1, 1] + E[:, 2, 2] - 1.0)
    scale = np.where(s2 > 1e-12, ang / np.maximum(s2, 1e-300), 0.5)
    return np.stack([w0, w1, w2], axis=1) * scale[:, None]


class _PublicChain:
    """Fallback: the model's own ``fk`` and ``jacobian`` (slower, always right)."""

    def __init__(self, model: KinematicModel, link: str) -> None:
        self.model, self.link = model, link

    def fk_jacobian(self, q: Array) -> tuple[Array, Array]:
        return self.model.fk(q, self.link), self.model.jacobian(q, self.link)


def make_chain(model: KinematicModel, link: str) -> JointChain | _PublicChain:
    """A :class:`JointChain` checked against the model (1e-9), else the public fallback."""
    try:
        chain = JointChain(model, link)
        rng = np.random.default_rng(7)
        q = random_configurations(model, rng, 8)
        E, J = chain.fk_jacobian(q)
        pos, ang = pose_errors(E, model.fk(q, link))
        if max(pos.max(), ang.max()) < 1e-9 and \
                np.abs(J - model.jacobian(q, link)).max() < 1e-9:
            return chain
    except (AttributeError, TypeError, ValueError, IndexError, np.linalg.LinAlgError):
        pass
    return _PublicChain(model, link)


class DLSIK:
    """Batched damped least squares with adaptive damping and random restarts.

    Options: ``batch`` starting configurations per round (the seed, when given, is one of the
    first round's), ``iterations`` per round, ``restarts`` rounds at most (so at most
    ``restarts * iterations`` iterations), initial damping ``damping`` (m-rad units), and
    ``max_step`` (rad) bounding one step's largest joint change.
    """

    name = "dls"

    def __init__(self, model: KinematicModel, link: str, *, batch: int = 16,
                 iterations: int = 60, restarts: int = 5, damping: float = 0.05,
                 max_step: float = 0.5) -> None:
        try:
            model.link_index(link)
        except ValueError as exc:
            raise ToolUseError(str(exc)) from None
        if batch < 1 or iterations < 1 or restarts < 1:
            raise ToolUseError(f"dls IK: batch, iterations and restarts must be >= 1, got "
                               f"{batch}, {iterations}, {restarts}")
        self.model, self.link = model, link
        self.batch, self.iterations, self.restarts = int(batch), int(iterations), int(restarts)
        self.damping, self.max_step = float(damping), float(max_step)
        self._chain = make_chain(model, link)
        self._lo, self._hi = model.lower, model.upper

    def _error(self, E: Array, T: Array) -> tuple[Array, Array]:
        """(6-vector errors (N, 6), squared norms (N,)) of link poses E (N, 4, 4) vs T."""
        e = np.empty((E.shape[0], 6))
        e[:, :3] = T[:3, 3] - E[:, :3, 3]
        e[:, 3:] = rotation_error(E[:, :3, :3], T[:3, :3])
        return e, np.einsum("ni,ni->n", e, e)

    def solve(self, T_target: np.ndarray, rng: np.random.Generator,
              seed: np.ndarray | None = None, max_solutions: int = 1) -> IKResult:
        """Solutions (k, n) for the link's world pose ``T_target`` (4x4); see the module doc."""
        n = self.model.n
        T, seed, bad = check_query(T_target, seed, n)
        if bad is not None:
            return bad
        found: list[Array] = []
        evaluations = 0
        best_err = np.inf
        # a solution is accepted at half the tolerances, then verified by the model's FK
        pos_tol2, rot_tol2 = (0.5e-4) ** 2, (0.5e-3) ** 2
        for rnd in range(self.restarts):
            q = random_configurations(self.model, rng, self.batch)
            if rnd == 0 and seed is not None:
                q[0] = np.clip(seed, self._lo, self._hi)
            E, J = self._chain.fk_jacobian(q)
            e, err = self._error(E, T)
            evaluations += len(q)
            lam2 = np.full(len(q), self.damping ** 2)
            eye = np.eye(6)
            active = np.ones(len(q), dtype=bool)
            for _ in range(self.iterations):
                conv = (np.einsum("ni,ni->n", e[:, :3], e[:, :3]) <= pos_tol2) & \
                    (np.einsum("ni,ni->n", e[:, 3:], e[:, 3:]) <= rot_tol2)
                done = conv & active
                if done.any():
                    found.extend(q[done])
                    active &= ~conv
                    if self._enough(found, seed, max_solutions):
                        break
                active &= lam2 < 1e6  # stuck: damping blew up
                if not active.any():
                    break
                idx = np.flatnonzero(active)
                Ja, ea = J[idx], e[idx]
                JJt = Ja @ np.swapaxes(Ja, 1, 2) + lam2[idx, None, None] * eye
                dq = np.einsum("nji,nj->ni", Ja, np.linalg.solve(JJt, ea[:, :, None])[..., 0])
                big = np.abs(dq).max(axis=1)
                dq *= np.minimum(1.0, self.max_step / np.maximum(big, 1e-300))[:, None]
                q_new = np.clip(q[idx] + dq, self._lo, self._hi)
                E_new, J_new = self._chain.fk_jacobian(q_new)
                e_new, err_new = self._error(E_new, T)
                evaluations += len(idx)
                better = err_new < err[idx]
                acc = idx[better]
                q[acc], e[acc], err[acc], J[acc] = q_new[better], e_new[better], \
                    err_new[better], J_new[better]
                lam2[acc] *= 0.1
                lam2[idx[~better]] *= 10.0
                np.maximum(lam2, 1e-10, out=lam2)
            best_err = min(best_err, float(np.sqrt(err.min())))
            if self._enough(found, seed, max_solutions):
                break
        sols = self._verified(np.array(found).reshape(-1, n), T)
        sols = order_and_select(sols, seed, max_solutions, rng)
        if len(sols):
            return IKResult(sols, "", evaluations)
        return IKResult(np.empty((0, n)),
                        f"no solution within joint limits after {self.restarts} rounds of "
                        f"{self.batch} starts x {self.iterations} iterations (smallest error "
                        f"{best_err:.3g} in m/rad units); the target may be out of reach",
                        evaluations)

    def _enough(self, found: list[Array], seed: Array | None, max_solutions: int) -> bool:
        if len(found) < max_solutions:
            return False
        if max_solutions == 1:
            return True
        return len(order_and_select(np.array(found), None, max_solutions)) >= max_solutions

    def _verified(self, Q: Array, T: Array) -> Array:
        if not len(Q):
            return Q
        ok = within_tolerance(self.model.fk(Q, self.link), T) & self.model.within_limits(Q)
        return Q[ok]
