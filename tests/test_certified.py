"""Certified edges (tooluse.planners.space): nothing can pass between two checks.

A pure-numpy world: configurations are points of the plane (metres standing in for radians,
so the bound of how far the "robot" moves along an edge a -> b is exactly ``|b - a|``), the
obstacles are axis-aligned walls, the clearance of a point its exact Euclidean distance to the
nearest wall (negative inside). Nothing here touches PyBullet.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tooluse.planners.birrt import birrt
from tooluse.planners.space import Space

OLD_STEP_RAD = 0.02
"""The edge step of the planner before certification (issue 10): what the walls slip between."""


def box_distance(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Signed distance (m) from point ``q`` to the box [lo, hi]: negative inside."""
    outside = np.maximum(0.0, np.maximum(lo - q, q - hi))
    if np.any(outside > 0):
        return float(np.linalg.norm(outside))
    return -float(np.min(np.minimum(q - lo, hi - q)))


LOOSENESS_M = 0.01
"""How much the batched lower bound of the walls' clearance under-reports (m): the sphere
model's bound is looser than the exact clearance by about this much."""


def walls_space(walls: list[tuple[np.ndarray, np.ndarray]], size: float = 4.0,
                min_clearance: float = 0.0, batched: bool = False) -> Space:
    """The walls' space; ``batched`` adds what the World's spaces have: a batched lower
    bound of the clearance (``LOOSENESS_M`` below it, capped at 0.15 m as the sphere model's
    is), batched motion bounds, and a fast-check shortcut where the bound is positive."""
    def clearance(q: np.ndarray) -> float:
        return min(box_distance(q, lo, hi) for lo, hi in walls)

    def lower(Q: np.ndarray) -> np.ndarray:
        return np.minimum(np.array([[clearance(q) - LOOSENESS_M] for q in Q]), 0.15)

    extra = {} if not batched else {
        "lower_clearance_fn": lower,
        "bounds_fn": lambda A, B: np.linalg.norm(B - A, axis=1)[:, None],
        "free_fn": lambda Q: lower(Q)[:, 0] > 0.0}
    return Space(np.zeros(2), np.full(2, size), lambda q: clearance(q) < 0.0,
                 resolution=OLD_STEP_RAD, clearance_fn=clearance,
                 bound_fn=lambda a, b: float(np.linalg.norm(b - a)),
                 min_clearance=min_clearance, **extra)  # type: ignore[arg-type]


def segment_hits_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Exact segment-box intersection (slab method)."""
    d = b - a
    t0, t1 = 0.0, 1.0
    for i in range(2):
        if abs(d[i]) < 1e-15:
            if a[i] < lo[i] or a[i] > hi[i]:
                return False
            continue
        u0, u1 = sorted(((lo[i] - a[i]) / d[i], (hi[i] - a[i]) / d[i]))
        t0, t1 = max(t0, u0), min(t1, u1)
        if t0 > t1:
            return False
    return True


def segment_box_distance(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Smallest distance from the segment to the box, by dense sampling (1e-4 of the length)."""
    q = a + np.linspace(0.0, 1.0, 10001)[:, None] * (b - a)
    outside = np.linalg.norm(np.maximum(0.0, np.maximum(lo - q, q - hi)), axis=1)
    inside = np.min(np.minimum(q - lo, hi - q), axis=1)
    return float(np.min(np.where(outside > 0, outside, -inside)))


THIN = (np.array([2.001, 0.0]), np.array([2.019, 4.0]))
"""A wall 18 mm thick across the whole space: between two checks 20 mm apart."""


@pytest.mark.parametrize("batched", [False, True])
def test_a_thin_wall_across_a_long_edge_is_found(batched: bool) -> None:
    s = walls_space([THIN], batched=batched)
    a, b = np.array([0.0, 1.0]), np.array([4.0, 1.0])
    assert s.edge_free_fast(a, b)  # the old step checks x = 2.00 and 2.02: it slips through
    hit = s.blocked_at(a, b)
    assert hit is not None and hit[1] == "collision"
    assert THIN[0][0] <= hit[0][0] <= THIN[1][0]  # the point reported is inside the wall
    assert not s.edge_free(a, b)


@pytest.mark.parametrize("batched", [False, True])
def test_a_certified_edge_keeps_the_clearance_it_asks_for(batched: bool) -> None:
    """An edge passing 3 mm from a wall corner is free at 2 mm and blocked at 4 mm."""
    wall = (np.array([2.0, 0.0]), np.array([2.01, 1.0]))
    a, b = np.array([0.0, 1.003]), np.array([4.0, 1.003])
    assert walls_space([wall], min_clearance=0.002, batched=batched).edge_free(a, b)
    assert not walls_space([wall], min_clearance=0.004, batched=batched).edge_free(a, b)


