"""The sphere model's inner loop, compiled (numba), and the plain numpy form it is tested against.

For each configuration and each term of a clearance class (a covered body against a convex
object's halfspaces, or two covered bodies), the lower bound is the least, over the body's
spheres, of ``max_j (n_j . c - h_j) - r`` (against halfspaces) or of ``|c_s - c_t| - r_s -
r_t`` (two bodies). The compiled kernel finds the same least value with pruning that cannot
change it: a body's bounding sphere, then its clusters' spheres (each containing its members'
spheres, :func:`~tooluse.geometry.spheres.cluster`), are tested first and a cluster is opened
only when its bound is below the class's least value so far; once a class's value is not
positive the search for it stops (a bound that is not positive says nothing, see
:mod:`tooluse.world.bound`). numpy's vectorised form of the same loops costs 1-2 ms per
configuration on the Panda (hundreds of spheres, every pair of near links); compiled, a few
microseconds. :func:`reference` computes every distance with no pruning; a test holds the
kernel to it.

Array layout (all float64 / int64, local to each body's frame): ``sph_c`` (S, 3), ``sph_r``
(S,); clusters ``cl_c`` (K, 3), ``cl_r`` (K,), members ``cl_start`` (K + 1,) into ``cl_members``;
bodies ``body_frame`` (B,) (index into the per-configuration frames), ``body_c`` (B, 3),
``body_r`` (B,), clusters ``body_start`` (B + 1,) (clusters are numbered body by body);
objects ``planes`` (O, P, 4) rows ``[n, h]``, in groups (a fixture; the resting tool's
parts) with ``group_planes`` (G, P, 4) enclosing each group and ``group_start`` (G + 1,) into
the objects; terms ``static`` (Ts, 3) rows (class, body, group) and ``pairs`` (Tp, 3) rows
(class, body a, body b).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from tooluse.geometry.spheres import plane_distance, sphere_distance

__all__ = ["bound_kernel", "reference"]

Array = NDArray[np.float64]


@njit(cache=True)
def _place(F: Array, p: Array, out: Array) -> None:  # pragma: no cover - compiled
    for i in range(3):
        out[i] = F[i, 0] * p[0] + F[i, 1] * p[1] + F[i, 2] * p[2] + F[i, 3]


@njit(cache=True)
def _to_planes(x: Array, planes: Array) -> float:  # pragma: no cover - compiled
    best = -np.inf
    for j in range(planes.shape[0]):
        v = planes[j, 0] * x[0] + planes[j, 1] * x[1] + planes[j, 2] * x[2] - planes[j, 3]
        if v > best:
            best = v
    return best


@njit(cache=True)
def _dist(a: Array, b: Array) -> float:  # pragma: no cover - compiled
    return np.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


@njit(cache=True)
def _argmin(x: Array, n: int) -> int:  # pragma: no cover - compiled
    j = 0
    for i in range(1, n):
        if x[i] < x[j]:
            j = i
    return j


@njit(cache=True)
def _open(k: int, F: Array, placed: NDArray[np.bool_], cl_start: NDArray[np.int64],
          cl_members: NDArray[np.int64], body_frame: NDArray[np.int64],
          sph_body: NDArray[np.int64], sph_c: Array, ws: Array) -> None:  # pragma: no cover
    """Place cluster ``k``'s spheres in the world (``ws``) once per configuration."""
    if not placed[k]:
        for m in range(cl_start[k], cl_start[k + 1]):
            s = cl_members[m]
            _place(F[body_frame[sph_body[s]]], sph_c[s], ws[s])
        placed[k] = True


