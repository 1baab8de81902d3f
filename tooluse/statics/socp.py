"""The force problem as batched second-order cone programs, solved by Clarabel.

One *case* is the tool at one waypoint (and, for the torques, one arm configuration). Every
wrench is on the tool, ``[f, m]`` in the contact axes (the end-effector frame: origin between
the pads, y along the pad normal) about the contact origin, N and N·m:

* ``fixed`` (K, 6): what does not scale, the tool's weight;
* ``work`` (K, 6): what the part resists the motion with, scaled by ``s``;
* the hand's wrench ``H h`` from the hand's variables ``h`` (:class:`Hand`);
* the part's reactions ``R r`` (K, 6, nr): columns in blocks (:class:`Block`), a bilateral
  block free, a friction contact ``(f_n, f_t1, f_t2)`` in its Coulomb cone.

Equilibrium is ``fixed + s work + H h + R r = 0``. With ``torque`` (:class:`Torque`) the arm
holds the hand's wrench: ``tau = tau0 + A H h`` within ``+-lim`` (``A = J^T`` in the contact
axes, ``tau0`` the arm's gravity torques). Two questions are asked (:func:`solve`):

* ``"scale"``: the critical load scale ``s*``, the largest ``s`` in ``[0, S_MAX]`` up to which
  every scale holds: a distribution at ``s`` and one at ``s = 0`` (convexity gives every scale
  between); 0 when even ``s = 0`` is infeasible (the tool's weight alone is not held);
* ``"ratio"``: at ``s = 1``, the least worst-joint ``|tau_j| / lim_j`` over the
  distributions (infinite when none exists): C2's figure;
* ``"least"``: at ``s = 1``, the distribution that loads the pads least in their cones'
  units, ``sum ((t_x² + t_z² + (m_y / k)²) / mu² + (m_x² + m_z²) / r²)`` (N²; for the
  one-patch models ``f_y²`` besides), within the torque limits: the force plan's, the
  controller's feed-forward (value: that cost; infinite when none exists). It prefers a
  force at a lever to a couple the pads must hold, as a person pushes a wrench's end.

The K cases are independent blocks of one program (objective: the sum of theirs), so one solve
gives every case's optimum (in programs of at most :data:`CHUNK` cases); when the solver does
not report a program solved (a case is infeasible), each of its cases is solved alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import clarabel
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

__all__ = ["CHUNK", "S_MAX", "TORSION_PER_RADIUS", "Block", "Hand", "Solution", "Torque",
           "contact_basis", "solve"]

Array = NDArray[np.float64]

TORSION_PER_RADIUS = 0.6
"""``k / r``: a circular patch of radius ``r`` with a uniform pressure resists a torsion about
its normal up to ``k mu n`` with ``k = 0.6 r`` (thesis §4.1, after eq. 4.1, citing Xydas and
Kao 1999 and Shi et al. 2017). The grasp models and the pads' torsional friction in
simulation (:mod:`tooluse.sim.execute`) use it."""

S_MAX = 100.0
"""The largest load scale searched (x the work wrench): a case that holds at ``S_MAX`` has
``s* = S_MAX``, read as "at least"."""

CHUNK = 12
"""Cases per program: the interior-point iterations grow with the number of blocks (the
worst one sets them), so several small programs beat one large one. ``results/chunk_size.py``
times the 81 calls of one grasps trial of the hammer per size: on this 2-core machine
(2026-12-18) 12 cases took 0.94 s and 1.15 s in two sessions, one program per call 1.38 s
and 1.55 s; 4, 8, 16 and 32 fell between (runs vary by about 15 %). Each case's optimum does
not depend on it beyond the solver's tolerance."""

HandKind = Literal["patches", "one_pad", "two_pads", "rigid", "none"]


