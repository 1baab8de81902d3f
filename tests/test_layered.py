"""Layered-graph path following with force filtering (tooluse.planners.layered).

Two synthetic robots, both pure numpy:

* ``TableRobot``: ``q = (x, z)``, end effector at ``(x, g(z), 0)`` with identity rotation,
  following the reference ``T_i = (i, 0, 0)``. Its IK returns a fixed table of ``z`` values per
  waypoint, all with ``g(z) = 0``. The node values are distinct powers of two, so the midpoints
  ``(z_a + z_b) / 2`` of different edges differ from each other and from the nodes; ``g`` is
  piecewise linear with knots at the nodes (0) and at the midpoints (the cost we want for that
  edge). With ``interpolation_steps=3`` (``s = 0, 1/2, 1``) the x coordinate follows the
  reference exactly, so an edge's cost is exactly ``g(midpoint)``: costs are set by hand.
* ``PlanarArm``: a 3-link planar arm (rotation about z) with closed-form IK (elbow up / down,
  and +-2 pi variants of the first and last joints), random choice among them, seeded calls
  return the solution nearest the seed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
import pytest

from tooluse.geometry.frechet import pose_curve_distance
from tooluse.planners.layered import FollowResult, LayerReport, follow_path

# --------------------------------------------------------------------------------------------
# synthetic robots
# --------------------------------------------------------------------------------------------


def pose_xy(x: np.ndarray, y: np.ndarray, yaw: np.ndarray | None = None) -> np.ndarray:
    """Poses (N, 4, 4) at (x, y, 0), rotated by yaw about z."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    yaw = np.zeros_like(x) if yaw is None else np.asarray(yaw, dtype=float)
    T = np.zeros((len(x), 4, 4))
    c, s = np.cos(yaw), np.sin(yaw)
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, 2, 2] = 1.0
    T[:, 3, 3] = 1.0
    T[:, 0, 3], T[:, 1, 3] = x, y
    return T