@pytest.mark.parametrize("batched", [False, True])
def test_certified_edges_against_exact_geometry_on_random_cases(batched: bool) -> None:
    """Sound: a certified edge never meets a wall. Complete: an edge 0.1 mm clear of every
    wall is certified (within the check budget). With the batched bound, a path of edges
    judged at once gets each edge's own verdict."""
    rng = np.random.default_rng(7)
    sound = complete = 0
    for _ in range(300):
        walls = []
        for _ in range(3):
            lo = rng.uniform(0.0, 3.9, 2)
            walls.append((lo, lo + rng.uniform([0.001, 0.001], [0.05, 1.0])))
        s = walls_space(walls, batched=batched)
        a, b = rng.uniform(0.0, 4.0, 2), rng.uniform(0.0, 4.0, 2)
        hits = any(segment_hits_box(a, b, lo, hi) for lo, hi in walls)
        free = s.edge_free(a, b)
        m = rng.uniform(0.0, 4.0, 2)  # the edge a -> m -> b judged as one path
        together = s.blocked_edges(np.array([a, m]), np.array([m, b]))
        alone = [s.blocked_at(a, m), s.blocked_at(m, b)]
        assert [h is None for h in together] == [h is None for h in alone]
        if free:
            assert not hits, (a, b, walls)
            sound += 1
        if not hits and min(segment_box_distance(a, b, lo, hi) for lo, hi in walls) > 1e-4:
            assert free, (a, b, walls)
            complete += 1
    assert sound > 100 and complete > 100  # both sides were exercised


@pytest.mark.parametrize("batched", [False, True])
def test_an_edge_that_cannot_be_certified_in_budget_is_blocked_not_free(batched: bool) -> None:
    """An edge that grazes a wall at 1e-9 m needs ever finer checks; past ``max_checks`` it
    counts as blocked, with the reason."""
    wall = (np.array([2.0, 0.0]), np.array([2.01, 1.0]))
    s = walls_space([wall], batched=batched)
    s.max_checks = 50
    hit = s.blocked_at(np.array([0.0, 1.0 + 1e-9]), np.array([4.0, 1.0 + 1e-9]))
    assert hit is not None and hit[1] == "uncertified"


@pytest.mark.parametrize("batched", [False, True])
def test_both_ends_of_a_certified_edge_are_checked(batched: bool) -> None:
    s = walls_space([THIN], batched=batched)
    inside = np.array([2.01, 1.0])
    assert s.blocked_at(np.array([0.5, 1.0]), inside, check_end=False) is not None
    assert s.blocked_at(inside, np.array([0.5, 1.0])) is not None


@pytest.mark.parametrize("batched", [False, True])
@pytest.mark.parametrize("seed", range(5))
def test_birrt_paths_do_not_cross_a_thin_wall(seed: int, batched: bool) -> None:
    """BiRRT explores with the old 20 mm step, which passes through the 18 mm wall; what it
    returns is certified, so it goes round through the gap (y > 3.5) or fails, never across."""
    wall = (np.array([2.001, 0.0]), np.array([2.019, 3.5]))
    s = walls_space([wall], batched=batched)
    res = birrt(np.array([0.5, 0.5]), s, np.random.default_rng(seed),
                goals=[np.array([3.5, 0.5])], step=0.2, timeout_s=60.0, max_iterations=20000)
    assert res.ok, res.reason
    path = res.path
    for a, b in itertools.pairwise(path):
        assert not segment_hits_box(a, b, *wall)
        assert s.edge_free(a, b)
    assert np.max(path[:, 1]) > 3.5


@pytest.mark.parametrize("batched", [False, True])
def test_the_batched_fast_test_is_the_fast_test_and_asks_collision_fn_only_where_needed(
        batched: bool) -> None:
    """``collisions_fast`` gives ``collides_fast``'s verdict on every configuration; with the
    bound, ``collision_fn`` runs only where the bound does not clear (within LOOSENESS_M)."""
    space = walls_space([THIN], batched=batched)
    Q = np.random.default_rng(0).uniform(0.0, 4.0, (300, 2))
    hits = space.collisions_fast(Q)
    space.checks = 0
    assert hits.tolist() == [space.collides_fast(q) for q in Q]
    assert hits.any() and not hits.all()
    near = sum(box_distance(q, *THIN) < LOOSENESS_M for q in Q)
    space.checks = 0
    space.collisions_fast(Q)
    assert space.checks == (near if batched else len(Q))