@dataclass(frozen=True)
class Hand:
    """How the hand holds the tool (thesis §4.1 and issue 20).

    ``patches``: two circular patch contacts of radius ``radius_m`` at ``y = +-width_m / 2``,
    each with variables ``(n, t_x, t_z, m_x, m_y, m_z)``: its normal force (pressing into the
    handle), tangential friction, in-plane moments and torsion about its normal, in the contact
    axes about the patch centre. Friction and torsion in the elliptic soft-finger cone
    ``||(t_x, t_z, m_y / k)|| <= mu n`` (``k = 0.6 r``), the centre of pressure inside the patch
    ``||(m_x, m_z)|| <= r n``, and the squeeze of the grip ``n_1 + n_2 = 2 N`` (the fingers
    coupled, each pressing with ``N``). How the torsion or a tangential force is split between
    the pads is free.

    ``one_pad`` / ``two_pads``: the hand's wrench itself, in the ellipsoid of thesis eq. 4.1,
    ``||(f_x, f_z, m_y / k)|| <= mu N'`` with ``N' = N`` or ``2 N``; ``f_y, m_x, m_z`` free.
    ``rigid``: any wrench (the torques alone judge it: C2). ``none``: no hand (whether the
    part's reaction holds the load by itself).
    """

    kind: HandKind
    grip_n: float = 0.0
    mu: float = 0.0
    radius_m: float = 0.0
    width_m: float = 0.0

    @property
    def n_vars(self) -> int:
        return {"patches": 12, "none": 0}.get(self.kind, 6)

    def wrench_map(self) -> Array:
        """``H`` (6, n_vars): the hand's wrench on the tool from its variables."""
        if self.kind == "none":
            return np.zeros((6, 0))
        if self.kind != "patches":
            return np.eye(6)
        h = 0.5 * self.width_m
        H = np.zeros((6, 12))
        for j, side in enumerate((1.0, -1.0)):  # the pad at y = +h pushes toward -y
            o = 6 * j
            H[1, o] = -side  # n
            H[0, o + 1] = 1.0  # t_x
            H[2, o + 2] = 1.0  # t_z
            H[3, o + 3] = 1.0  # m_x
            H[4, o + 4] = 1.0  # m_y
            H[5, o + 5] = 1.0  # m_z
            H[3, o + 2] += side * h  # (0, side h, 0) x (t_x, ., t_z) = (side h t_z, 0, -side h t_x)
            H[5, o + 1] -= side * h
        return H

    def cost_weights(self) -> Array:
        """The diagonal of the pad-loading cost of ``"least"`` (n_vars,) (module docstring)."""
        mu2, k, r2 = self.mu ** 2, self.torsion_k(), self.radius_m ** 2
        if self.kind == "patches":
            one = [0.0, 1.0 / mu2, 1.0 / mu2, 1.0 / r2, 1.0 / (mu2 * k * k), 1.0 / r2]
            return np.array(one * 2)
        if self.kind == "rigid":
            return np.ones(6)
        if self.kind == "none":
            return np.zeros(0)
        return np.array([1.0 / mu2, 1.0, 1.0 / mu2, 1.0 / r2, 1.0 / (mu2 * k * k), 1.0 / r2])

    def torsion_k(self) -> float:
        return TORSION_PER_RADIUS * self.radius_m