class TableRobot:
    """See the module doc. ``layers[i]`` are the z values of waypoint i; ``costs`` maps
    ``(z_a, z_b)`` of consecutive layers to the edge's deviation (m); missing pairs cost
    ``default_cost``."""

    def __init__(
        self,
        layers: Sequence[Sequence[float]],
        costs: dict[tuple[float, float], float],
        default_cost: float = 1.0,
    ) -> None:
        self.layers = [list(map(float, zs)) for zs in layers]
        self.costs = {(float(a), float(b)): float(c) for (a, b), c in costs.items()}
        self.default_cost = default_cost
        knots: dict[float, float] = {}
        for zs in self.layers:
            for z in zs:
                knots[z] = 0.0
        for i in range(len(self.layers) - 1):
            for za in self.layers[i]:
                for zb in self.layers[i + 1]:
                    if za == zb:
                        continue
                    mid = 0.5 * (za + zb)
                    assert mid not in knots, "midpoints must be unique: use powers of two"
                    knots[mid] = self.edge_cost(za, zb)
        xs = sorted(knots)
        self.xp = np.array(xs)
        self.fp = np.array([knots[x] for x in xs])
        self.reference = pose_xy(np.arange(len(self.layers)), np.zeros(len(self.layers)))
        self.calls: list[tuple[int, np.ndarray | None, int]] = []

    def edge_cost(self, za: float, zb: float) -> float:
        if za == zb:
            return 0.0
        return self.costs.get((za, zb), self.default_cost)

    def g(self, z: np.ndarray) -> np.ndarray:
        return np.interp(z, self.xp, self.fp)

    def fk(self, Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        return pose_xy(Q[:, 0], self.g(Q[:, 1]))

    def ik(
        self, T: np.ndarray, rng: np.random.Generator, seed: np.ndarray | None, k: int
    ) -> np.ndarray:
        i = round(float(T[0, 3]))
        self.calls.append((i, None if seed is None else np.array(seed), k))
        table = np.array([[i, z] for z in self.layers[i]], dtype=float).reshape(-1, 2)
        if seed is None or len(table) == 0:
            return table[:k]
        j = int(np.argmin(np.abs(table[:, 1] - seed[1])))
        return table[j : j + 1]

    def follow(self, **kw: object) -> FollowResult:
        args: dict[str, object] = {
            "ik_fn": self.ik,
            "fk_fn": self.fk,
            "valid_fn": lambda q, i: "",
            "rng": np.random.default_rng(0),
            "interpolation_steps": 3,
            "tolerance_m": 10.0,
        }
        args.update(kw)
        return follow_path(self.reference, **args)  # type: ignore[arg-type]

    def brute_force(self, tol: float = 1e-9) -> tuple[tuple[float, ...], float, float]:
        """Lexicographic (bottleneck, joint length) optimum by enumeration: (zs, bn, length)."""
        best: tuple[tuple[float, ...], float, float] | None = None
        for zs in itertools.product(*self.layers):
            bn = max(
                (self.edge_cost(a, b) for a, b in itertools.pairwise(zs)),
                default=0.0,
            )
            length = sum(math.hypot(1.0, b - a) for a, b in itertools.pairwise(zs))
            if (
                best is None
                or bn < best[1] - tol
                or (abs(bn - best[1]) <= tol and length < best[2])
            ):
                best = (zs, bn, length)
        assert best is not None
        return best


def path_z(result: FollowResult) -> tuple[float, ...]:
    assert result.path is not None
    return tuple(float(z) for z in result.path[:, 1])


L1, L2, L3 = 0.5, 0.4, 0.1


class PlanarArm:
    """3-link planar arm (lengths 0.5, 0.4, 0.1 m), end-effector yaw = q1 + q2 + q3."""

    limit = 2.0 * math.pi

    def __init__(self) -> None:
        self.calls: list[tuple[np.ndarray | None, int]] = []

    @staticmethod
    def fk(Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        a1 = Q[:, 0]
        a2 = a1 + Q[:, 1]
        a3 = a2 + Q[:, 2]
        x = L1 * np.cos(a1) + L2 * np.cos(a2) + L3 * np.cos(a3)
        y = L1 * np.sin(a1) + L2 * np.sin(a2) + L3 * np.sin(a3)
        return pose_xy(x, y, a3)

    def all_ik(self, T: np.ndarray) -> np.ndarray:
        yaw = math.atan2(T[1, 0], T[0, 0])
        wx = T[0, 3] - L3 * math.cos(yaw)
        wy = T[1, 3] - L3 * math.sin(yaw)
        c2 = (wx * wx + wy * wy - L1 * L1 - L2 * L2) / (2 * L1 * L2)
        if abs(c2) > 1.0:
            return np.zeros((0, 3))
        out = []
        for q2 in (math.acos(c2), -math.acos(c2)):
            q1 = math.atan2(wy, wx) - math.atan2(L2 * math.sin(q2), L1 + L2 * math.cos(q2))
            q1 = math.remainder(q1, 2 * math.pi)
            q3 = math.remainder(yaw - q1 - q2, 2 * math.pi)
            for o1, o3 in itertools.product((-2 * math.pi, 0.0, 2 * math.pi), repeat=2):
                q = np.array([q1 + o1, q2, q3 + o3])
                if np.all(np.abs(q) <= self.limit):
                    out.append(q)
        return np.array(out)

    def ik(
        self, T: np.ndarray, rng: np.random.Generator, seed: np.ndarray | None, k: int
    ) -> np.ndarray:
        self.calls.append((None if seed is None else np.array(seed), k))
        sols = self.all_ik(T)
        if len(sols) == 0:
            return sols
        if seed is not None:
            j = int(np.argmin(np.max(np.abs(sols - seed), axis=1)))
            return sols[j : j + 1]
        return sols[rng.choice(len(sols), size=k, replace=True)]


def arm_reference(m: int = 12) -> np.ndarray:
    """Waypoints from FK of a smooth elbow-up joint path."""
    t = np.linspace(0.0, 1.0, m)[:, None]
    q = np.array([0.2, 1.2, -0.4]) + t * np.array([0.6, -0.5, 0.3])
    return PlanarArm.fk(q)


def follow_arm(arm: PlanarArm, ref: np.ndarray, seed: int = 0, **kw: object) -> FollowResult:
    args: dict[str, object] = {
        "ik_fn": arm.ik,
        "fk_fn": arm.fk,
        "valid_fn": lambda q, i: "",
        "rng": np.random.default_rng(seed),
        "k": 10,
        "tolerance_m": 0.01,
    }
    args.update(kw)
    return follow_path(ref, **args)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# the search: bottleneck first, then joint length
# --------------------------------------------------------------------------------------------

# path A: 1 -> 2 -> 8 -> 32, costs (.3, .3, .3): sum .9, max .3   (min-max)
# path B: 1 -> 4 -> 16 -> 32, costs (.5, 0, 0):  sum .5, max .5   (min-sum)
MINMAX_LAYERS = [[1], [2, 4], [8, 16], [32]]
MINMAX_COSTS = {
    (1, 2): 0.3, (2, 8): 0.3, (8, 32): 0.3,
    (1, 4): 0.5, (4, 16): 0.0, (16, 32): 0.0,
    (2, 16): 1.0, (4, 8): 1.0,
}  # fmt: skip


def test_bottleneck_not_sum_is_minimised() -> None:
    robot = TableRobot(MINMAX_LAYERS, MINMAX_COSTS)
    res = robot.follow()
    assert res.ok, res.reason
    assert path_z(res) == (1, 2, 8, 32)
    assert res.bottleneck_m == pytest.approx(0.3)
    assert robot.brute_force()[0] == (1, 2, 8, 32)
    # the min-sum path is a different one
    sums = {
        zs: sum(robot.edge_cost(a, b) for a, b in itertools.pairwise(zs))
        for zs in itertools.product(*MINMAX_LAYERS)
    }
    assert min(sums, key=sums.__getitem__) == (1, 4, 16, 32)
    # the Fréchet error: the bump of 0.3 m at x = 0.5 has its nearest reference sample right
    # below it, so the Fréchet error equals the bottleneck here
    assert res.frechet_m == pytest.approx(0.3)
    assert res.joint_length == pytest.approx(
        math.hypot(1, 1) + math.hypot(1, 6) + math.hypot(1, 24)
    )


def test_tie_in_bottleneck_is_broken_by_joint_length() -> None:
    # every edge follows exactly (cost 0); 1 -> 2 -> 4 is shorter than 1 -> 64 -> 4
    robot = TableRobot([[1], [64, 2], [4]], {(1, 64): 0.0, (64, 4): 0.0, (1, 2): 0.0, (2, 4): 0.0})
    res = robot.follow()
    assert res.ok
    assert path_z(res) == (1, 2, 4)
    assert res.joint_length == pytest.approx(math.hypot(1, 1) + math.hypot(1, 2))
    assert res.frechet_m == 0.0
    assert res.bottleneck_m == 0.0


@pytest.mark.parametrize(("delta", "expected"), [(1e-12, (1, 2, 4)), (1e-6, (1, 64, 4))])
def test_bottleneck_tolerance(delta: float, expected: tuple[int, ...]) -> None:
    # the short path is worse by delta: within 1e-9 it is a tie (length decides), beyond it
    # the bottleneck decides
    costs = {(1, 64): 0.1, (64, 4): 0.1, (1, 2): 0.1 + delta, (2, 4): 0.1}
    res = TableRobot([[1], [64, 2], [4]], costs).follow()
    assert path_z(res) == expected


def test_lexicographic_search_is_exact_where_a_per_vertex_dp_is_not() -> None:
    # Two prefixes reach vertex 4: from 2 (cost .1, short) and from 32 (cost 0, long). The
    # final edge 4 -> 8 costs .2, so both complete paths have bottleneck .2 and the shorter one
    # (through 2) must win. A DP that keeps only the lexicographically best prefix per vertex
    # would keep (0, long) at vertex 4 and return the path through 32.
    costs = {(2, 4): 0.1, (32, 4): 0.0, (4, 8): 0.2}
    robot = TableRobot([[32, 2], [4], [8]], costs)
    res = robot.follow()
    assert path_z(res) == (2, 4, 8) == robot.brute_force()[0]
    assert res.bottleneck_m == pytest.approx(0.2)


def test_agrees_with_brute_force_on_random_layered_graphs() -> None:
    rng = np.random.default_rng(11)
    for trial in range(40):
        sizes = rng.integers(1, 4, size=int(rng.integers(2, 5)))
        powers = iter(2.0 ** rng.permutation(int(sizes.sum())))
        layers = [[next(powers) for _ in range(n)] for n in sizes]
        costs = {}
        for a_layer, b_layer in itertools.pairwise(layers):
            for a in a_layer:
                for b in b_layer:
                    # coarse values: many bottleneck ties, decided by joint length
                    costs[(a, b)] = float(rng.choice([0.0, 0.1, 0.2, 0.3]))
        robot = TableRobot(layers, costs)
        res = robot.follow()
        zs, bn, length = robot.brute_force()
        assert res.path is not None, trial
        assert res.bottleneck_m == pytest.approx(bn), trial
        assert res.joint_length == pytest.approx(length), trial
        assert path_z(res) == zs, trial
        assert res.frechet_m <= res.bottleneck_m + 1e-12


# --------------------------------------------------------------------------------------------
# layers: seeding, dedup, filtering
# --------------------------------------------------------------------------------------------


def test_seeded_half_uses_the_previous_layers_kept_solutions() -> None:
    # two solutions per layer; k = 5: ceil(5/2) = 3 seeded calls (cycling over 2 seeds), then
    # one random call for the remaining 2
    layers = [[1, 2], [4, 8], [16, 32], [64, 128]]
    robot = TableRobot(layers, {})
    res = robot.follow(k=5)
    assert res.path is not None
    calls = robot.calls
    assert calls[0][0] == 0 and calls[0][1] is None and calls[0][2] == 5
    assert len(calls) == 1 + 3 * 4
    prev_kept = np.array([[0, 1], [0, 2]], dtype=float)  # layer 0 = the table, in order
    for i in range(1, 4):
        mine = [c for c in calls if c[0] == i]
        assert [c[2] for c in mine] == [1, 1, 1, 2]
        assert mine[3][1] is None
        for j in range(3):
            np.testing.assert_array_equal(mine[j][1], prev_kept[j % 2])
        # the layer: the seeded solutions first (nearest z to each seed), then the table
        table = np.array([[i, z] for z in layers[i]], dtype=float)
        seeded = [table[int(np.argmin(np.abs(table[:, 1] - c[1][1])))] for c in mine[:3]]
        order: list[np.ndarray] = []
        for q in [*seeded, *table]:
            if not any(np.max(np.abs(q - p)) < 1e-3 for p in order):
                order.append(q)
        prev_kept = np.array(order)
    assert all(rep.ik_solutions == 2 and rep.kept == 2 for rep in res.layers)


def test_duplicates_are_removed_before_counting() -> None:
    robot = TableRobot([[1, 2], [4]], {(1, 4): 0.1, (2, 4): 0.2})

    def dup_ik(T, rng, seed, k):  # every solution three times, one nearly equal (5e-4)
        sols = robot.ik(T, rng, seed, k)
        return np.concatenate([sols, sols, sols + 5e-4])

    res = robot.follow(ik_fn=dup_ik, k=4)
    assert [r.ik_solutions for r in res.layers] == [2, 1]
    assert path_z(res) == (1, 4)


def test_valid_fn_filters_and_reports() -> None:
    robot = TableRobot(MINMAX_LAYERS, MINMAX_COSTS)
    # reject vertex z=2 for torque: the best remaining path is the min-sum one, bottleneck .5
    res = robot.follow(valid_fn=lambda q, i: "torque" if q[1] == 2 else "")
    assert path_z(res) == (1, 4, 16, 32)
    assert res.layers[1] == LayerReport(index=1, ik_solutions=2, kept=1, rejected={"torque": 1})
    assert res.layers[0] == LayerReport(index=0, ik_solutions=1, kept=1, rejected={})


def test_empty_layer_is_reported() -> None:
    arm = PlanarArm()
    ref = arm_reference(8)

    def valid(q: np.ndarray, i: int) -> str:
        return "torque" if i == 2 else ""

    res = follow_arm(arm, ref, valid_fn=valid)
    assert not res.ok
    assert res.empty_layers == (2,)
    assert "layer 2 of 8" in res.reason and "torque" in res.reason
    rep = res.layers[2]
    assert rep.ik_solutions > 0 and rep.kept == 0
    assert rep.rejected == {"torque": rep.ik_solutions}
    assert f"{rep.ik_solutions} IK solutions, all rejected (torque: {rep.ik_solutions})" in (
        res.reason
    )
    assert res.path is None and res.dense_path is None
    assert res.frechet_m == math.inf
    assert res.broken_transitions == ()
    assert len(res.layers) == 8  # every layer is still built and reported
    # the layer after the empty one is all random: one call with k = 10
    seeds_after = arm.calls[1 + 6 * 2 :][:1]
    assert seeds_after[0] == (None, 10)


def test_all_empty_layers_listed_first_named() -> None:
    robot = TableRobot([[1], [2], [], [4], [8]], {})
    res = robot.follow(valid_fn=lambda q, i: "collision" if i == 4 else "")
    assert res.empty_layers == (2, 4)
    assert res.reason.startswith("layer 2 of 5 is empty: no IK solution")
    assert res.layers[2].ik_solutions == 0
    assert res.layers[4].rejected == {"collision": 1}


# --------------------------------------------------------------------------------------------
# edges
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("lazy", [True, False])
def test_no_valid_edge_is_reported(lazy: bool) -> None:
    robot = TableRobot([[1, 2], [4, 8], [16, 32], [64]], {})
    calls: list[int] = []

    def edge(qa: np.ndarray, qb: np.ndarray, i: int) -> str:
        calls.append(i)
        return "collision" if i == 1 else ""

    res = robot.follow(edge_fn=edge, lazy_edges=lazy)
    assert not res.ok
    assert res.broken_transitions == ((1, 2),)
    assert res.empty_layers == ()
    assert "no valid edge between layers 1 and 2" in res.reason
    assert "4 candidate edges, all rejected: collision: 4" in res.reason
    assert res.path is None and res.frechet_m == math.inf
    assert sorted(calls) == [0] * 4 + [1] * 4 + [2] * 2  # on failure every edge was checked


def test_disconnected_without_a_broken_transition() -> None:
    robot = TableRobot([[1, 2], [4, 8], [16]], {})
    allowed = {(1, 4), (2, 4), (8, 16)}
    res = robot.follow(edge_fn=lambda a, b, i: "" if (a[1], b[1]) in allowed else "collision")
    assert not res.ok
    assert res.broken_transitions == ()
    assert "no connected path" in res.reason and "layer 2" in res.reason


def test_lazy_and_eager_edge_checks_agree() -> None:
    arm = PlanarArm()
    ref = arm_reference(10)

    def make_edge(log: list[int]):
        def edge(qa: np.ndarray, qb: np.ndarray, i: int) -> str:
            log.append(i)
            # a deterministic pseudo-random half of the edges "collide"
            return "collision" if int(abs(qa.sum() * 1e4 + qb.sum() * 1e3)) % 2 else ""

        return edge

    lazy_log: list[int] = []
    eager_log: list[int] = []
    a = follow_arm(arm, ref, edge_fn=make_edge(lazy_log), lazy_edges=True, tolerance_m=1.0)
    b = follow_arm(PlanarArm(), ref, edge_fn=make_edge(eager_log), lazy_edges=False,
                   tolerance_m=1.0)  # fmt: skip
    assert a.ok and b.ok
    np.testing.assert_array_equal(a.path, b.path)
    assert a.bottleneck_m == b.bottleneck_m
    assert len(lazy_log) < len(eager_log)


def test_max_joint_step() -> None:
    robot = TableRobot([[1, 2], [4, 64]], {(1, 64): 0.0, (2, 64): 0.0})
    res = robot.follow(max_joint_step=10.0)
    assert path_z(res)[1] == 4
    res = robot.follow(max_joint_step=0.5)
    assert res.broken_transitions == ((0, 1),)
    assert "joint_step: 4" in res.reason


def test_max_deviation() -> None:
    robot = TableRobot([[1], [2, 4]], {(1, 2): 0.3, (1, 4): 0.2})
    res = robot.follow(max_deviation_m=0.25)
    assert path_z(res) == (1, 4)
    res = robot.follow(max_deviation_m=0.1)
    assert res.broken_transitions == ((0, 1),)
    assert "deviation: 2" in res.reason


def test_edge_fk_is_batched_per_transition() -> None:
    robot = TableRobot([[1, 2], [4, 8, 16], [32]], {})
    sizes: list[int] = []

    def fk(Q: np.ndarray) -> np.ndarray:
        sizes.append(len(Q))
        return robot.fk(Q)

    res = robot.follow(fk_fn=fk, interpolation_steps=5)
    assert res.path is not None
    # one call per transition (2*3 and 3*1 edges, 5 samples each), then the dense path
    assert sizes == [2 * 3 * 5, 3 * 1 * 5, 2 * 4 + 1]


# --------------------------------------------------------------------------------------------
# the planar arm: a real, nonlinear robot
# --------------------------------------------------------------------------------------------


def test_planar_arm_follows_without_branch_flips() -> None:
    arm = PlanarArm()
    ref = arm_reference(12)
    res = follow_arm(arm, ref)
    assert res.ok, res.reason
    assert res.path is not None and res.dense_path is not None
    assert res.path.shape == (12, 3)
    assert res.dense_path.shape == (11 * 7 + 1, 3)
    # every waypoint is reached exactly (closed-form IK)
    np.testing.assert_allclose(arm.fk(res.path), ref, atol=1e-9)
    # no elbow flip or 2 pi wrap: the joints move a little per waypoint
    assert np.max(np.abs(np.diff(res.path, axis=0))) < 0.2
    assert len(set(np.sign(res.path[:, 1]))) == 1
    # Fréchet bounds: endpoints <= Fréchet <= bottleneck; positive (the arm's joint-space
    # interpolation bows away from the straight task-space segments)
    d_end = pose_curve_distance(arm.fk(res.path[[0, -1]]), ref[[0, -1]])
    assert 0.0 < res.frechet_m <= res.bottleneck_m + 1e-12
    assert res.frechet_m >= float(np.max(d_end)) - 1e-12
    assert res.joint_length == pytest.approx(
        float(np.sum(np.linalg.norm(np.diff(res.path, axis=0), axis=1)))
    )
    assert res.seconds >= 0.0


def test_planar_arm_torque_filter_picks_the_other_elbow() -> None:
    arm = PlanarArm()
    ref = arm_reference(6)
    free = follow_arm(arm, ref)
    elbow = float(np.sign(free.path[0, 1]))  # type: ignore[index]
    res = follow_arm(
        PlanarArm(), ref, valid_fn=lambda q, i: "torque" if np.sign(q[1]) == elbow else ""
    )
    assert res.path is not None
    assert np.all(np.sign(res.path[:, 1]) == -elbow)
    assert all(r.kept + sum(r.rejected.values()) == r.ik_solutions for r in res.layers)
    assert any(r.rejected.get("torque", 0) > 0 for r in res.layers)


def test_frechet_tolerance_failure_keeps_the_path() -> None:
    res = follow_arm(PlanarArm(), arm_reference(6), tolerance_m=1e-9)
    assert not res.ok
    assert res.path is not None
    assert "exceeds the tolerance 1e-09 m" in res.reason
    assert res.reason.startswith(f"Fréchet error {res.frechet_m:.3g} m")


def test_determinism_given_the_seed() -> None:
    ref = arm_reference(9)
    a = follow_arm(PlanarArm(), ref, seed=3)
    b = follow_arm(PlanarArm(), ref, seed=3)
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.dense_path, b.dense_path)
    assert a.layers == b.layers and a.frechet_m == b.frechet_m


def test_single_waypoint_and_unreachable_waypoint() -> None:
    arm = PlanarArm()
    ref = arm_reference(3)
    res = follow_arm(arm, ref[:1])
    assert res.ok and res.path is not None and res.path.shape == (1, 3)
    assert res.frechet_m == pytest.approx(0.0, abs=1e-9)
    far = ref.copy()
    far[1, 0, 3] = 5.0  # out of reach
    res = follow_arm(PlanarArm(), far)
    assert res.empty_layers == (1,)
    assert "layer 1 of 3 is empty: no IK solution" in res.reason


def test_bad_arguments_raise() -> None:
    robot = TableRobot([[1], [2]], {})
    with pytest.raises(ValueError):
        robot.follow(k=0)
    with pytest.raises(ValueError):
        robot.follow(interpolation_steps=1)
    with pytest.raises(ValueError):
        follow_path(
            np.eye(4), ik_fn=robot.ik, fk_fn=robot.fk, valid_fn=lambda q, i: "",
            rng=np.random.default_rng(0),
        )  # fmt: skip


# --------------------------------------------------------------------------------------------
# refinement between waypoints (max_sample_step)
# --------------------------------------------------------------------------------------------

WIGGLE_M = 0.02
"""Amplitude (m) of the wiggle of the WiggleRobot's end effector between waypoints."""


def wiggle_fk(Q: np.ndarray) -> np.ndarray:
    """``q = (q1, q2)``: end effector at ``x = q1``, ``y = A g(q2) sin(2 pi 10 q1)``, with
    ``g(q2) = max(0, 2 (q2 - 1/2))``: on the branch ``q2 <= 1/2`` it tracks ``y = 0``
    exactly; on ``q2 = 1`` it wiggles by ``A`` across the path between the integer waypoints,
    where it is exact."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    g = np.maximum(0.0, 2.0 * (Q[:, 1] - 0.5))
    return pose_xy(Q[:, 0], WIGGLE_M * g * np.sin(2 * math.pi * 10 * Q[:, 0]))


def wiggle_follow(**kw: object) -> FollowResult:
    """Two waypoints x = 0 and x = 1; IK gives the straight branch (q2 = 0, then 0.3: longer)
    and the wiggling one (q2 = 1 at both: shorter, so the end-point cost alone prefers it)."""
    table = {0.0: [[0.0, 0.0], [0.0, 1.0]], 1.0: [[1.0, 0.3], [1.0, 1.0]]}

    def ik(T: np.ndarray, rng: np.random.Generator, seed: np.ndarray | None,
           k: int) -> np.ndarray:
        rows = np.asarray(table[round(float(T[0, 3]), 6)])
        if seed is not None:  # the solution nearest the seed
            rows = rows[np.argsort(np.linalg.norm(rows - seed, axis=1))]
        return rows[:k]

    args: dict[str, object] = {"ik_fn": ik, "fk_fn": wiggle_fk, "valid_fn": lambda q, i: "",
                               "rng": np.random.default_rng(0), "k": 4,
                               "interpolation_steps": 2, "tolerance_m": 0.01}
    args.update(kw)
    return follow_path(pose_xy(np.array([0.0, 1.0]), np.zeros(2)), **args)  # type: ignore[arg-type]


def test_without_refinement_the_wiggle_between_waypoints_is_not_seen() -> None:
    res = wiggle_follow()
    assert res.ok and res.frechet_m < 1e-12
    assert res.path is not None and res.path[0, 1] == 1.0  # the wiggling branch


def test_refinement_finds_the_deviation_between_waypoints_and_avoids_it() -> None:
    res = wiggle_follow(max_sample_step=0.005)
    assert res.ok and res.frechet_m < 1e-12
    assert res.path is not None and res.path.tolist() == [[0.0, 0.0], [1.0, 0.3]]
    assert res.dense_path is not None
    assert float(np.max(np.abs(np.diff(res.dense_path, axis=0)))) <= 0.005 + 1e-12


def test_refined_frechet_error_is_the_deviation_between_waypoints() -> None:
    """With only the wiggling branch, the refined Fréchet error is the wiggle's amplitude (the
    samples at 0.005 rad hit the sine's crests at q1 = 0.025 + 0.1 j)."""
    table = {0.0: [[0.0, 1.0]], 1.0: [[1.0, 1.0]]}

    def ik(T: np.ndarray, rng: np.random.Generator, seed: object, k: int) -> np.ndarray:
        return np.asarray(table[round(float(T[0, 3]), 6)])[:k]

    res = wiggle_follow(ik_fn=ik, max_sample_step=0.005)
    assert not res.ok and "exceeds the tolerance" in res.reason
    assert res.frechet_m == pytest.approx(WIGGLE_M, abs=1e-9)
    assert res.bottleneck_m == pytest.approx(WIGGLE_M, abs=1e-9)
