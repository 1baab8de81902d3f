"""TSR chains (Berenson, Srinivasa, Kuffner, IJRR 2011) and named unions of chains, on numpy
arrays. Single TSRs and the pose helpers are in :mod:`tooluse.geometry.tsr`.

Conventions (see :mod:`tooluse.geometry.se3`): ``T_a_b`` is the 4x4 pose of frame b in frame a;
roll-pitch-yaw are fixed-axis X-Y-Z angles, ``R = Rz(yaw) Ry(pitch) Rx(roll)``; lengths in
metres, angles in radians.

A single TSR (:class:`~tooluse.geometry.tsr.Tsr`) has the poses
``T_ref_e = T0_w @ B(d) @ Tw_e`` for every displacement ``d = [x, y, z, roll, pitch, yaw]``
inside its (6, 2) bounds ``Bw``. In a chain ``[tsr_1, ..., tsr_k]`` each TSR's e frame is the
next TSR's reference frame: ``T_ref_e = prod_i (T0_w_i @ B(d_i) @ Tw_e_i)``.

Chains of more than one TSR have no closed form: :meth:`TsrChain.distance` minimises the
residual of the last link over all displacements with a projected (box-bounded)
Levenberg-Marquardt on a 6-vector residual (translation in m, rotation vector in rad), from
several deterministic starts, then re-projects the last link in closed form for the best
prefix (pure numpy: scipy is not a declared dependency of the project). The residual is
measured in the last TSR's w frame exactly as for a single TSR (the distance of
:mod:`tooluse.geometry.tsr`), so a chain of length 1 reduces to the closed form, which it uses.

A :class:`TsrUnion` is a named union of chains (e.g. a grasp set): it samples a member by
weight, and its distance to a pose is the minimum over its members.

Why one module over 400 lines: a chain's sampling, membership, distance and projection share
its parametrisation and the bounded Levenberg-Marquardt solver; split, each half would import
the other's internals.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.geometry.se3 import invert, rotation_log
from tooluse.geometry.tsr import (
    Array,
    Tsr,
    Weights,
    _as_pose,
    _check_weights,
    _combine,
    displacement_pose,
    pose_residual,
)

__all__ = [
    "TsrChain",
    "TsrUnion",
]


# --------------------------------------------------------------------------------------------
# projected Levenberg-Marquardt
# --------------------------------------------------------------------------------------------


def _projected_lm(
    fun: Callable[[Array], Array], x0: Array, lo: Array, hi: Array, max_iter: int
) -> Array:
    """Minimise ``||fun(x)||^2`` for ``lo <= x <= hi`` (all (n,)) by Levenberg-Marquardt with
    forward-difference Jacobians; steps are clipped into the box and variables held at a bound
    by the gradient are frozen for the step. Returns the best ``x`` found."""
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    r = fun(x)
    cost = float(r @ r)
    lam = 1e-3
    n = x.size
    for _ in range(max_iter):
        if cost < 1e-26:
            break
        J = np.empty((r.size, n))
        for j in range(n):
            h = 1e-7 * max(1.0, abs(x[j]))
            xj = x.copy()
            # step inward so the probe stays inside the box
            xj[j] = x[j] + h if x[j] + h <= hi[j] else x[j] - h
            J[:, j] = (fun(xj) - r) / (xj[j] - x[j])
        g = J.T @ r
        free = ~(((x <= lo) & (g > 0.0)) | ((x >= hi) & (g < 0.0)))
        if not free.any():
            break
        H = J[:, free].T @ J[:, free]
        improved = False
        while lam < 1e12:
            A = H + lam * (np.diag(np.diag(H)) + 1e-12 * np.eye(H.shape[0]))
            try:
                step = np.linalg.solve(A, -g[free])
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            x_new = x.copy()
            x_new[free] = x[free] + step
            x_new = np.clip(x_new, lo, hi)
            r_new = fun(x_new)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                small = float(np.max(np.abs(x_new - x))) < 1e-15 or cost - cost_new < 1e-30
                x, r, cost = x_new, r_new, cost_new
                lam = max(lam / 5.0, 1e-12)
                improved = not small
                break
            lam *= 4.0
        if not improved:
            break
    return x


# --------------------------------------------------------------------------------------------
# chains
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class TsrChain:
    """A chain of TSRs: ``T_ref_e = prod_i (T0_w_i @ B(d_i) @ Tw_e_i)``, each TSR's e frame the
    next one's reference frame.

    Attributes:
        links: the TSRs, first (nearest the reference frame) to last; at least one.
        n_starts: starts of the multi-start optimisation used by :meth:`distance` for chains of
            two or more TSRs (one is the middle of the bounds, the rest random with a fixed
            seed, so results are deterministic).
        max_iter: iteration budget of each optimisation run.
    """

    links: tuple[Tsr, ...]
    n_starts: int = 8
    max_iter: int = 60

    def __post_init__(self) -> None:
        links = (self.links,) if isinstance(self.links, Tsr) else tuple(self.links)
        if not links:
            raise ValueError("TsrChain: expected at least one Tsr")
        for i, link in enumerate(links):
            if not isinstance(link, Tsr):
                raise ValueError(f"TsrChain link {i}: expected a Tsr, got {type(link).__name__}")
        if self.n_starts < 1 or self.max_iter < 1:
            raise ValueError("TsrChain: n_starts and max_iter must be >= 1")
        object.__setattr__(self, "links", links)

    @classmethod
    def of(cls, *links: Tsr) -> TsrChain:
        """``TsrChain((links...))``."""
        return cls(tuple(links))

    def __len__(self) -> int:
        return len(self.links)

    @property
    def lower(self) -> Array:
        """(k, 6) lower bounds of every link."""
        return np.array([t.lower for t in self.links])

    @property
    def upper(self) -> Array:
        """(k, 6) upper bounds of every link."""
        return np.array([t.upper for t in self.links])

    def volume(self) -> float:
        """Product of every link's non-zero bound ranges (1.0 if all are zero)."""
        return float(np.prod([t.volume() for t in self.links]))

    # -- sampling and composition ------------------------------------------------------------

    def sample_displacements(self, rng: np.random.Generator, n: int | None = None) -> Array:
        """Displacements uniform inside each link's ``Bw``: (k, 6), or (n, k, 6)."""
        k = len(self.links)
        size = (k, 6) if n is None else (int(n), k, 6)
        return rng.uniform(self.lower, self.upper, size=size)

    def pose(self, d: ArrayLike) -> Array:
        """The chain's pose for displacements ``d``: (k, 6) -> (4, 4), (n, k, 6) -> (n, 4, 4);
        for a chain of one TSR, (6,) is accepted too. ``d`` is not checked against the bounds."""
        d = np.asarray(d, dtype=float)
        k = len(self.links)
        if d.shape == (6,) and k == 1:
            d = d[None]
        if d.shape[-2:] != (k, 6) or d.ndim > 3:
            raise ValueError(
                f"TsrChain.pose: expected d of shape ({k}, 6) or (n, {k}, 6), got {d.shape}"
            )
        B = displacement_pose(d)
        T = np.broadcast_to(np.eye(4), (*d.shape[:-2], 4, 4))
        for i, link in enumerate(self.links):
            T = T @ link.T0_w @ B[..., i, :, :] @ link.Tw_e
        return np.array(T)

    def sample(self, rng: np.random.Generator, n: int | None = None) -> Array:
        """Poses ``T_ref_e`` with every link's ``d`` uniform in its bounds: (4, 4) or
        (n, 4, 4)."""
        return self.pose(self.sample_displacements(rng, n))

    # -- distance ----------------------------------------------------------------------------

    def _prefix(self, d: Array) -> Array:
        """Pose (4, 4) of the last link's reference frame for displacements (k, 6)."""
        T = np.eye(4)
        for link, di in zip(self.links[:-1], d[:-1], strict=True):
            T = T @ link.T0_w @ displacement_pose(di) @ link.Tw_e
        return T

    def _solve(self, T_ref_e: ArrayLike, weights: Weights) -> tuple[Array, float, float]:
        """``(d (k, 6), pos, rot)``: the best displacements found and their residuals (in the
        last link's w frame)."""
        T = _as_pose(T_ref_e, "T_ref_e")
        last = self.links[-1]
        if len(self.links) == 1:
            c, pos, rot = last._closest(T, weights)
            return c[None], pos, rot

        lo, hi = self.lower, self.upper
        free = (hi - lo) > 0.0
        prefix_free = free.copy()
        prefix_free[-1] = False

        def finish(d: Array) -> tuple[Array, float, float]:
            c, pos, rot = last._closest(invert(self._prefix(d)) @ T, weights)
            d = d.copy()
            d[-1] = c
            return d, pos, rot

        if not prefix_free.any():  # the prefix is fixed: closed form for the last link
            return finish(lo.copy())

        target = T @ invert(last.Tw_e)  # where the last w frame must be
        wp, wr = weights
        # scale so that the zero-weight case still has a well-posed problem
        wp_s, wr_s = max(wp, 1e-9), max(wr, 1e-9)

        def full(x: Array) -> Array:
            d = lo.copy()
            d[free] = x
            return d

        def residual(x: Array) -> Array:
            d = full(x)
            M = self._prefix(d) @ last.T0_w @ displacement_pose(d[-1])
            r = np.empty(6)
            r[:3] = wp_s * (M[:3, 3] - target[:3, 3])
            r[3:] = wr_s * rotation_log(M[:3, :3].T @ target[:3, :3])
            return r

        x_lo, x_hi = lo[free], hi[free]
        rng = np.random.default_rng(0)
        starts = [0.5 * (x_lo + x_hi)]
        starts += [rng.uniform(x_lo, x_hi) for _ in range(self.n_starts - 1)]

        best: tuple[Array, float, float] | None = None
        best_score = math.inf
        for x0 in starts:
            x = _projected_lm(residual, x0, x_lo, x_hi, self.max_iter)
            d_opt = full(x)
            M = self._prefix(d_opt) @ last.T0_w @ displacement_pose(d_opt[-1])
            pos, rot = pose_residual(M, target)
            for cand in ((d_opt, pos, rot), finish(d_opt)):
                score = _combine(cand[1], cand[2], weights)
                if score < best_score:
                    best, best_score = cand, score
            if best is not None and max(best[1], best[2]) < 1e-10:
                break
        assert best is not None
        return best

    def closest(
        self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)
    ) -> tuple[Array, float]:
        """``(d, distance)``: displacements (k, 6) inside the bounds whose chain pose is nearest
        ``T_ref_e`` (4, 4), and the distance to it. Exact closed form for one TSR; for longer
        chains a multi-start local optimisation, so the value is an upper bound on the true
        minimum (always achieved by the returned member)."""
        w = _check_weights(weights)
        d, pos, rot = self._solve(T_ref_e, w)
        return d, _combine(pos, rot, w)

    def distance(self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)) -> float:
        """Distance (>= 0) of a pose (4, 4) to the chain: the single-TSR distance of the last
        link (:mod:`tooluse.geometry.tsr` module doc), minimised over all links' displacements."""
        return self.closest(T_ref_e, weights)[1]

    def project(self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)) -> Array:
        """The member pose (4, 4) found by :meth:`closest`."""
        return self.pose(self.closest(T_ref_e, weights)[0])

    def contains(self, T_ref_e: ArrayLike, tol_pos: float = 1e-6, tol_rot: float = 1e-6) -> bool:
        """Membership within ``tol_pos`` (m) and ``tol_rot`` (rad). Exact for one TSR (see
        :meth:`Tsr.contains`); for longer chains, the residuals of :meth:`closest` (weights
        scaled as ``1/tol``) must both lie within the tolerances."""
        if len(self.links) == 1:
            return self.links[0].contains(T_ref_e, tol_pos, tol_rot)
        w = (1.0 / max(tol_pos, 1e-300), 1.0 / max(tol_rot, 1e-300))
        _, pos, rot = self._solve(T_ref_e, w)
        return pos <= tol_pos and rot <= tol_rot


