"""The execution's timing law (tooluse/model/timing.py), pure numpy: stops where the path
turns, blends through the straighter waypoints with a continuous velocity, and the
accelerations the torque check keeps in reserve bound the ones it asks."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tooluse.model.timing import (
    ACCEL_RAD_S2,
    CORNER_COS,
    SPEED_RAD_S,
    blend_deviation,
    peak_motions,
    segment_motions,
    timed,
)

DT = 1e-4


def _gentle(rng: np.random.Generator, m: int = 12, n: int = 7, step: float = 0.02,
            turn_deg: float = 2.0) -> np.ndarray:
    """A polyline of ``m`` waypoints whose direction turns by about ``turn_deg`` (< 3°) at
    each: a straight motion's many short edges."""
    d = rng.normal(size=n)
    d /= np.linalg.norm(d)
    Q = [rng.normal(0, 0.5, size=n)]
    for _ in range(m - 1):
        Q.append(Q[-1] + step * rng.uniform(0.5, 1.5) * d)
        kick = rng.normal(size=n)
        kick -= kick @ d * d
        d = d + np.radians(turn_deg) * kick / np.linalg.norm(kick)
        d /= np.linalg.norm(d)
    return np.array(Q)


def _sampled(Q: np.ndarray, speed: float = SPEED_RAD_S) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    """The timing law sampled every DT: times, positions, velocities."""
    T, at = timed(Q, speed)
    t = np.arange(0.0, T, DT)
    q, qd = zip(*(at(x) for x in t), strict=True)
    return t, np.array(q), np.array(qd)


def test_the_velocity_is_continuous_through_flowed_waypoints_and_no_joint_is_too_fast() -> None:
    rng = np.random.default_rng(0)
    Q = _gentle(rng)
    u = np.diff(Q, axis=0)
    u /= np.linalg.norm(u, axis=1)[:, None]
    assert np.all(np.einsum("ij,ij->i", u[:-1], u[1:]) > CORNER_COS)  # every waypoint flows
    t, q, qd = _sampled(Q)
    assert np.abs(qd).max() <= SPEED_RAD_S + 1e-9
    jumps = np.abs(np.diff(qd, axis=0)).max()
    # a step of DT at the largest acceleration a blend asks (tangential plus turning)
    assert jumps <= 2 * ACCEL_RAD_S2 * DT * 1.01
    # the velocity is the derivative of the position (not a separate guess)
    np.testing.assert_allclose(np.diff(q, axis=0) / DT, 0.5 * (qd[1:] + qd[:-1]), atol=2e-4)
    assert np.allclose(q[0], Q[0]) and np.allclose(timed(Q, SPEED_RAD_S)[1](t[-1] + 1)[0], Q[-1])


def test_the_motion_leaves_the_polyline_by_at_most_the_blend_deviation() -> None:
    rng = np.random.default_rng(1)
    Q = _gentle(rng)
    _, q, _ = _sampled(Q)
    dev = blend_deviation(Q)
    assert 0 < dev < 1e-4  # a few 1e-5 rad at the default speed
    # distance (max-norm) of each sample to the nearest waypoint's two segments
    far = 0.0
    for x in q[:: 20]:
        best = np.inf
        for a, b in itertools.pairwise(Q):
            ab = b - a
            lam = np.clip((x - a) @ ab / (ab @ ab), 0, 1)
            best = min(best, np.abs(x - a - lam * ab).max())
        far = max(far, best)
    assert far <= dev * 1.05 + 1e-12
    # at each flowed waypoint the motion passes within the deviation of it
    for w in Q[1:-1]:
        assert np.abs(q - w).max(axis=1).min() <= dev * 1.05 + 1e-6


