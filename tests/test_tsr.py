"""Task Space Regions: sampling, membership, Berenson distance, projection, chains, unions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tooluse.geometry.se3 import invert, make_pose, rpy_to_matrix
from tooluse.geometry.tsr import (
    Tsr,
    displacement,
    displacement_pose,
    pose_distance,
    wrap_into,
)
from tooluse.geometry.tsr_chain import TsrChain, TsrUnion
from tooluse.spec.base import TSR, Pose

PI = math.pi


def pose(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    return make_pose(xyz, rpy_to_matrix(rpy))


def bounds(**rows: tuple[float, float]) -> np.ndarray:
    """A (6, 2) Bw, zero everywhere except the named rows."""
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    Bw = np.zeros((6, 2))
    for k, v in rows.items():
        Bw[names.index(k)] = v
    return Bw


T0 = pose((0.3, -0.1, 0.7), (0.2, -0.4, 1.1))
TWE = pose((0.0, 0.02, 0.1), (0.0, PI / 2, 0.3))
GENERAL = Tsr(
    T0,
    TWE,
    bounds(
        x=(-0.05, 0.1),
        y=(0.0, 0.02),
        z=(0.1, 0.1),
        roll=(-0.3, 0.4),
        pitch=(0.1, 0.6),
        yaw=(-PI, PI),
    ),
)
# the same with a yaw range short of a full turn (every bound can be crossed)
BOUNDED_YAW = Tsr(
    T0,
    TWE,
    bounds(x=(-0.05, 0.1), y=(0.0, 0.02), z=(0.1, 0.1), roll=(-0.3, 0.4), pitch=(0.1, 0.6),
           yaw=(-1.0, 1.2)),
)
# pitch around pi/2 with non-zero roll and yaw ranges: principal rpy of samples often lies
# outside the bounds (pitch > pi/2 is stored as pi - pitch with roll, yaw + pi)
NEAR_GIMBAL = Tsr(
    T0,
    TWE,
    bounds(x=(0.0, 0.05), roll=(0.2, 0.5), pitch=(PI / 2 - 0.2, PI / 2 + 0.2), yaw=(-0.4, 0.6)),
)


def w_frame_displacement(tsr: Tsr, T: np.ndarray) -> np.ndarray:
    return invert(tsr.T0_w) @ T @ invert(tsr.Tw_e)


# -- helpers -----------------------------------------------------------------------------------


def test_wrap_into_cases() -> None:
    assert wrap_into(-3.1, 3.0, 3.3) == pytest.approx(2 * PI - 3.1)
    assert wrap_into(0.2, -0.1, 0.1) == pytest.approx(0.2)  # nearest equivalent is 0.2 itself
    assert wrap_into(2 * PI + 0.05, -0.1, 0.1) == pytest.approx(0.05)
    assert wrap_into(-0.2, -0.1, 0.1) == pytest.approx(-0.2)
    assert wrap_into(PI - 0.01, -0.1, 0.1) == pytest.approx(PI - 0.01)  # nearer hi than lo
    assert wrap_into(PI + 0.01, -0.1, 0.1) == pytest.approx(-PI + 0.01)  # nearer lo
    np.testing.assert_allclose(
        wrap_into(np.array([-3.1, 7.0]), np.array([3.0, 0.0]), np.array([3.3, 1.0])),
        [2 * PI - 3.1, 7.0 - 2 * PI],
    )


def test_displacement_round_trip() -> None:
    d = np.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    np.testing.assert_allclose(displacement(displacement_pose(d)), d, atol=1e-12)
    np.testing.assert_allclose(displacement_pose(d), pose(d[:3], d[3:]), atol=1e-15)


# -- sampling ----------------------------------------------------------------------------------


def test_samples_lie_inside_bounds() -> None:
    rng = np.random.default_rng(0)
    tsr = BOUNDED_YAW
    d = tsr.sample_displacements(rng, 300)
    assert d.shape == (300, 6)
    assert np.all(d >= tsr.lower) and np.all(d <= tsr.upper)
    poses = tsr.sample(rng, 300)
    assert poses.shape == (300, 4, 4)
    lo, hi = tsr.lower - 1e-9, tsr.upper + 1e-9
    for T in poses:
        # pitch bounds inside (-pi/2, pi/2): the principal rpy is the sampled one
        rec = displacement(w_frame_displacement(tsr, T))
        assert np.all(rec >= lo) and np.all(rec <= hi), rec
    single = tsr.sample(rng)
    assert single.shape == (4, 4)
    np.testing.assert_allclose(single[3], [0, 0, 0, 1])


def test_pose_composes_t0w_b_twe() -> None:
    d = np.array([0.01, 0.02, 0.1, 0.3, 0.2, -0.5])
    np.testing.assert_allclose(GENERAL.pose(d), T0 @ pose(d[:3], d[3:]) @ TWE, atol=1e-14)
    chain = TsrChain.of(GENERAL)
    np.testing.assert_allclose(chain.pose(d[None]), GENERAL.pose(d), atol=1e-14)


# -- membership --------------------------------------------------------------------------------


@pytest.mark.parametrize("tsr", [GENERAL, NEAR_GIMBAL], ids=["general", "near_gimbal"])
def test_contains_samples_and_distance_zero(tsr: Tsr) -> None:
    rng = np.random.default_rng(1)
    for T in tsr.sample(rng, 200):
        assert tsr.contains(T)
        assert tsr.distance(T) < 1e-9


@pytest.mark.parametrize("pitch", [PI / 2, -PI / 2])
def test_exact_gimbal_samples_are_members(pitch: float) -> None:
    # every sample has pitch exactly +-pi/2: matrix_to_rpy puts roll and yaw together in yaw
    # with roll 0, which lies outside the roll bounds
    tsr = Tsr(T0, np.eye(4), bounds(roll=(0.2, 0.5), pitch=(pitch, pitch), yaw=(-0.4, 0.6)))
    rng = np.random.default_rng(2)
    for T in tsr.sample(rng, 100):
        assert tsr.contains(T)
        assert tsr.distance(T) < 1e-9
    # a pose at the gimbal whose roll - yaw (or roll + yaw) combination is out of reach
    combo = 0.5 - (-0.4) if pitch > 0 else 0.5 + 0.6  # extreme reachable value
    outside = T0 @ pose((0, 0, 0), (combo + 0.1, pitch, 0.0))
    assert not tsr.contains(outside)
    assert tsr.distance(outside) == pytest.approx(0.1, abs=1e-6)


def _move_outside(tsr: Tsr, d: np.ndarray, row: int, step: float) -> np.ndarray:
    d = d.copy()
    d[row] = tsr.upper[row] + step
    return tsr.pose(d)


@pytest.mark.parametrize("row", range(6))
def test_contains_false_beyond_a_bound(row: int) -> None:
    tsr = BOUNDED_YAW
    rng = np.random.default_rng(3)
    step = 0.01 if row < 3 else 0.05
    for _ in range(20):
        d = tsr.sample_displacements(rng)
        T = _move_outside(tsr, d, row, step)
        assert not tsr.contains(T)
        assert tsr.distance(T) == pytest.approx(step, rel=1e-6)
        assert not TsrChain.of(tsr).contains(T)


def test_contains_false_beyond_lower_bound_near_gimbal() -> None:
    rng = np.random.default_rng(4)
    for row, step in ((0, 0.01), (3, 0.05), (4, 0.05), (5, 0.05)):
        d = NEAR_GIMBAL.sample_displacements(rng)
        d[row] = NEAR_GIMBAL.lower[row] - step
        T = NEAR_GIMBAL.pose(d)
        assert not NEAR_GIMBAL.contains(T)
        assert NEAR_GIMBAL.distance(T) > 0.005


def test_angle_wrap_membership() -> None:
    tsr = Tsr.from_bounds(bounds(yaw=(3.0, 3.3)))
    assert tsr.contains(pose(rpy=(0, 0, -3.1)))
    assert tsr.distance(pose(rpy=(0, 0, -3.1))) < 1e-12
    assert tsr.contains(pose(rpy=(0, 0, 3.25)))
    assert not tsr.contains(pose(rpy=(0, 0, -2.9)))  # 3.383: 0.083 above the upper bound
    assert tsr.distance(pose(rpy=(0, 0, -2.9))) == pytest.approx(2 * PI - 2.9 - 3.3)
    # bounds straddling +-pi
    tsr = Tsr.from_bounds(bounds(roll=(PI - 0.1, PI + 0.1)))
    assert tsr.contains(pose(rpy=(-PI + 0.05, 0, 0)))
    assert not tsr.contains(pose(rpy=(-PI + 0.2, 0, 0)))


# -- distance ----------------------------------------------------------------------------------


def test_distance_hand_worked() -> None:
    tsr_x = Tsr.from_bounds(bounds(x=(0.0, 0.1)))
    assert tsr_x.distance(pose((0.3, 0, 0))) == pytest.approx(0.2)
    tsr_yaw = Tsr.from_bounds(bounds(yaw=(-0.1, 0.1)))
    assert tsr_yaw.distance(pose(rpy=(0, 0, 0.5))) == pytest.approx(0.4)
    # both at once: sqrt(0.2^2 + 0.4^2), and with weights (2 per m, 0.5 per rad)
    tsr = Tsr.from_bounds(bounds(x=(0.0, 0.1), yaw=(-0.1, 0.1)))
    T = pose((0.3, 0, 0), (0, 0, 0.5))
    assert tsr.distance(T) == pytest.approx(math.hypot(0.2, 0.4))
    assert tsr.distance(T, weights=(2.0, 0.5)) == pytest.approx(math.hypot(0.4, 0.2))
    # frames: the same TSR moved by T0_w and with an end offset Tw_e measures the same
    moved = Tsr(T0, TWE, tsr.Bw)
    assert moved.distance(T0 @ T @ TWE) == pytest.approx(math.hypot(0.2, 0.4))


def test_distance_nonnegative_and_consistent_with_project() -> None:
    rng = np.random.default_rng(5)
    twe_rot_only = make_pose((0, 0, 0), TWE[:3, :3])
    for tsr in (GENERAL, NEAR_GIMBAL, Tsr(T0, twe_rot_only, GENERAL.Bw)):
        for _ in range(100):
            T = make_pose(
                rng.normal(scale=0.5, size=3) + T0[:3, 3], rpy_to_matrix(rng.uniform(-PI, PI, 3))
            )
            for w in ((1.0, 1.0), (3.0, 0.5)):
                dist = tsr.distance(T, w)
                assert dist >= 0.0
                P = tsr.project(T, w)
                assert tsr.contains(P, 1e-9, 1e-9)
                # measured at the w origin carried with e (e origin when Tw_e has no offset)
                Ti = invert(tsr.Tw_e)
                assert dist == pytest.approx(pose_distance(T @ Ti, P @ Ti, w), abs=1e-9)
                if not tsr.Tw_e[:3, 3].any():
                    assert dist == pytest.approx(pose_distance(T, P, w), abs=1e-9)
                assert tsr.distance(P, w) < 1e-9


# -- chains ------------------------------------------------------------------------------------

# rotation about a nail axis (z), then an offset: a tool head 0.1-0.15 m out, flipped, tilted
NAIL = Tsr.from_bounds(bounds(yaw=(-PI, PI)))
OFFSET = Tsr(
    pose((0.1, 0, 0)),
    pose((0, 0, 0.05), (PI, 0, 0)),
    bounds(x=(0.0, 0.05), z=(-0.01, 0.01), pitch=(-0.2, 0.2)),
)
CHAIN = TsrChain.of(NAIL, OFFSET)


def test_chain_pose_composes_links() -> None:
    rng = np.random.default_rng(6)
    d = CHAIN.sample_displacements(rng, 10)
    assert d.shape == (10, 2, 6)
    poses = CHAIN.pose(d)
    for di, P in zip(d, poses, strict=True):
        np.testing.assert_allclose(P, NAIL.pose(di[0]) @ OFFSET.pose(di[1]), atol=1e-14)
    assert CHAIN.sample(rng).shape == (4, 4)


def test_chain_samples_are_contained() -> None:
    rng = np.random.default_rng(7)
    for T in CHAIN.sample(rng, 30):
        assert CHAIN.distance(T) < 1e-6
        assert CHAIN.contains(T)


def test_chain_far_pose_has_positive_distance() -> None:
    far = pose((0.5, 0.5, 0.3), (0.3, 0.2, 0.1))
    dist = CHAIN.distance(far)
    assert dist > 0.1
    assert not CHAIN.contains(far)
    # a member found by closest achieves the reported distance, no sample does much better
    d, dist2 = CHAIN.closest(far)
    assert dist2 == pytest.approx(dist)
    assert np.all(d >= CHAIN.lower - 1e-12) and np.all(d <= CHAIN.upper + 1e-12)
    Ti = invert(OFFSET.Tw_e)
    assert pose_distance(far @ Ti, CHAIN.pose(d) @ Ti) == pytest.approx(dist, abs=1e-9)
    rng = np.random.default_rng(8)
    sampled = min(pose_distance(far @ Ti, S @ Ti) for S in CHAIN.sample(rng, 2000))
    assert dist <= sampled + 1e-6
    # just outside the reach (radius 0.15 m from the axis) is not contained either
    near = CHAIN.pose(np.array([[0, 0, 0, 0, 0, 0.7], [0.05, 0, 0, 0, 0, 0]]))
    outside = near.copy()
    outside[:3, 3] += 0.01 * np.array([math.cos(0.7), math.sin(0.7), 0.0])
    assert CHAIN.contains(near)
    assert not CHAIN.contains(outside)
    assert CHAIN.distance(outside) == pytest.approx(0.01, abs=1e-6)


def test_chain_of_one_is_the_closed_form() -> None:
    chain = TsrChain.of(GENERAL)
    rng = np.random.default_rng(9)
    for _ in range(20):
        T = make_pose(rng.normal(size=3), rpy_to_matrix(rng.uniform(-PI, PI, 3)))
        assert chain.distance(T) == GENERAL.distance(T)
        assert chain.contains(T) == GENERAL.contains(T)


# -- unions ------------------------------------------------------------------------------------


def _faces() -> list[Tsr]:
    # grasps along each of three faces of a handle: different slide lengths and roll ranges
    return [
        Tsr(pose((0, 0, 0.02)), np.eye(4), bounds(x=(-0.05, 0.05))),
        Tsr(
            pose((0, 0.02, 0), (-PI / 2, 0, 0)), np.eye(4), bounds(x=(-0.05, 0.05), roll=(0.0, 0.5))
        ),
        Tsr(pose((0, 0, -0.02), (PI, 0, 0)), np.eye(4), bounds(x=(-0.02, 0.02))),
    ]


@pytest.mark.parametrize("weights", [None, "volume", (1.0, 2.0, 5.0)])
def test_union_sampling_frequencies(weights) -> None:
    union = TsrUnion(_faces(), names=["top", "side", "bottom"], weights=weights)
    if weights is None:
        expected = np.full(3, 1 / 3)
    elif weights == "volume":
        v = np.array([0.1, 0.1 * 0.5, 0.04])
        expected = v / v.sum()
    else:
        expected = np.array(weights) / sum(weights)
    np.testing.assert_allclose(union.probabilities, expected)
    n = 4000
    rng = np.random.default_rng(10)
    idx, poses = union.sample_many(rng, n)
    assert idx.shape == (n,) and poses.shape == (n, 4, 4)
    counts = np.bincount(idx, minlength=3)
    sigma = np.sqrt(n * expected * (1 - expected))
    assert np.all(np.abs(counts - n * expected) <= 3 * sigma), (counts, n * expected)
    for i, T in zip(idx[:60], poses[:60], strict=True):
        assert union.chains[i].contains(T)
        assert union.contains(T)
        assert union.closest(T)[1] < 1e-9
    i, T = union.sample(rng)
    assert union.chains[i].contains(T)
    assert union.index("side") == 1


def test_union_distance_is_min_over_members() -> None:
    union = TsrUnion(_faces())
    T = pose((0.2, 0.0, 0.02))  # 0.15 beyond the top face's slide
    assert union.distance(T) == pytest.approx(0.15)
    assert union.closest(T)[0] == 0
    assert not union.contains(T)


# -- spec bridge -------------------------------------------------------------------------------


def test_spec_tsr_to_geometry_matches_formula() -> None:
    spec = TSR(
        T0_w=Pose(xyz=(0.1, 0.2, 0.3), rpy=(0.1, -0.2, 0.3)),
        Tw_e=Pose(xyz=(0.0, 0.0, 0.05), quat_xyzw=(0.0, 0.0, 0.3826834, 0.9238795)),
        Bw=((-0.01, 0.01), (0.0, 0.0), (0.0, 0.02), (0.0, 0.0), (-0.1, 0.1), (-PI, PI)),
    )
    tsr = spec.to_geometry()
    assert isinstance(tsr, Tsr)
    np.testing.assert_allclose(tsr.T0_w, spec.T0_w.matrix())
    np.testing.assert_allclose(tsr.Bw, np.array(spec.Bw))
    rng = np.random.default_rng(11)
    d = tsr.sample_displacements(rng, 50)
    expected = np.array(
        [spec.T0_w.matrix() @ pose(di[:3], di[3:]) @ spec.Tw_e.matrix() for di in d]
    )
    np.testing.assert_allclose(tsr.pose(d), expected, atol=1e-14)
    rng_a, rng_b = np.random.default_rng(12), np.random.default_rng(12)
    S = tsr.sample(rng_a, 5)
    dd = rng_b.uniform(tsr.lower, tsr.upper, size=(5, 6))
    np.testing.assert_allclose(
        S,
        [spec.T0_w.matrix() @ pose(x[:3], x[3:]) @ spec.Tw_e.matrix() for x in dd],
        atol=1e-14,
    )
    assert all(tsr.contains(T) for T in S)


# -- validation --------------------------------------------------------------------------------


def test_invalid_inputs_raise() -> None:
    with pytest.raises(ValueError, match="lower <= upper"):
        Tsr.from_bounds(bounds(pitch=(0.2, 0.1)))
    with pytest.raises(ValueError, match=r"\(6, 2\)"):
        Tsr.from_bounds(np.zeros((5, 2)))
    with pytest.raises(ValueError, match=r"\(6, 2\)"):
        Tsr.from_bounds(np.zeros((6, 3)))
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        Tsr(np.eye(3), np.eye(4), np.zeros((6, 2)))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(ValueError, match="rotation"):
        Tsr(bad, np.eye(4), np.zeros((6, 2)))
    with pytest.raises(ValueError):
        TsrChain(())
    with pytest.raises(ValueError):
        TsrUnion(_faces(), weights=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError):
        TsrUnion(_faces(), names=["a", "a", "b"])
    with pytest.raises(ValueError):
        GENERAL.distance(np.eye(4), weights=(1.0,))