# --------------------------------------------------------------------------------------------
# unions
# --------------------------------------------------------------------------------------------


class TsrUnion:
    """A named union of TSR chains, e.g. a grasp set "grasps along each face".

    Args:
        members: the chains (a bare :class:`Tsr` is wrapped in a one-link chain).
        names: one name per member (default ``"0"``, ``"1"``, ...); must be unique.
        weights: sampling weights: ``None`` or ``"equal"`` for equal weights, ``"volume"`` for
            each chain's :meth:`TsrChain.volume` (product of the non-zero bound ranges, metres
            and radians multiplied as numbers; a member with only zero-width bounds counts 1),
            or one number >= 0 per member (not all zero).
    """

    def __init__(
        self,
        members: Sequence[TsrChain | Tsr],
        names: Sequence[str] | None = None,
        weights: Literal["equal", "volume"] | Sequence[float] | None = None,
    ) -> None:
        chains = tuple(m if isinstance(m, TsrChain) else TsrChain((m,)) for m in members)
        if not chains:
            raise ValueError("TsrUnion: expected at least one member")
        if names is None:
            names = [str(i) for i in range(len(chains))]
        names = tuple(str(n) for n in names)
        if len(names) != len(chains):
            raise ValueError(f"TsrUnion: {len(chains)} members but {len(names)} names")
        if len(set(names)) != len(names):
            raise ValueError(f"TsrUnion: names must be unique, got {list(names)}")
        if weights is None or (isinstance(weights, str) and weights == "equal"):
            w = np.ones(len(chains))
        elif isinstance(weights, str) and weights == "volume":
            w = np.array([c.volume() for c in chains])
        elif isinstance(weights, str):
            raise ValueError(
                f"TsrUnion weights: expected 'equal', 'volume' or numbers, got {weights!r}"
            )
        else:
            w = np.asarray(weights, dtype=float)
            if w.shape != (len(chains),):
                raise ValueError(
                    f"TsrUnion weights: expected {len(chains)} numbers, got shape {w.shape}"
                )
        if not np.all(np.isfinite(w)) or np.any(w < 0.0) or float(w.sum()) <= 0.0:
            raise ValueError(f"TsrUnion weights: expected numbers >= 0, not all 0, got {w}")
        self._chains = chains
        self._names = names
        self._p = w / w.sum()
        self._p.setflags(write=False)

    @property
    def chains(self) -> tuple[TsrChain, ...]:
        """The member chains."""
        return self._chains

    @property
    def names(self) -> tuple[str, ...]:
        """The member names."""
        return self._names

    @property
    def probabilities(self) -> Array:
        """(m,) probability of drawing each member (normalised weights)."""
        return self._p

    def __len__(self) -> int:
        return len(self._chains)

    def index(self, name: str) -> int:
        """Index of the member called ``name`` (``KeyError`` if none)."""
        try:
            return self._names.index(name)
        except ValueError:
            raise KeyError(f"TsrUnion: no member {name!r}; members: {list(self._names)}") from None

    def sample(self, rng: np.random.Generator) -> tuple[int, Array]:
        """``(index, pose (4, 4))``: a member drawn by weight, then a pose uniform in it."""
        i = int(rng.choice(len(self._chains), p=self._p))
        return i, self._chains[i].sample(rng)

    def sample_many(self, rng: np.random.Generator, n: int) -> tuple[NDArray[np.int64], Array]:
        """``(indices (n,), poses (n, 4, 4))``, each drawn as in :meth:`sample`."""
        idx = rng.choice(len(self._chains), size=int(n), p=self._p).astype(np.int64)
        poses = np.empty((int(n), 4, 4))
        for i, chain in enumerate(self._chains):
            sel = np.flatnonzero(idx == i)
            if sel.size:
                poses[sel] = chain.sample(rng, sel.size)
        return idx, poses

    def closest(
        self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)
    ) -> tuple[int, float]:
        """``(index, distance)`` of the member nearest ``T_ref_e`` (4, 4)."""
        dists = [c.distance(T_ref_e, weights) for c in self._chains]
        i = int(np.argmin(dists))
        return i, float(dists[i])

    def distance(self, T_ref_e: ArrayLike, weights: Sequence[float] = (1.0, 1.0)) -> float:
        """Minimum over members of :meth:`TsrChain.distance`."""
        return self.closest(T_ref_e, weights)[1]

    def contains(self, T_ref_e: ArrayLike, tol_pos: float = 1e-6, tol_rot: float = 1e-6) -> bool:
        """Whether any member contains the pose (see :meth:`TsrChain.contains`)."""
        return any(c.contains(T_ref_e, tol_pos, tol_rot) for c in self._chains)
