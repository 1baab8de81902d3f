"""IK solvers: correctness of every returned solution, success rates on random reachable
targets, distinct solutions, seeding, failure as a value, the registry.

Targets are FK poses of configurations drawn uniformly inside the joint limits (so each has a
solution). Success thresholds are the rates measured with these seeds minus a safety margin:
analytic 100 % measured (required: all), dls 100 % measured on 300 targets (required: 90 %),
pybullet 65-70 % measured (required: 40 % of 50 targets; PyBullet's null-space IK often ends
outside the limits or centimetres off, hence the wide margin).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tooluse.errors import ToolUseError
from tooluse.geometry.se3 import axis_angle_to_matrix, make_pose, rpy_to_matrix
from tooluse.spec.urdf import read_urdf, resolve_urdf_path
from tooluse.world.ik import IK_SOLVERS, make_ik_solver
from tooluse.world.ik.analytic_panda import AnalyticPandaIK
from tooluse.world.ik.base import (
    DISTINCT_TOL_RAD,
    ORIENTATION_TOL_RAD,
    POSITION_TOL_M,
    IKResult,
    IKSolver,
    pose_error,
    pose_errors,
)
from tooluse.world.ik.dls import DLSIK, JointChain, _PublicChain, make_chain
from tooluse.world.kinematics import KinematicModel

ROOT = Path(__file__).resolve().parents[1]
PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
FINGERS = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}


@pytest.fixture(scope="module")
def world():
    from tooluse.spec import load_task
    from tooluse.world import World

    w = World(load_task(ROOT / "specs" / "hammer_pulling.yaml"))
    yield w
    w.close()


@pytest.fixture(scope="module")
def panda() -> KinematicModel:
    urdf = read_urdf(resolve_urdf_path("pybullet_data:franka_panda/panda.urdf", ROOT))
    return KinematicModel(urdf, PANDA_JOINTS, fixed_positions=FINGERS)


@pytest.fixture(scope="module")
def iiwa() -> KinematicModel:
    urdf = read_urdf(resolve_urdf_path("pybullet_data:kuka_iiwa/model.urdf", ROOT))
    return KinematicModel(urdf, [f"lbr_iiwa_joint_{i}" for i in range(1, 8)])


def targets(model: KinematicModel, link: str, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    q = np.random.default_rng(seed).uniform(model.lower, model.upper, size=(n, model.n))
    return q, model.fk(q, link)


def assert_valid(model: KinematicModel, link: str, result: IKResult, T: np.ndarray) -> None:
    """Every solution inside the limits, at the target within tolerance, pairwise distinct."""
    assert isinstance(result, IKResult)
    Q = result.solutions
    assert Q.ndim == 2 and Q.shape[1] == model.n
    assert result.ok == (len(Q) > 0)
    assert (result.reason == "") == result.ok
    if not len(Q):
        return
    assert model.within_limits(Q).all()
    pos, ang = pose_errors(model.fk(Q, link), T)
    assert pos.max() <= POSITION_TOL_M
    assert ang.max() <= ORIENTATION_TOL_RAD
    for i in range(len(Q)):
        for j in range(i):
            assert np.abs(Q[i] - Q[j]).max() > DISTINCT_TOL_RAD


# -- base ------------------------------------------------------------------------------------


def test_pose_error() -> None:
    T = make_pose([0.1, 0.2, 0.3], rpy_to_matrix([0.2, -0.4, 1.0]))
    assert pose_error(T, T) == pytest.approx((0.0, 0.0), abs=1e-12)
    T2 = T @ make_pose([0.0, 0.0, 0.05], axis_angle_to_matrix([1.0, 2.0, -0.5], 0.3))
    pos, ang = pose_error(T, T2)
    assert pos == pytest.approx(0.05)
    assert ang == pytest.approx(0.3)
    assert pose_error(T, T @ make_pose(R=axis_angle_to_matrix([0, 1, 0], np.pi - 1e-9)))[1] == \
        pytest.approx(np.pi)


# -- registry --------------------------------------------------------------------------------


def test_registry_names_and_errors(panda: KinematicModel) -> None:
    assert set(IK_SOLVERS) == {"analytic", "dls", "fast", "pybullet"}
    with pytest.raises(ToolUseError, match="unknown IK solver 'x'; valid: analytic, dls, fast, "
                                           "pybullet"):
        make_ik_solver("x", model=panda, link="panda_grasptarget")
    with pytest.raises(ToolUseError, match="needs a World"):
        make_ik_solver("pybullet", model=panda, link="panda_grasptarget")
    fast = make_ik_solver("fast", model=panda, link="panda_grasptarget")
    assert isinstance(fast, AnalyticPandaIK)
    assert isinstance(fast, IKSolver)
    with pytest.raises(ToolUseError, match="unknown link"):
        make_ik_solver("analytic", model=panda, link="nope")


def test_analytic_refuses_other_robots(iiwa: KinematicModel) -> None:
    with pytest.raises(ToolUseError, match=r"do not match the Panda structure.*joint 2's origin"):
        make_ik_solver("analytic", model=iiwa, link="lbr_iiwa_link_7")
    fast = make_ik_solver("fast", model=iiwa, link="lbr_iiwa_link_7")
    assert fast.name == "dls"


# -- analytic ----------------------------------------------------------------------------


def test_analytic_constants_come_from_the_urdf(panda: KinematicModel) -> None:
    g = AnalyticPandaIK(panda, "panda_grasptarget").geometry
    assert (g.d1, g.d3, g.d5) == pytest.approx((0.333, 0.316, 0.384), abs=1e-12)
    assert (g.a4, g.a5, g.a7) == pytest.approx((0.0825, -0.0825, 0.088), abs=1e-12)
    assert g.flange_to_ee_m == pytest.approx(0.107 + 0.105, abs=1e-12)
    hand = axis_angle_to_matrix([0, 0, 1], -np.pi / 4)
    assert g.T_7_ee[:3, :3] == pytest.approx(hand, abs=1e-9)
    g8 = AnalyticPandaIK(panda, "panda_link8").geometry
    assert g8.T_7_ee == pytest.approx(make_pose([0, 0, 0.107]), abs=1e-12)


def test_analytic_solves_every_reachable_target(panda: KinematicModel) -> None:
    link = "panda_grasptarget"
    ik = make_ik_solver("analytic", model=panda, link=link)
    rng = np.random.default_rng(1)
    _, Ts = targets(panda, link, 200, seed=2)
    for T in Ts:
        result = ik.solve(T, rng)
        assert result.ok, result.reason
        assert len(result.solutions) == 1
        assert_valid(panda, link, result, T)


def test_analytic_many_distinct_solutions(panda: KinematicModel) -> None:
    link = "panda_grasptarget"
    ik = make_ik_solver("analytic", model=panda, link=link)
    rng = np.random.default_rng(3)
    _, Ts = targets(panda, link, 40, seed=4)
    counts = []
    for T in Ts:
        result = ik.solve(T, rng, max_solutions=8)
        assert_valid(panda, link, result, T)
        assert len(result.solutions) <= 8
        counts.append(len(result.solutions))
    assert np.mean(np.array(counts) > 1) >= 0.9  # measured: all 40 have 8


def test_analytic_seed_is_found_first(panda: KinematicModel) -> None:
    link = "panda_grasptarget"
    ik = make_ik_solver("analytic", model=panda, link=link)
    rng = np.random.default_rng(5)
    qs, Ts = targets(panda, link, 50, seed=6)
    for q, T in zip(qs, Ts, strict=True):
        result = ik.solve(T, rng, seed=q, max_solutions=4)
        assert_valid(panda, link, result, T)
        assert np.abs(result.solutions[0] - q).max() < 1e-6
        d = np.linalg.norm(result.solutions - q, axis=1)
        assert np.all(np.diff(d) >= 0)  # ordered by distance to the seed


def test_analytic_singular_and_offset_base(panda: KinematicModel) -> None:
    link = "panda_grasptarget"
    ik = make_ik_solver("analytic", model=panda, link=link)
    rng = np.random.default_rng(7)
    for q in ([0.3, 0.0, 0.5, -1.5, 0.2, 1.5, 0.1],  # q2 = 0: joints 1 and 3 aligned
              [0.0, 0.0, 0.0, -0.3, 0.0, 0.4, 0.0],  # wrist centre on the base z axis
              [0.0, 0.0, 0.0, -1e-3, 0.0, 0.0, 0.0]):  # almost stretched
        T = panda.fk(np.array(q), link)
        for seed in (np.array(q), None):
            result = ik.solve(T, rng, seed=seed, max_solutions=3)
            assert result.ok, result.reason
            assert_valid(panda, link, result, T)
    urdf = read_urdf(resolve_urdf_path("pybullet_data:franka_panda/panda.urdf", ROOT))
    moved = KinematicModel(urdf, PANDA_JOINTS, base_pose=make_pose(
        [0.4, -0.2, 0.1], rpy_to_matrix([0.1, -0.2, 0.7])), fixed_positions=FINGERS)
    ik2 = make_ik_solver("analytic", model=moved, link="panda_hand")
    _, Ts = targets(moved, "panda_hand", 30, seed=8)
    for T in Ts:
        result = ik2.solve(T, rng)
        assert result.ok, result.reason
        assert_valid(moved, "panda_hand", result, T)


def test_analytic_polishes_near_misses(panda: KinematicModel) -> None:
    link = "panda_grasptarget"
    ik = AnalyticPandaIK(panda, link)
    q = np.array([[0.2, -0.4, 0.3, -2.0, 0.1, 1.6, 0.4]])
    T = panda.fk(q[0], link)
    off = q + 2e-3  # ~1 mm and ~5 mrad off: outside the tolerance, inside the Newton basin
    assert pose_error(panda.fk(off[0], link), T)[0] > POSITION_TOL_M
    fixed = ik._verify(off, T)
    assert len(fixed) == 1
    assert pose_error(panda.fk(fixed[0], link), T)[0] <= POSITION_TOL_M
    assert len(ik._verify(q + 0.3, T)) == 0  # far misses are dropped, not polished


def test_analytic_is_deterministic_given_the_rng(panda: KinematicModel) -> None:
    ik = make_ik_solver("analytic", model=panda, link="panda_grasptarget")
    _, Ts = targets(panda, "panda_grasptarget", 5, seed=9)
    a = [ik.solve(T, np.random.default_rng(0), max_solutions=3).solutions for T in Ts]
    b = [ik.solve(T, np.random.default_rng(0), max_solutions=3).solutions for T in Ts]
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


# -- failure as a value ------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["analytic", "dls", "pybullet"])
def test_unreachable_target_is_a_reason(name: str, world) -> None:
    km, link = world.kinematics, world.ee_link
    ik = make_ik_solver(name, model=km, link=link, world=world)
    T = make_pose([2.0, 0.0, 0.5])
    result = ik.solve(T, np.random.default_rng(0))
    assert not result.ok
    assert result.solutions.shape == (0, km.n)
    assert "reach" in result.reason
    bad = ik.solve(np.eye(3), np.random.default_rng(0))
    assert not bad.ok and "4x4" in bad.reason


def test_analytic_unreachable_reason_says_how_far(panda: KinematicModel) -> None:
    ik = make_ik_solver("analytic", model=panda, link="panda_grasptarget")
    result = ik.solve(make_pose([2.0, 0.0, 0.5]), np.random.default_rng(0))
    assert result.reason.startswith("target out of reach: wrist centre")
    assert result.evaluations == 0


# -- dls ---------------------------------------------------------------------------------------


def test_dls_success_and_validity(panda: KinematicModel) -> None:
    link = "panda_grasptarget"
    ik = make_ik_solver("dls", model=panda, link=link)
    rng = np.random.default_rng(10)
    qs, Ts = targets(panda, link, 60, seed=11)
    solved = 0
    for T in Ts:
        result = ik.solve(T, rng)
        assert_valid(panda, link, result, T)
        solved += result.ok
    assert solved / len(Ts) >= 0.9
    result = ik.solve(Ts[0], rng, seed=qs[0], max_solutions=3)
    assert_valid(panda, link, result, Ts[0])
    assert np.abs(result.solutions[0] - qs[0]).max() < 1e-3  # the seed converges in place
    assert len(result.solutions) >= 2


def test_dls_is_generic(iiwa: KinematicModel) -> None:
    link = "lbr_iiwa_link_7"
    ik = make_ik_solver("dls", model=iiwa, link=link)
    rng = np.random.default_rng(12)
    _, Ts = targets(iiwa, link, 20, seed=13)
    solved = 0
    for T in Ts:
        result = ik.solve(T, rng)
        assert_valid(iiwa, link, result, T)
        solved += result.ok
    assert solved >= 18


def test_dls_chain_matches_the_model_and_falls_back(panda: KinematicModel) -> None:
    link = "panda_grasptarget"
    chain = make_chain(panda, link)
    assert isinstance(chain, JointChain)
    q = np.random.default_rng(16).uniform(panda.lower, panda.upper, size=(5, 7))
    E, J = chain.fk_jacobian(q)
    assert pytest.approx(panda.fk(q, link), abs=1e-12) == E
    assert pytest.approx(panda.jacobian(q, link), abs=1e-12) == J
    ik = DLSIK(panda, link)
    ik._chain = _PublicChain(panda, link)  # the path taken if the model's internals change
    T = panda.fk(q[0], link)
    result = ik.solve(T, np.random.default_rng(17))
    assert result.ok
    assert_valid(panda, link, result, T)


# -- pybullet ----------------------------------------------------------------------------------


def test_pybullet_baseline(world) -> None:
    km, link = world.kinematics, world.ee_link
    ik = make_ik_solver("pybullet", model=km, link=link, world=world)
    q0 = np.array([0.1, -0.6, 0.2, -2.2, 0.1, 1.7, 0.6])
    world.set_configuration(q0)
    c = world.client
    state0 = [c.getJointState(world.robot_id, j)[0] for j in range(c.getNumJoints(world.robot_id))]
    rng = np.random.default_rng(14)
    _, Ts = targets(km, link, 50, seed=15)
    solved = 0
    for T in Ts:
        result = ik.solve(T, rng)
        assert_valid(km, link, result, T)
        solved += result.ok
    assert solved / len(Ts) >= 0.4
    assert np.array_equal(world.q, q0)
    state = [c.getJointState(world.robot_id, j)[0] for j in range(c.getNumJoints(world.robot_id))]
    assert state == pytest.approx(state0, abs=1e-12)
