"""Sphere covers and enclosing halfspaces (tooluse.geometry.spheres), against exact geometry.

The claims the certified clearance rests on: a cover contains every point of its hull's
boundary, the enclosing halfspaces contain every vertex, the halfspace bound and the sphere
bound never exceed the true distance, and a cluster contains its members. Pure numpy and
scipy; the boxes' distances are computed in closed form, the hulls' by dense sampling of
their facets.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from tooluse.geometry.spheres import (
    cluster,
    cover,
    enclosing_planes,
    plane_distance,
    sphere_distance,
    tight_sphere,
)


def facet_samples(V: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points spread over the facets of ``conv(V)`` (uniform barycentric, by facet)."""
    hull = ConvexHull(V)
    tri = V[hull.simplices]
    k = rng.integers(0, len(tri), n)
    a, b = rng.random((2, n, 1))
    flip = (a + b) > 1.0
    a[flip], b[flip] = 1.0 - a[flip], 1.0 - b[flip]
    return tri[k, 0] + a * (tri[k, 1] - tri[k, 0]) + b * (tri[k, 2] - tri[k, 0])


def box_distance(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Exact distance from points (k, 3) to the origin-centred box of half extents ``half``."""
    return np.linalg.norm(np.maximum(np.abs(p) - half, 0.0), axis=1)


SHAPES = {
    "blob": lambda rng: rng.normal(size=(200, 3)) * [0.04, 0.05, 0.12],
    "box": lambda rng: np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.03, 0.03)
                                 for z in (-0.02, 0.02)]),
    "flat-ish": lambda rng: rng.uniform(-1, 1, (60, 3)) * [0.1, 0.1, 0.002],
}


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("tolerance", [0.004, 0.02])
def test_a_cover_contains_its_hull_boundary(shape: str, tolerance: float) -> None:
    rng = np.random.default_rng(3)
    V = SHAPES[shape](rng)
    c, r = cover(V, tolerance)
    P = np.vstack([V, facet_samples(V, 20000, rng)])
    inside = (np.linalg.norm(P[:, None] - c[None], axis=2) <= r[None]).any(axis=1)
    assert inside.all(), f"{(~inside).sum()} boundary points outside every sphere"


def test_a_tighter_tolerance_bounds_closer_to_the_hull() -> None:
    """The cover's reach beyond the hull, seen from outside points, shrinks with the
    tolerance: the sphere bound at 4 mm is within about 4 mm of the true distance."""
    rng = np.random.default_rng(5)
    half = np.array([0.1, 0.03, 0.02])
    V = SHAPES["box"](rng)
    p = rng.normal(size=(3000, 3)) * 0.2
    true = box_distance(p, half)
    p, true = p[true > 0.01], true[true > 0.01]
    gaps = {}
    for tol in (0.004, 0.02):
        c, r = cover(V, tol)
        bound = (np.linalg.norm(p[:, None] - c[None], axis=2) - r[None]).min(axis=1)
        assert (bound <= true + 1e-12).all()
        gaps[tol] = float(np.max(true - bound))
    assert gaps[0.004] < gaps[0.02]
    assert gaps[0.004] < 0.006


def test_enclosing_planes_contain_the_vertices_and_bound_the_distance() -> None:
    rng = np.random.default_rng(11)
    half = np.array([0.1, 0.03, 0.02])
    V = SHAPES["box"](rng)
    planes = enclosing_planes(V)
    assert np.allclose(np.linalg.norm(planes[:, :3], axis=1), 1.0)
    assert (V @ planes[:, :3].T - planes[:, 3] <= 1e-12).all()
    p = rng.normal(size=(5000, 3)) * 0.3
    bound = plane_distance(p, np.broadcast_to(planes, (len(p), *planes.shape)))
    true = box_distance(p, half)
    out = true > 0
    assert (bound[out] <= true[out] + 1e-12).all()
    # the box's own faces are among the planes: exact in front of a face
    front = (np.abs(p[:, 1]) < half[1]) & (np.abs(p[:, 2]) < half[2]) & (np.abs(p[:, 0]) > 0.1)
    assert np.allclose(bound[front], true[front], atol=1e-12)


def test_the_plane_bound_of_a_random_hull_never_exceeds_the_distance() -> None:
    rng = np.random.default_rng(13)
    V = SHAPES["blob"](rng)
    planes = enclosing_planes(V)
    surface = facet_samples(V, 40000, rng)
    p = rng.normal(size=(400, 3)) * 0.4
    hull = ConvexHull(V)
    outside = (p @ hull.equations[:, :3].T + hull.equations[:, 3]).max(axis=1) > 0
    p = p[outside]
    true = np.linalg.norm(p[:, None] - surface[None], axis=2).min(axis=1)  # >= the distance
    bound = plane_distance(p, np.broadcast_to(planes, (len(p), *planes.shape)))
    # sampling overestimates the distance by at most the samples' spacing; the bound is
    # at most the true distance, so it is below the sampled one
    assert (bound <= true + 1e-12).all()


def test_the_sphere_bound_of_two_covered_boxes_never_exceeds_their_distance() -> None:
    rng = np.random.default_rng(17)
    V = SHAPES["box"](rng)
    c, r = cover(V, 0.005)
    half = np.array([0.1, 0.03, 0.02])
    for _ in range(200):
        shift = rng.normal(size=3) * 0.2
        # distance between two axis-aligned equal boxes offset by shift
        true = float(np.linalg.norm(np.maximum(np.abs(shift) - 2 * half, 0.0)))
        bound = float(sphere_distance(c, r, c + shift, r))
        if true > 0:
            assert bound <= true + 1e-12


def test_clusters_contain_their_members_and_cover_every_sphere() -> None:
    rng = np.random.default_rng(19)
    c, r = cover(SHAPES["blob"](rng), 0.004)
    pc, pr, members = cluster(c, r, size=8)
    assert members.shape[1] == 8
    assert set(members.reshape(-1)) == set(range(len(r)))
    reach = np.linalg.norm(c[members] - pc[:, None], axis=2) + r[members]
    assert (reach <= pr[:, None] + 1e-12).all()


def test_the_tight_sphere_contains_its_points_and_reaches_no_farther_than_a_plain_one() -> None:
    rng = np.random.default_rng(23)
    V = SHAPES["blob"](rng)
    planes = enclosing_planes(V)
    W = V[V[:, 2] > 0.05]  # a cap of the blob, at its boundary
    c, r, beyond = tight_sphere(W, planes)
    assert (np.linalg.norm(W - c, axis=1) <= r + 1e-15).all()
    centre = (W.min(axis=0) + W.max(axis=0)) / 2
    plain = float(np.max(np.linalg.norm(W - centre, axis=1)))
    plain_beyond = float(np.max(planes[:, :3] @ centre - planes[:, 3])) + plain
    assert beyond <= plain_beyond + 1e-9
