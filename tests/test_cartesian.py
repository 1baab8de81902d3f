"""Straight task-space motions (tooluse.planners.cartesian) stay on their line between poses.

A synthetic two-joint "arm", pure numpy: the hand is at ``(q1, q2 - g(q1), 0)`` with
``g(x) = 200 x^2``, so every pose ``(x, 0, 0)`` has the exact IK solution ``(x, g(x))``, and the
straight joint motion between two of them sags off the line by the chord error of ``g``,
``g'' h^2 / 8 = 1.25 mm`` for poses ``h = 5 mm`` apart: exact at the poses, off between them.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tooluse.geometry.se3 import make_pose
from tooluse.planners.cartesian import (
    MAX_DEVIATION_M,
    cartesian_path,
    line_deviation,
    straight_line,
)
from tooluse.planners.space import Space


def g(x: np.ndarray | float) -> np.ndarray | float:
    return 200.0 * np.asarray(x) ** 2


def fk(Q: np.ndarray) -> np.ndarray:
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    T = np.repeat(np.eye(4)[None], len(Q), axis=0)
    T[:, 0, 3] = Q[:, 0]
    T[:, 1, 3] = Q[:, 1] - g(Q[:, 0])
    return T


def ik(T: np.ndarray, seed: np.ndarray) -> np.ndarray:
    x = float(T[0, 3])
    return np.array([x, float(g(x)) + float(T[1, 3])])


FREE = Space(np.full(2, -10.0), np.full(2, 10.0), lambda q: False)


def dense_deviation(path: np.ndarray, T0: np.ndarray, T1: np.ndarray) -> float:
    """How far the hand gets from the whole line T0 -> T1, sampled every 1e-4 rad."""
    worst = 0.0
    for a, b in itertools.pairwise(path):
        n = int(np.ceil(np.max(np.abs(b - a)) / 1e-4)) + 1
        Q = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        worst = max(worst, line_deviation(fk(Q), T0, T1))
    return worst


def test_the_hand_stays_on_its_line_between_poses() -> None:
    q0 = np.array([0.0, 0.0])
    T0, offset = make_pose([0.0, 0.0, 0.0]), np.array([0.05, 0.0, 0.0])
    poses = straight_line(T0, offset)  # 10 poses, 5 mm apart
    loose = cartesian_path(q0, poses, ik, FREE, fk, max_deviation_m=1.0)
    assert loose.ok and loose.path is not None and len(loose.path) == 11
    assert dense_deviation(loose.path, T0, poses[-1]) == pytest.approx(1.25e-3, rel=0.02)
    tight = cartesian_path(q0, poses, ik, FREE, fk)
    assert tight.ok and tight.path is not None and len(tight.path) > 11  # steps were halved
    assert dense_deviation(tight.path, T0, poses[-1]) <= MAX_DEVIATION_M
    np.testing.assert_allclose(fk(tight.path[-1])[0], poses[-1], atol=1e-12)


def test_a_motion_that_cannot_stay_on_its_line_fails_with_the_reason() -> None:
    poses = straight_line(make_pose([0.0, 0.0, 0.0]), np.array([0.05, 0.0, 0.0]))
    r = cartesian_path(np.zeros(2), poses, ik, FREE, fk, max_deviation_m=1e-9)
    assert not r.ok and "leaves its line" in r.reason
