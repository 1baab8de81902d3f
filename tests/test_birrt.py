"""BiRRT on synthetic 2-D worlds (known free and blocked passages) and on the Panda."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tooluse.planners.birrt import birrt, shortcut
from tooluse.planners.space import Space, coarse_to_fine, path_length


def wall(gap: bool):
    """A unit square with a wall at x in [0.45, 0.55], with or without a gap at y in
    [0.45, 0.55]."""

    def collides(q: np.ndarray) -> bool:
        x, y = q
        in_wall = 0.45 <= x <= 0.55
        return bool(in_wall and not (gap and 0.45 <= y <= 0.55))

    return collides


def space(gap: bool, resolution: float = 0.01) -> Space:
    return Space(np.zeros(2), np.ones(2), wall(gap), resolution=resolution)


def edges_free(path: np.ndarray, collides, resolution: float) -> bool:
    for a, b in itertools.pairwise(path):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
        if any(collides(a + (b - a) * t) for t in np.linspace(0, 1, n + 1)):
            return False
    return True


def test_finds_the_gap_and_every_edge_is_free_at_the_resolution() -> None:
    for seed in range(10):
        s = space(gap=True)
        r = birrt([0.1, 0.9], s, np.random.default_rng(seed), goals=[[0.9, 0.1]], step=0.05,
                  timeout_s=5.0, shortcut_s=0.2)
        assert r.ok, r.reason
        assert np.allclose(r.path[0], [0.1, 0.9]) and np.allclose(r.path[-1], [0.9, 0.1])
        assert edges_free(r.path, wall(True), 0.01)
        assert edges_free(r.raw_path, wall(True), 0.01)
        assert r.length_after <= r.length_before + 1e-12
        # the only way through is the gap
        crossing = s.interpolate(r.path)
        mid = crossing[(crossing[:, 0] > 0.45) & (crossing[:, 0] < 0.55)]
        assert len(mid) and np.all((mid[:, 1] >= 0.45) & (mid[:, 1] <= 0.55))


def test_a_blocked_world_times_out_as_a_value_within_the_budget() -> None:
    r = birrt([0.1, 0.5], space(gap=False), np.random.default_rng(0), goals=[[0.9, 0.5]],
              timeout_s=0.3, shortcut_s=0.2)
    assert not r.ok and r.path is None
    assert "timeout after 0.3 s" in r.reason and "iterations" in r.reason
    assert r.plan_seconds < 0.3 + 0.2  # checks the clock every iteration


def test_an_iteration_budget_ends_the_same_way_on_any_machine() -> None:
    """With max_iterations, a blocked world fails after exactly that many iterations, with
    the same trees, however slow the collision check is."""
    import time as clock

    results = []
    for delay in (0.0, 2e-5):
        base = space(gap=False)

        def slow(q: np.ndarray, f=base.collision_fn, d=delay) -> bool:
            if d:
                clock.sleep(d)
            return f(q)

        s = Space(base.lower, base.upper, slow, resolution=base.resolution)
        results.append(birrt([0.1, 0.5], s, np.random.default_rng(0), goals=[[0.9, 0.5]],
                             timeout_s=30.0, shortcut_s=0.2, max_iterations=40))
    for r in results:
        assert not r.ok and r.iterations == 40
        assert "40 iterations (the iteration budget)" in r.reason
    assert results[0].nodes == results[1].nodes
    assert results[0].collision_checks == results[1].collision_checks


def test_the_straight_line_is_tried_first() -> None:
    r = birrt([0.1, 0.1], space(gap=False), np.random.default_rng(0), goals=[[0.3, 0.9]])
    assert r.ok and r.iterations == 0 and len(r.path) == 2


def test_goal_sampler_feeds_the_goal_tree() -> None:
    def sampler(rng: np.random.Generator) -> np.ndarray:  # a goal region: x > 0.8
        return np.array([rng.uniform(0.8, 1.0), rng.uniform(0.0, 1.0)])

    r = birrt([0.1, 0.5], space(gap=True), np.random.default_rng(3), goal_sampler=sampler,
              timeout_s=5.0, shortcut_s=0.1)
    assert r.ok, r.reason
    assert r.path[-1][0] >= 0.8


def test_start_in_collision_and_determinism() -> None:
    r = birrt([0.5, 0.9], space(gap=True), np.random.default_rng(0), goals=[[0.9, 0.9]])
    assert not r.ok and "start configuration is in collision" in r.reason
    a = birrt([0.1, 0.9], space(True), np.random.default_rng(5), goals=[[0.9, 0.1]],
              shortcut_s=0.05)
    b = birrt([0.1, 0.9], space(True), np.random.default_rng(5), goals=[[0.9, 0.1]],
              shortcut_s=0.05)
    assert np.array_equal(a.raw_path, b.raw_path)


def test_shortcutting_never_lengthens_and_keeps_the_endpoints() -> None:
    rng = np.random.default_rng(1)
    s = Space(np.zeros(2), np.ones(2), lambda q: False, resolution=0.01)
    zigzag = np.array([[0.1 * i, 0.1 + 0.8 * (i % 2)] for i in range(10)])
    short = shortcut(zigzag, s, rng, budget_s=0.5)
    assert path_length(short) <= path_length(zigzag)
    assert np.array_equal(short[0], zigzag[0]) and np.array_equal(short[-1], zigzag[-1])
    assert len(short) == 2  # free space: one straight segment remains


@pytest.mark.parametrize("resolution", [0.0, -1.0])
def test_space_rejects_a_bad_resolution(resolution: float) -> None:
    with pytest.raises(ValueError, match="resolution"):
        Space(np.zeros(2), np.ones(2), lambda q: False, resolution=resolution)


@pytest.mark.parametrize("n", [1, 2, 7, 64, 101])
def test_edge_checks_visit_every_point_once_coarse_to_fine(n: int) -> None:
    order = coarse_to_fine(n)
    assert sorted(order) == list(range(1, n + 1))
    assert order[0] == n  # the end first
    if n > 2:
        assert abs(order[1] - n / 2) <= 1  # then the middle


def test_an_edge_through_a_wall_is_rejected_after_few_checks() -> None:
    """A 1-rad edge at 0.01 rad has 100 check points; the wall in its middle is found at the
    second, and a free edge still checks all of them."""
    s = space(gap=False)
    assert not s.edge_free(np.array([0.0, 0.2]), np.array([1.0, 0.2]))
    assert s.checks == 2
    s.checks = 0
    assert s.edge_free(np.array([0.0, 0.2]), np.array([0.4, 0.2]))
    assert s.checks == 40


def test_a_hint_path_is_used_only_when_every_edge_of_the_chain_is_free() -> None:
    """The path reuse of the adaptive engine (xi_p along xi_m reversed): the chain start,
    hint, goal is taken when free, refused when an edge crosses the wall."""
    from tooluse.engine.connect import _via_hint

    s = space(gap=True)
    a, b = np.array([0.2, 0.2]), np.array([0.8, 0.2])
    through_gap = np.array([[0.3, 0.5], [0.7, 0.5]])
    chain = _via_hint(a, b, through_gap, s)
    assert chain is not None and edges_free(chain, wall(True), 0.01)
    np.testing.assert_allclose(chain[[0, -1]], [a, b])
    assert _via_hint(a, b, np.array([[0.3, 0.3], [0.7, 0.3]]), s) is None
    assert _via_hint(a, b, through_gap, space(gap=False)) is None


def test_shortcutting_stops_when_no_pair_is_left_to_try() -> None:
    """A path around a wall that cannot be shortened: every non-neighbouring pair fails once,
    then shortcutting stops instead of redrawing them until the attempt limit."""
    s = Space(np.zeros(2), np.ones(2), lambda q: bool(0.45 <= q[0] <= 0.55 and q[1] < 0.9),
              resolution=0.01)  # a wall open at the top
    detour = np.array([[0.2, 0.5], [0.4, 0.95], [0.6, 0.95], [0.8, 0.5]])
    assert edges_free(detour, s.collision_fn, 0.01)
    # the only shortcuts cross the wall: (0, 2), (1, 3), (0, 3)
    out = shortcut(detour, s, np.random.default_rng(0), budget_s=10.0, patience=10**6,
                   max_attempts=10**6)
    np.testing.assert_allclose(out, detour)
    assert s.checks <= 3 * 100  # each failing pair checked once (<= 100 points per edge)