@njit(cache=True)
def bound_kernel(frames: Array, sph_c: Array, sph_r: Array, cl_c: Array, cl_r: Array,
                 cl_start: NDArray[np.int64], cl_members: NDArray[np.int64],
                 body_frame: NDArray[np.int64], body_c: Array, body_r: Array,
                 body_start: NDArray[np.int64], group_planes: Array,
                 group_start: NDArray[np.int64], planes: Array, static: NDArray[np.int64],
                 pairs: NDArray[np.int64], sph_body: NDArray[np.int64],
                 out: Array) -> None:  # pragma: no cover - compiled; tests compare it
    """``out`` (N, C), filled with the cap by the caller, lowered to each class's bound at
    each configuration; ``frames`` (N, F, 4, 4) the world poses of the bodies' frames.
    Static terms name an object *group* (``group_planes`` (G, P, 4) enclose all of its
    objects, ``group_start`` (G + 1,) into ``planes``); clusters are opened nearest first."""
    N = frames.shape[0]
    S, K, B = sph_c.shape[0], cl_c.shape[0], body_c.shape[0]
    ws = np.empty((S, 3))
    wk = np.empty((K, 3))
    wb = np.empty((B, 3))
    placed = np.zeros(K, dtype=np.bool_)  # a cluster's spheres placed at this configuration
    width = 1
    for b in range(B):
        width = max(width, body_start[b + 1] - body_start[b])
    near = np.empty(width * width)
    for t in range(N):
        F = frames[t]
        for b in range(B):
            _place(F[body_frame[b]], body_c[b], wb[b])
            for k in range(body_start[b], body_start[b + 1]):
                _place(F[body_frame[b]], cl_c[k], wk[k])
        placed[:] = False
        for i in range(static.shape[0]):
            c, b, g = static[i, 0], static[i, 1], static[i, 2]
            best = out[t, c]
            if best <= 0.0 or _to_planes(wb[b], group_planes[g]) - body_r[b] >= best:
                continue
            k0, nk = body_start[b], body_start[b + 1] - body_start[b]
            for o in range(group_start[g], group_start[g + 1]):
                if best <= 0.0 or _to_planes(wb[b], planes[o]) - body_r[b] >= best:
                    continue
                for j in range(nk):
                    near[j] = _to_planes(wk[k0 + j], planes[o]) - cl_r[k0 + j]
                while True:
                    j = _argmin(near, nk)
                    if near[j] >= best:
                        break
                    near[j] = np.inf
                    k = k0 + j
                    _open(k, F, placed, cl_start, cl_members, body_frame, sph_body, sph_c, ws)
                    for m in range(cl_start[k], cl_start[k + 1]):
                        s = cl_members[m]
                        v = _to_planes(ws[s], planes[o]) - sph_r[s]
                        if v < best:
                            best = v
                    if best <= 0.0:
                        break
            out[t, c] = best
        for i in range(pairs.shape[0]):
            c, a, b = pairs[i, 0], pairs[i, 1], pairs[i, 2]
            best = out[t, c]
            if best <= 0.0 or _dist(wb[a], wb[b]) - body_r[a] - body_r[b] >= best:
                continue
            a0, na = body_start[a], body_start[a + 1] - body_start[a]
            b0, nb = body_start[b], body_start[b + 1] - body_start[b]
            for ja in range(na):
                for jb in range(nb):
                    near[ja * nb + jb] = _dist(wk[a0 + ja], wk[b0 + jb]) - cl_r[a0 + ja] \
                        - cl_r[b0 + jb]
            while True:
                j = _argmin(near, na * nb)
                if near[j] >= best:
                    break
                near[j] = np.inf
                ka, kb = a0 + j // nb, b0 + j % nb
                for kk in (ka, kb):
                    _open(kk, F, placed, cl_start, cl_members, body_frame, sph_body, sph_c, ws)
                for ma in range(cl_start[ka], cl_start[ka + 1]):
                    sa = cl_members[ma]
                    for mb in range(cl_start[kb], cl_start[kb + 1]):
                        sb = cl_members[mb]
                        v = _dist(ws[sa], ws[sb]) - sph_r[sa] - sph_r[sb]
                        if v < best:
                            best = v
                if best <= 0.0:
                    break
            out[t, c] = best


def reference(frames: Array, sph_c: Array, sph_r: Array, body_frame: NDArray[np.int64],
              sph_body: NDArray[np.int64], group_start: NDArray[np.int64], planes: Array,
              static: NDArray[np.int64], pairs: NDArray[np.int64], out: Array) -> None:
    """The same bounds as :func:`bound_kernel` from every sphere and pair of spheres, no
    pruning, by the geometry layer's statements of them
    (:func:`~tooluse.geometry.spheres.plane_distance`,
    :func:`~tooluse.geometry.spheres.sphere_distance`; slow, for tests): ``out`` (N, C) filled
    with the cap, lowered."""
    T = frames[:, body_frame[sph_body]]  # (N, S, 4, 4)
    placed = np.einsum("nsij,sj->nsi", T[..., :3, :3], sph_c) + T[..., :3, 3]  # (N, S, 3)
    for c, b, g in static:
        s = np.flatnonzero(sph_body == b)
        for o in range(group_start[g], group_start[g + 1]):
            d = plane_distance(placed[:, s], planes[o]) - sph_r[s]
            out[:, c] = np.minimum(out[:, c], d.min(axis=1))
    for c, a, b in pairs:
        sa, sb = np.flatnonzero(sph_body == a), np.flatnonzero(sph_body == b)
        out[:, c] = np.minimum(out[:, c], sphere_distance(placed[:, sa], sph_r[sa],
                                                          placed[:, sb], sph_r[sb]))