def contact_basis(normal: object) -> Array:
    """The columns ``(n, t1, t2)`` (3, 3) of a friction contact's variables: its unit normal
    and two tangents (right-handed), in the axes ``normal`` (3,) is given in."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    t1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    t1 /= np.linalg.norm(t1)
    return np.stack([n, t1, np.cross(n, t1)], axis=1)


@dataclass(frozen=True)
class Block:
    """A block of reaction columns: ``free`` (a bilateral set, ``size`` columns) or
    ``friction`` (one point contact: 3 columns, normal then two tangents, cone ``mu``)."""

    kind: Literal["free", "friction"]
    size: int
    mu: float = 0.0


@dataclass(frozen=True)
class Torque:
    """The arm: ``A`` (K, n, 6) maps the hand's wrench (contact axes) to joint torques,
    ``tau0`` (K, n) the torques without it, ``lim`` (n,) the limits (N·m)."""

    A: Array
    tau0: Array
    lim: Array


@dataclass(frozen=True)
class Solution:
    """Per case: ``value`` (K,) the optimum (``s*`` for ``"scale"``, the least worst-joint
    torque ratio for ``"ratio"``); ``hand`` (K, n_vars) the hand's variables, ``reactions``
    (K, nr), ``scale`` (K,) the load scale of the distribution (NaN rows where infeasible)."""

    value: Array
    hand: Array
    reactions: Array
    scale: Array


def solve(question: Literal["scale", "ratio", "least"], hand: Hand, fixed: Array, work: Array,
          reactions: Array | None = None, blocks: tuple[Block, ...] = (),
          torque: Torque | None = None) -> Solution:
    """Solve the K cases of the force problem (module docstring) for ``question``."""
    fixed = np.atleast_2d(np.asarray(fixed, dtype=float))
    K = fixed.shape[0]
    work = np.broadcast_to(np.asarray(work, dtype=float), (K, 6))
    R = np.zeros((K, 6, 0)) if reactions is None else np.broadcast_to(
        np.asarray(reactions, dtype=float), (K, 6, sum(b.size for b in blocks)))
    if question == "ratio" and torque is None:
        raise ValueError("question 'ratio' needs the torques")
    if question not in ("scale", "ratio", "least"):
        raise ValueError(f"question: expected scale, ratio or least, got {question!r}")
    if K > CHUNK:
        parts = [solve(question, hand, fixed[i:i + CHUNK], work[i:i + CHUNK],
                       R[i:i + CHUNK], blocks, None if torque is None else Torque(
                           torque.A[i:i + CHUNK], torque.tau0[i:i + CHUNK], torque.lim))
                 for i in range(0, K, CHUNK)]
        return Solution(*(np.concatenate([getattr(p, f) for p in parts])
                          for f in ("value", "hand", "reactions", "scale")))
    built = _build(question, hand, fixed, work, R, blocks, torque)
    x, ok = _run(*built, K)

    if not ok.all():  # solve the cases that failed one by one
        for k in np.flatnonzero(~ok):
            sub = _build(question, hand, fixed[k:k + 1], work[k:k + 1], R[k:k + 1], blocks,
                         None if torque is None else Torque(
                             torque.A[k:k + 1], torque.tau0[k:k + 1], torque.lim))
            xk, okk = _run(*sub, 1)
            if okk[0]:
                x[k], ok[k] = xk[0], True
    nh, nr = hand.n_vars, R.shape[2]
    x[~ok] = np.nan
    scale = x[:, 0]
    if question == "scale":
        value = np.where(ok, np.clip(scale, 0.0, S_MAX), 0.0)
    elif question == "ratio":
        value = np.where(ok, x[:, 1 + nh + nr], np.inf)
    else:
        h = x[:, 1:1 + nh]
        value = np.where(ok, (h * h) @ hand.cost_weights(), np.inf)
    return Solution(value, x[:, 1:1 + nh], x[:, 1 + nh:1 + nh + nr], scale)


def _build(question: str, hand: Hand, fixed: Array, work: Array, R: Array,
           blocks: tuple[Block, ...], torque: Torque | None
           ) -> tuple[sp.csc_matrix, Array, Array, list[object], int, Array]:
    """The stacked program: ``A`` (K m, K nv), ``b``, the objective ``q`` and the cones of one
    case (repeated K times), the variables per case ``nv`` and the quadratic cost of one case
    ``P`` (nv, nv)."""
    K = fixed.shape[0]
    nh, nr = hand.n_vars, R.shape[2]
    ratio = question == "ratio"
    fixed_scale = question in ("ratio", "least")
    H = hand.wrench_map()
    scale = question == "scale"
    nv = 1 + (nh + nr) * (2 if scale else 1) + (1 if ratio else 0)
    iS, iT = 0, 1 + nh + nr
    rows: list[Array] = []  # each (K, r, nv)
    rhs: list[Array] = []  # each (K, r)
    cones: list[object] = []

    def add(a: Array, b: Array, cone: object) -> None:
        rows.append(a)
        rhs.append(b)
        cones.append(cone)

    s_rows = np.zeros((K, 2, nv))  # 0 <= s <= S_MAX
    s_rows[:, 0, iS], s_rows[:, 1, iS] = -1.0, 1.0
    add(s_rows, np.tile([0.0, S_MAX], (K, 1)), clarabel.NonnegativeConeT(2))
    if fixed_scale:  # s = 1
        one = np.zeros((K, 1, nv))
        one[:, 0, iS] = 1.0
        add(one, np.ones((K, 1)), clarabel.ZeroConeT(1))
    # the distribution at the scale s, and for "scale" a second one at s = 0: the program is
    # convex, so both feasible means every scale between is (s* is the first crossing)
    for o, scaled in ((1, True), (1 + nh + nr, False)) if scale else ((1, True),):
        iH, iR = slice(o, o + nh), slice(o + nh, o + nh + nr)
        eq = np.zeros((K, 6, nv))
        if scaled:
            eq[:, :, iS] = work
        eq[:, :, iH] = H
        eq[:, :, iR] = R
        eqs, b_eq = [eq], [-fixed]
        if hand.kind == "patches":
            sq = np.zeros((K, 1, nv))
            sq[:, 0, o] = sq[:, 0, o + 6] = 1.0
            eqs.append(sq)
            b_eq.append(np.full((K, 1), 2.0 * hand.grip_n))
        add(np.concatenate(eqs, axis=1), np.concatenate(b_eq, axis=1),
            clarabel.ZeroConeT(sum(e.shape[1] for e in eqs)))
        nn: list[Array] = []
        b_nn: list[Array] = []
        if torque is not None:
            AH = np.einsum("kij,jl->kil", np.asarray(torque.A, dtype=float), H)  # (K, n, nh)
            tau0 = np.asarray(torque.tau0, dtype=float)
            lim = np.asarray(torque.lim, dtype=float)
            n = AH.shape[1]
            up = np.zeros((K, n, nv))
            down = np.zeros((K, n, nv))
            up[:, :, iH], down[:, :, iH] = AH, -AH
            if ratio:  # t lim -+ (tau0 + A H h) >= 0
                up[:, :, iT] = down[:, :, iT] = -lim
                b_nn += [-tau0, tau0]
            else:  # lim -+ (tau0 + A H h) >= 0
                b_nn += [lim - tau0, lim + tau0]
            nn += [up, down]
        col = o + nh
        for blk in blocks:  # a contact's normal force is a push (mu = 0 leaves it free)
            if blk.kind == "friction":
                push = np.zeros((K, 1, nv))
                push[:, 0, col] = -1.0
                nn.append(push)
                b_nn.append(np.zeros((K, 1)))
            col += blk.size
        if nn:
            add(np.concatenate(nn, axis=1), np.concatenate(b_nn, axis=1),
                clarabel.NonnegativeConeT(sum(a.shape[1] for a in nn)))

        def soc(entries: list[tuple[int, float]], const: float = 0.0) -> None:
            """One cone row group: slack_i = b_i - A_i x, with slack_0 = const + its entry
            and slack_i (i > 0) one variable times a factor."""
            a = np.zeros((K, len(entries), nv))
            b = np.zeros((K, len(entries)))
            b[:, 0] = const
            for r, (j, c) in enumerate(entries):
                if j >= 0:
                    a[:, r, j] = -c
            add(a, b, clarabel.SecondOrderConeT(len(entries)))

        mu, k = hand.mu, hand.torsion_k()
        if hand.kind == "patches":
            for p in (o, o + 6):  # (n, t_x, t_z, m_x, m_y, m_z) at p
                soc([(p, mu), (p + 1, 1.0), (p + 2, 1.0), (p + 4, 1.0 / k)])
                soc([(p, hand.radius_m), (p + 3, 1.0), (p + 5, 1.0)])
        elif hand.kind in ("one_pad", "two_pads"):
            n_eff = hand.grip_n * (2.0 if hand.kind == "two_pads" else 1.0)
            soc([(-1, 0.0), (o, 1.0), (o + 2, 1.0), (o + 4, 1.0 / k)], const=mu * n_eff)
        col = o + nh
        for blk in blocks:
            if blk.kind == "friction":
                soc([(col, blk.mu), (col + 1, 1.0), (col + 2, 1.0)])
            col += blk.size
    iH = slice(1, 1 + nh)

    A = np.concatenate(rows, axis=1)  # (K, m, nv)
    b = np.concatenate(rhs, axis=1)  # (K, m)
    q = np.zeros(nv)
    P = np.zeros((nv, nv))
    if ratio:
        q[iT] = 1.0
    elif question == "least":
        P[iH, iH] = 2.0 * np.diag(hand.cost_weights())  # Clarabel minimises x'Px / 2 + q'x
    else:
        q[iS] = -1.0
    return _block_diagonal(A), b.ravel(), q, cones, nv, P


def _block_diagonal(A: Array) -> sp.csc_matrix:
    """The (K m, K nv) block-diagonal matrix of the K blocks ``A`` (K, m, nv)."""
    K, m, nv = A.shape
    kk, ii, jj = np.nonzero(A)
    return sp.csc_matrix((A[kk, ii, jj], (kk * m + ii, kk * nv + jj)), shape=(K * m, K * nv))


_SETTINGS = None


def _settings() -> object:
    global _SETTINGS
    if _SETTINGS is None:
        s = clarabel.DefaultSettings()
        s.verbose = False
        s.presolve_enable = False  # keep the K blocks' rows where they are
        _SETTINGS = s
    return _SETTINGS


_SOLVED = {"Solved", "AlmostSolved"}


def _run(A: sp.csc_matrix, b: Array, q: Array, cones: list[object], nv: int, P1: Array,
         K: int) -> tuple[Array, NDArray[np.bool_]]:
    """Solve the stacked program; ``x`` (K, nv) and whether it was solved (all or none)."""
    P = sp.triu(sp.kron(sp.identity(K), sp.csc_matrix(P1)), format="csc") if P1.any() \
        else sp.csc_matrix((K * nv, K * nv))
    solver = clarabel.DefaultSolver(P, np.tile(q, K), A, b, cones * K, _settings())
    sol = solver.solve()
    ok = str(sol.status).split(".")[-1] in _SOLVED
    x = np.asarray(sol.x, dtype=float).reshape(K, nv) if ok else np.full((K, nv), np.nan)
    return x, np.full(K, ok)
