"""Conservative sphere covers and enclosing polytopes of convex sets: lower bounds on distances.

Two shapes stand in for a convex polytope ``P = conv(V)`` (the collision hull of a robot link,
a convex part of a tool, a fixture's hull):

- a **sphere cover** (:func:`cover`): spheres whose union contains every point of ``P``'s
  boundary (in fact every piece of ``P`` that reaches it). ``P`` is cut by planes into convex
  pieces, each piece's vertices computed exactly (the hull's vertices on the kept side and the
  crossings of its edges with the plane), until the sphere of each piece that reaches least
  beyond ``P`` (a small cone program) reaches at most a tolerance beyond it; pieces that do
  not reach ``P``'s boundary are dropped. A
  sphere is convex, so containing a piece's vertices it contains the piece.
- **enclosing planes** (:func:`enclosing_planes`): halfspaces ``n . x <= h`` (``|n| = 1``)
  each containing ``P``: the support planes of the 26 directions of a cube's faces, edges
  and corners (a 26-DOP), and the largest facets of ``P`` itself.

Then for a point ``p`` outside ``P`` the distance to ``P`` is at least ``max_j (n_j . p - h_j)``
(the distance to the farthest-out halfspace, which contains ``P``), and the distance between a
body ``A`` covered by spheres and a convex set ``P`` is at least ``min_s (that bound at c_s) -
r_s``: the closest point of ``A`` to ``P`` lies on ``A``'s boundary, inside some sphere. Two
covered bodies: ``min_{s,t} |c_s - c_t| - r_s - r_t``. Both bounds hold whenever the bodies are
apart; where they penetrate the bound is only negative (a bound below 0 says nothing). Lengths
are in the vertices' unit (m in tooluse). Pure numpy and scipy's Qhull.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

__all__ = ["DIRECTIONS", "bounding_sphere", "cluster", "cover", "enclosing_planes",
           "plane_distance", "sphere_distance", "tight_sphere"]

Array = NDArray[np.float64]

DIRECTIONS: Array = np.array([d for d in itertools.product((-1.0, 0.0, 1.0), repeat=3)
                              if any(d)], dtype=float)
"""The 26 unit directions of a 26-DOP (a cube's 6 faces, 12 edges, 8 corners), (26, 3)."""
DIRECTIONS /= np.linalg.norm(DIRECTIONS, axis=1, keepdims=True)

_ON_BOUNDARY = 1e-9  # m: a piece vertex this close to a facet of P reaches P's boundary


def _hull(V: Array) -> tuple[Array, Array | None, Array | None]:
    """The hull vertices of ``V`` (k, 3), its edges as index pairs into them and its facet
    equations ``[n, d]`` (n . x + d <= 0 inside), or ``V`` with None, None when the points are
    (nearly) flat or too few for Qhull."""
    from scipy.spatial import ConvexHull, QhullError

    if len(V) < 4:
        return V, None, None
    try:
        hull = ConvexHull(V)
    except QhullError:
        return V, None, None
    idx = hull.vertices
    remap = np.full(len(V), -1)
    remap[idx] = np.arange(len(idx))
    s = hull.simplices
    edges = np.unique(np.sort(np.vstack([s[:, [0, 1]], s[:, [1, 2]], s[:, [0, 2]]]), axis=1),
                      axis=0)
    return V[idx], remap[edges], hull.equations


def _clip(V: Array, n: Array, d: float) -> Array:
    """The vertices of ``conv(V) ∩ {x : n . x <= d}``: the hull's vertices on that side and
    the crossings of its edges with the plane (every pair of points when Qhull cannot build
    the hull; a crossing of any segment of ``conv(V)`` lies in the clipped set, so extra
    pairs only add points inside it)."""
    W, edges, _ = _hull(V)
    s = W @ n - d
    keep = W[s <= 0.0]
    if edges is None:
        edges = np.array(list(itertools.combinations(range(len(W)), 2)), dtype=int).reshape(-1, 2)
    i, j = edges[:, 0], edges[:, 1]
    cross = (s[i] < 0.0) & (s[j] > 0.0) | (s[i] > 0.0) & (s[j] < 0.0)
    i, j = i[cross], j[cross]
    t = (s[i] / (s[i] - s[j]))[:, None]
    points = W[i] + t * (W[j] - W[i])
    return np.unique(np.vstack([keep, points]), axis=0)


def _centre(W: Array) -> tuple[Array, float]:
    """A sphere containing the points ``W`` (k, 3): the centre of their box in their
    principal axes and the largest distance to it."""
    mean = W.mean(axis=0)
    _, _, axes = np.linalg.svd(W - mean, full_matrices=False) if len(W) > 1 else \
        (None, None, np.eye(3))
    local = (W - mean) @ axes.T
    c = mean + ((local.min(axis=0) + local.max(axis=0)) / 2.0) @ axes
    return c, float(np.max(np.linalg.norm(W - c, axis=1)))


def tight_sphere(W: Array, planes: Array) -> tuple[Array, float, float]:
    """The sphere containing the points ``W`` (k, 3) that reaches least beyond the halfspaces
    ``planes`` (P, 4, rows ``[n, h]``): the second-order cone program ``min e`` over centre
    ``c`` and radius ``r`` with ``|c - w_i| <= r`` and ``n_j . c + r - h_j <= e``, solved by
    Clarabel. Returns ``(c, r, e)`` with ``r`` recomputed from ``c`` as the largest distance to
    a point (so the sphere contains them whatever the solver's accuracy) and ``e`` the reach
    beyond the planes of that sphere. Falls back to :func:`_centre` when the solver fails."""
    import clarabel
    from scipy import sparse

    k, P = len(W), len(planes)
    # x = [c (3), r, e]; s = b - A x in the cones
    rows = [np.hstack([planes[:, :3], np.ones((P, 1)), -np.ones((P, 1))])]
    b = [planes[:, 3]]
    cones = [clarabel.NonnegativeConeT(P)]
    soc = np.zeros((4, 5))
    soc[0, 3] = -1.0
    soc[1:, :3] = -np.eye(3)
    for w in W:
        rows.append(soc)
        b.append(np.r_[0.0, -w])
        cones.append(clarabel.SecondOrderConeT(4))
    A = sparse.csc_matrix(np.vstack(rows))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(sparse.csc_matrix((5, 5)), np.r_[0, 0, 0, 0, 1.0], A,
                                    np.concatenate(b), cones, settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):  # pragma: no cover - Qhull-flat
        c, r = _centre(W)
    else:
        c = np.asarray(sol.x[:3], dtype=float)
        r = float(np.max(np.linalg.norm(W - c, axis=1))) if k else 0.0
    e = float(np.max(planes[:, :3] @ c - planes[:, 3])) + r
    return c, r, e


def cover(vertices: Array, tolerance: float, pad: float = 1e-6,
          max_depth: int = 12) -> tuple[Array, Array]:
    """A sphere cover of ``conv(vertices)`` (k, 3): ``(centres (S, 3), radii (S,))`` whose
    union contains every piece of the hull that reaches its boundary (see the module
    docstring). Each piece gets the sphere that contains it and reaches least beyond the
    hull's enclosing planes (:func:`tight_sphere`, :func:`enclosing_planes`); a piece whose
    sphere reaches more than ``tolerance`` beyond them is halved across its longest
    principal extent, at most ``max_depth`` times (the cover stays a cover, only looser).
    Then ``pad`` is added to every radius."""
    V, _, eq = _hull(np.asarray(vertices, dtype=float))
    planes = enclosing_planes(V)
    centres: list[Array] = []
    radii: list[float] = []

    def reaches_boundary(W: Array) -> bool:
        if eq is None:
            return True
        return bool(np.any(np.max(W @ eq[:, :3].T + eq[:, 3], axis=1) >= -_ON_BOUNDARY))

    def split(W: Array, depth: int) -> None:
        if not reaches_boundary(W):
            return
        W = _hull(W)[0]
        c, r, beyond = tight_sphere(W, planes)
        if beyond <= tolerance or depth >= max_depth or len(W) < 2:
            centres.append(c)
            radii.append(r + pad)
            return
        mean = W.mean(axis=0)
        _, _, axes = np.linalg.svd(W - mean, full_matrices=False)
        u = axes[0]
        proj = W @ u
        mid = float((proj.min() + proj.max()) / 2.0)
        split(_clip(W, u, mid), depth + 1)
        split(_clip(W, -u, -mid), depth + 1)

    split(V, 0)
    return np.array(centres).reshape(-1, 3), np.array(radii)


def bounding_sphere(centres: Array, radii: Array) -> tuple[Array, float]:
    """A sphere ``(c, R)`` containing the spheres ``(centres (S, 3), radii (S,))``: about the
    centre of their centres' box in its principal axes, ``R = max |c_i - c| + r_i``."""
    c = _centre(centres)[0] if len(centres) > 1 else np.asarray(centres[0], dtype=float)
    return c, float(np.max(np.linalg.norm(centres - c, axis=1) + radii))


def cluster(centres: Array, radii: Array, size: int = 8) -> tuple[Array, Array, Array]:
    """Spheres ``(centres (S, 3), radii (S,))`` grouped into clusters of at most ``size``
    (the centres halved across their longest principal extent): ``(parent centres (C, 3),
    parent radii (C,), members (C, size))``, each parent containing its members' spheres
    (``|c_i - c| + r_i <= R``), ``members`` padded by repeating a cluster's first index (a
    repeated sphere changes no minimum)."""
    groups: list[NDArray[np.int_]] = []

    def halve(idx: NDArray[np.int_]) -> None:
        if len(idx) <= size:
            groups.append(idx)
            return
        X = centres[idx]
        _, _, axes = np.linalg.svd(X - X.mean(axis=0), full_matrices=False)
        proj = X @ axes[0]
        order = idx[np.argsort(proj, kind="stable")]
        half = len(order) // 2
        halve(order[:half])
        halve(order[half:])

    halve(np.arange(len(radii)))
    pc, pr = [], []
    for g in groups:
        c, r = bounding_sphere(centres[g], radii[g])
        pc.append(c)
        pr.append(r)
    members = np.stack([np.concatenate([g, np.repeat(g[:1], size - len(g))]) for g in groups])
    return np.array(pc).reshape(-1, 3), np.array(pr), members


def enclosing_planes(vertices: Array, n_facets: int = 14) -> Array:
    """Halfspaces containing ``conv(vertices)`` (k, 3): ``(P, 4)`` rows ``[n, h]`` with ``|n| =
    1`` and ``n . x <= h`` on the hull: the 26-DOP's support planes and the hull's
    ``n_facets`` largest facets (coplanar triangles merged)."""
    from scipy.spatial import ConvexHull, QhullError

    V = np.asarray(vertices, dtype=float)
    rows = [np.hstack([DIRECTIONS, (V @ DIRECTIONS.T).max(axis=0)[:, None]])]
    try:
        hull = ConvexHull(V)
    except QhullError:
        hull = None
    if hull is not None and n_facets > 0:
        eq = hull.equations
        tri = V[hull.simplices]
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]),
                                    axis=1)
        key = np.round(eq, 9)
        _, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        merged = np.zeros(inverse.max() + 1)
        np.add.at(merged, inverse, area)
        first = np.zeros(len(merged), dtype=int)
        first[inverse[::-1]] = np.arange(len(inverse))[::-1]
        best = first[np.argsort(-merged)[:n_facets]]
        n = eq[best, :3]
        # the facet's own offset, pushed out to the farthest vertex (Qhull's rounding)
        h = np.maximum(-eq[best, 3], (V @ n.T).max(axis=0))
        rows.append(np.hstack([n, h[:, None]]))
    return np.vstack(rows)


def plane_distance(points: Array, planes: Array) -> Array:
    """``max_j (n_j . p - h_j)`` for points (..., 3) against planes (..., P, 4) broadcast over
    the leading axes: a lower bound (m) on each point's distance to the set the planes
    enclose, negative inside."""
    return np.max(np.einsum("...i,...pi->...p", points, planes[..., :3]) - planes[..., 3],
                  axis=-1)


def sphere_distance(ca: Array, ra: Array, cb: Array, rb: Array) -> Array:
    """``min_{s,t} |c_s - c_t| - r_s - r_t`` of sphere sets ``(ca (..., S, 3), ra (..., S))``
    and ``(cb (..., T, 3), rb (..., T))``: a lower bound (m) on the distance between bodies they
    cover, leading axes broadcast."""
    diff = ca[..., :, None, :] - cb[..., None, :, :]
    d = np.sqrt(np.einsum("...i,...i->...", diff, diff)) - ra[..., :, None] - rb[..., None, :]
    return d.min(axis=(-1, -2))