def test_a_turn_over_three_degrees_stops_the_motion_there() -> None:
    Q = np.array([[0.0, 0.0], [0.2, 0.0], [0.4, 0.03]])  # turns by 8.5 degrees at the middle
    T, at = timed(Q, SPEED_RAD_S)
    t = np.arange(0.0, T, DT)
    q, qd = map(np.array, zip(*(at(x) for x in t), strict=True))
    k = np.argmin(np.abs(q - Q[1]).max(axis=1))
    assert np.abs(q[k] - Q[1]).max() < 1e-6 and np.abs(qd[k]).max() < 2 * ACCEL_RAD_S2 * DT
    assert blend_deviation(Q) == 0.0


@pytest.mark.parametrize("seed", range(4))
def test_the_reserved_motions_bound_every_inertial_torque_the_law_asks(seed: int) -> None:
    """For any inertia M and velocity-product form h(qd) (each joint's a quadratic form in
    qd), each joint's |M qdd + h(qd)| along the timed motion (finite differences) is at most
    the largest over the ten pairs ``peak_motions`` gives at the nearest waypoint (the bound
    the torque check's margin uses; without the four straight-cruise pairs 13 of these 20
    cases escape it), and each joint's speed at most the largest its pairs list there."""
    rng = np.random.default_rng(seed)
    Q = _gentle(rng, m=8, step=0.01 if seed % 2 else 0.03, turn_deg=1.0 + seed * 0.5)
    acc, vel = peak_motions(Q)
    assert acc.shape == vel.shape == (len(Q), 10, Q.shape[1])
    assert np.allclose(np.abs(vel[1:-1, 2:]).max(axis=2), SPEED_RAD_S)  # cruising, either side
    assert np.all(vel[:, :2] == 0)  # starting or stopping
    _t, q, qd = _sampled(Q)
    qdd = np.diff(qd, axis=0) / DT
    mid, qd_mid = 0.5 * (q[1:] + q[:-1]), 0.5 * (qd[1:] + qd[:-1])
    near = np.abs(mid[:, None, :] - Q[None]).max(axis=2).argmin(axis=1)
    assert np.all(np.abs(qd_mid) <= np.abs(vel).max(axis=1)[near] + 1e-9)
    for _ in range(5):
        A = rng.normal(size=(7, 7))
        M = A @ A.T + 0.1 * np.eye(7)
        G = rng.normal(size=(7, 7, 7)) * 3.0
        G = G + np.swapaxes(G, 1, 2)  # h_i(qd) = qd^T G_i qd

        def torque(a: np.ndarray, v: np.ndarray, G=G, M=M) -> np.ndarray:
            return a @ M.T + np.einsum("...j,ijk,...k->...i", v, G, v)

        bound = np.abs(torque(acc, vel)).max(axis=1)  # (m, n)
        asked = np.abs(torque(qdd, qd_mid))
        assert np.all(asked <= bound[near] * (1 + 1e-3) + 1e-6)


def test_a_duplicate_waypoint_gets_the_accelerations_of_the_one_it_repeats() -> None:
    Q = np.array([[0.0, 0.0], [0.1, 0.001], [0.1, 0.001], [0.2, 0.0]])
    acc, vel = peak_motions(Q)
    np.testing.assert_array_equal(acc[2], acc[1])
    np.testing.assert_array_equal(vel[2], vel[1])
    turn = acc[1, 2] - acc[1, 0]  # the middle flows: its turning acceleration is there
    assert np.abs(turn).max() > 0 and np.allclose(acc[1, 3] + acc[1, 0], turn)


def test_a_segments_motions_are_its_own_direction_at_the_limits() -> None:
    Q = np.array([[0.0, 0.0, 0.0], [0.2, -0.1, 0.05], [0.2, -0.1, 0.05]])
    acc, vel = segment_motions(Q)
    d = np.array([1.0, -0.5, 0.25])
    np.testing.assert_allclose(acc[0], [ACCEL_RAD_S2 * d, ACCEL_RAD_S2 * d, -ACCEL_RAD_S2 * d])
    np.testing.assert_allclose(vel[0], [0 * d, SPEED_RAD_S * d, SPEED_RAD_S * d])
    assert np.all(acc[1] == 0) and np.all(vel[1] == 0)  # a segment of no length
