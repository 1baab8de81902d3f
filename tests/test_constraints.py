"""Grasp constraints C0-C3 (thesis §4.1-4.3, Table 6.1): hand-worked values, the built-in
tasks, and the C2 torques against PyBullet's dynamics with the force applied in simulation."""

from __future__ import annotations

import json
from collections.abc import Iterator
from types import SimpleNamespace

import numpy as np
import pytest

from tooluse.constraints.action import ActionProblem
from tooluse.constraints.feasibility import c1_kinematic, c2_force, for_any_tool_pose
from tooluse.constraints.reachability import c3_reachable
from tooluse.constraints.stability import c0_stable, limit_surface_value
from tooluse.constraints.verdict import Verdict
from tooluse.constraints.wrench import motor_torques
from tooluse.engine.samplers import Grasp, grasp_set, sample_tool_start
from tooluse.spec import load_task
from tooluse.spec.resolve import LoadedTask
from tooluse.world import World
from tooluse.world.ik import make_ik_solver
from tooluse.world.ik.base import IKResult

from .conftest import SPECS

MU, N, R = 0.5, 70.0, 0.01


def _loaded(task: str) -> LoadedTask:
    return load_task(SPECS / f"{task}.yaml")


@pytest.fixture(scope="module")
def knife() -> Iterator[tuple[LoadedTask, World]]:
    loaded = _loaded("knife_cutting")
    w = World(loaded)
    yield loaded, w
    w.close()


def _grasp(loaded: LoadedTask, family: str, rng: np.random.Generator) -> Grasp:
    union = grasp_set(loaded)
    i = union.names.index(family)
    return Grasp(family, loaded.tool.handle.pose.matrix() @ union.chains[i].sample(rng))


def _wrench(fx: float = 0.0, fy: float = 0.0, fz: float = 0.0, mx: float = 0.0,
            my: float = 0.0, mz: float = 0.0) -> np.ndarray:
    return np.array([fx, fy, fz, mx, my, mz])


# -- C0: the limit surface by hand -------------------------------------------------------------

def test_limit_surface_tangential_force() -> None:
    cap = MU * N
    assert limit_surface_value(_wrench(fx=0.9 * cap), N, MU, R, "one_pad") == \
        pytest.approx(0.81)
    assert limit_surface_value(_wrench(fx=1.1 * cap), N, MU, R, "one_pad") == \
        pytest.approx(1.21)
    assert limit_surface_value(_wrench(fz=0.9 * cap), N, MU, R, "one_pad") == \
        pytest.approx(0.81)
    # both tangential components add in the ellipsoid
    both = limit_surface_value(_wrench(fx=0.6 * cap, fz=0.6 * cap), N, MU, R, "one_pad")
    assert both == pytest.approx(0.72)


def test_limit_surface_torsion_and_ignored_components() -> None:
    cap_m = 0.6 * R * MU * N  # 0.21 N·m
    assert limit_surface_value(_wrench(my=0.99 * cap_m), N, MU, R) == pytest.approx(0.9801)
    assert limit_surface_value(_wrench(my=1.01 * cap_m), N, MU, R) == pytest.approx(1.0201)
    # the normal force and the in-plane moments do not enter
    assert limit_surface_value(_wrench(fy=1e3, mx=1e2, mz=1e2), N, MU, R) == 0.0
    # the limit surface is symmetric: the hand's reaction gives the same value
    w = _wrench(fx=10.0, fz=-5.0, my=0.1)
    assert limit_surface_value(-w, N, MU, R) == pytest.approx(limit_surface_value(w, N, MU, R))


def test_limit_surface_parameters() -> None:
    w = _wrench(fx=20.0, fz=10.0, my=0.1)
    v = limit_surface_value(w, N, MU, R, "one_pad")
    assert limit_surface_value(w, N, MU, R, "two_pads") == pytest.approx(v / 4)
    assert limit_surface_value(w, 2 * N, MU, R) == pytest.approx(v / 4)
    assert limit_surface_value(w, N, 2 * MU, R) == pytest.approx(v / 4)
    force_term = (20.0 ** 2 + 10.0 ** 2) / (MU * N) ** 2
    torsion = v - force_term
    assert limit_surface_value(w, N, MU, 2 * R) == pytest.approx(force_term + torsion / 4)
    with pytest.raises(ValueError):
        limit_surface_value(w, N, MU, R, "three_pads")


# -- C0 on the built-in tasks -------------------------------------------------------------------

def test_c0_knife_hard_depends_on_the_grasp_face() -> None:
    """The cut's forces lie in the blade plane, so about a hand on the ±y faces (pad normal
    along the blade normal) they make a torsion the pads cannot hold; on the ±x faces the same
    moment is in the pad plane."""
    loaded = _loaded("knife_cutting")
    rng = np.random.default_rng(3)
    for family in grasp_set(loaded).names:
        grasp = _grasp(loaded, family, rng)
        problem = ActionProblem(loaded, grasp.T_ee_tool, sample_tool_start(loaded, rng), "hard")
        v = c0_stable(loaded, problem)
        assert isinstance(v, Verdict) and v.constraint == "C0"
        assert v.detail["margin"] == pytest.approx(1.0 - v.detail["max_value"])
        json.dumps(v.detail)
        if family.startswith("yfaces"):
            assert not v.ok and "slips" in v.reason and v.detail["max_value"] > 1.0
        else:
            assert v.ok and v.reason == "" and v.detail["max_value"] < 1.0
        # without any task load the tool's weight alone is held by every grasp
        none = ActionProblem(loaded, grasp.T_ee_tool, problem.T_world_start @ np.linalg.inv(
            loaded.tool.action_frames[loaded.task.tool_start.action_frame].pose.matrix()),
            "none")
        assert c0_stable(loaded, none).ok


def test_c0_screw_driving_hard_passes_for_every_family() -> None:
    loaded = _loaded("screw_driving")
    rng = np.random.default_rng(4)
    for family in grasp_set(loaded).names:
        for _ in range(3):
            grasp = _grasp(loaded, family, rng)
            problem = ActionProblem(loaded, grasp.T_ee_tool, sample_tool_start(loaded, rng),
                                    "hard")
            v = c0_stable(loaded, problem)
            assert v.ok, (family, v.reason)


# -- C2: torques by hand -------------------------------------------------------------------------

class _FixedIK:
    """An IK 'solver' that always returns the given configurations."""

    def __init__(self, qs: np.ndarray) -> None:
        self.qs = np.atleast_2d(qs)

    def solve(self, T: np.ndarray, rng: np.random.Generator, seed: np.ndarray | None = None,
              max_solutions: int = 1) -> IKResult:
        return IKResult(self.qs[:max_solutions], "", 1)


def test_c2_hand_computed_torque(knife: tuple[LoadedTask, World],
                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """Gravity off, a pure force F along world z at a point p: joint 1 (axis world z) feels
    nothing, joint 2 (axis a2 through o2) must supply -(a2 x (p - o2)) . F, which for q1 = 0
    (a2 = world +y) is F times the horizontal lever arm p_x - o2_x."""
    loaded, world = knife
    q = np.array([0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
    T_ee = world.fk(q)
    p = T_ee[:3, 3] + np.array([0.05, 0.02, -0.03])
    F = 40.0
    w = np.array([0.0, 0.0, F, 0.0, 0.0, 0.0])
    tau = motor_torques(world, q, p, w, include_gravity=False)
    T2 = world.fk(q, "panda_link2")
    a2, o2 = T2[:3, 2], T2[:3, 3]
    np.testing.assert_allclose(world.fk(q, "panda_link1")[:3, 2], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(a2, [0, 1, 0], atol=1e-9)
    assert tau[0] == pytest.approx(0.0, abs=1e-9)
    lever = p[0] - o2[0]
    assert lever > 0.3
    assert tau[1] == pytest.approx(F * lever, rel=1e-9)
    assert tau[1] == pytest.approx(-np.cross(a2, p - o2) @ w[:3], rel=1e-9)

    # c2 on a one-waypoint problem at this q, against limits set around tau_2
    T_act = np.eye(4)
    T_act[:3, 3] = p
    problem = SimpleNamespace(loaded=loaded, reference=T_ee[None], actions=T_act[None],
                              wrenches=w[None], T_ee_tool=np.linalg.inv(T_ee) @ T_act)
    big = np.full(7, 1e6)
    rng = np.random.default_rng(0)
    for factor, ok in ((1.01, True), (0.99, False)):
        limits = big.copy()
        limits[1] = abs(tau[1]) * factor
        monkeypatch.setattr(World, "torque_limits", property(lambda self, lim=limits: lim))
        v = c2_force(world, problem, _FixedIK(q), rng, include_gravity=False)  # type: ignore
        assert v.ok is ok, v.reason
        if ok:
            assert v.detail["max_torque_ratio"] == pytest.approx(1 / factor)
        else:
            assert v.detail["joint"] == 1 and v.detail["failing_waypoint"] == 0
            assert v.detail["torque_ratio"] == pytest.approx(1 / factor)
            assert "joint 2" in v.reason
    assert world.T_ee_tool is None  # the tool is back in its holder
    np.testing.assert_allclose(world.tool_pose(), world.T_world_tool_rest, atol=1e-6)


# -- C2 against PyBullet's dynamics --------------------------------------------------------------

def _sim_velocity(world: World, q: np.ndarray, tau: np.ndarray, force: np.ndarray,
                  point: np.ndarray, steps: int = 5, dt: float = 1e-3) -> float:
    """Largest arm joint speed (rad/s) after ``steps`` steps from rest under motor torques
    ``tau`` and the external ``force`` (world frame) at ``point`` on the hand."""
    c, p = world.client, world._p
    arm = [world.joint_index[n] for n in world.loaded.robot.arm_joints]
    for j, v in zip(arm, q, strict=True):
        c.resetJointState(world.robot_id, j, float(v), 0.0)
    c.setTimeStep(dt)
    c.setJointMotorControlArray(world.robot_id, arm, p.VELOCITY_CONTROL, forces=[0.0] * 7)
    hand = world.link_index["panda_hand"]
    for _ in range(steps):
        c.setJointMotorControlArray(world.robot_id, arm, p.TORQUE_CONTROL, forces=tau.tolist())
        c.applyExternalForce(world.robot_id, hand, force.tolist(), point.tolist(), p.WORLD_FRAME)
        c.stepSimulation()
    return float(max(abs(s[1]) for s in c.getJointStates(world.robot_id, arm)))


def test_c2_torques_hold_the_arm_in_pybullet() -> None:
    """With the predicted tau = g(q) - J_p^T f and the force f applied at p on the hand, the
    arm stays at rest; 20 % more or less torque sets it moving. Pure arm, no tool held."""
    loaded = _loaded("hammer_pulling")
    with World(loaded) as world:
        rng = np.random.default_rng(7)
        qs: list[np.ndarray] = []
        while len(qs) < 3:  # collision-free, hand well above the table (before any stepping)
            q = rng.uniform(world.lower, world.upper)
            if not world.in_collision(q) and world.fk(q)[2, 3] > 0.3:
                qs.append(q)
        state = world.client.saveState()
        for q in qs:
            T_ee = world.fk(q)
            point = T_ee[:3, 3] + T_ee[:3, :3] @ np.array([0.01, 0.0, 0.05])
            force = rng.normal(size=3) * 20.0
            tau = motor_torques(world, q, point, np.concatenate([force, np.zeros(3)]))
            still = _sim_velocity(world, q, tau, force, point)
            assert still < 1e-4, still
            for scale in (1.2, 0.8):
                moving = _sim_velocity(world, q, tau * scale, force, point)
                assert moving > 100 * max(still, 1e-5), (still, moving)
            # the force matters: without it the same torques move the arm
            assert _sim_velocity(world, q, tau, np.zeros(3), point) > 100 * max(still, 1e-5)
        world.client.restoreState(state)
        world.set_configuration(world.q)


# -- C1 ---------------------------------------------------------------------------------------

def test_c1_passes_and_fails(knife: tuple[LoadedTask, World]) -> None:
    loaded, world = knife
    rng = np.random.default_rng(11)
    ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    grasp = _grasp(loaded, "xfaces_from_py_a", rng)
    verdict, problem = for_any_tool_pose(lambda pr: c1_kinematic(world, pr, ik, rng), loaded,
                                         grasp, rng, 10)
    assert verdict.ok and problem is not None, verdict.reason
    assert 1 <= verdict.detail["tool_pose_samples"] <= 10
    assert verdict.detail["waypoints"] == len(problem.reference)
    far = problem.T_world_start @ np.linalg.inv(
        loaded.tool.action_frames[loaded.task.tool_start.action_frame].pose.matrix())
    far = far.copy()
    far[:3, 3] += np.array([2.0, 0.0, 0.0])
    v = c1_kinematic(world, ActionProblem(loaded, grasp.T_ee_tool, far), ik, rng)
    assert not v.ok and v.detail["failing_waypoint"] == 0 and "no IK solution" in v.reason
    assert v.seconds >= 0.0
    json.dumps(v.detail)


def test_c2_on_the_knife_and_for_any_tool_pose(knife: tuple[LoadedTask, World]) -> None:
    loaded, world = knife
    rng = np.random.default_rng(12)
    ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    grasp = _grasp(loaded, "xfaces_from_py_a", rng)
    verdict, problem = for_any_tool_pose(lambda pr: c2_force(world, pr, ik, rng), loaded,
                                         grasp, rng, 10)
    assert verdict.ok and problem is not None, verdict.reason
    assert 0.0 < verdict.detail["max_torque_ratio"] <= 1.0
    assert world.T_ee_tool is None
    # failing for every pose: the last failing verdict, no problem
    far = SimpleNamespace(**vars(problem))
    far.reference = problem.reference.copy()
    far.reference[:, 0, 3] += 2.0
    v = c2_force(world, far, ik, rng)  # type: ignore[arg-type]
    assert not v.ok and "no IK solution at waypoint 0" in v.reason
    v2, p2 = for_any_tool_pose(lambda pr: Verdict("C2", False, "never", {}, 0.0), loaded, grasp,
                               rng, 3)
    assert not v2.ok and p2 is None and v2.detail["tool_pose_samples"] == 3


# -- C3 ---------------------------------------------------------------------------------------

def test_c3_reachable_and_not() -> None:
    loaded = _loaded("screw_driving")
    rng = np.random.default_rng(21)
    with World(loaded) as world:
        ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
        q_before = world.q.copy()
        verdict, motions = None, None
        for _ in range(10):
            grasp = _grasp(loaded, grasp_set(loaded).names[int(rng.integers(8))], rng)
            verdict, motions = c3_reachable(world, loaded, grasp, ik, rng)
            if verdict.ok:
                break
        assert verdict is not None and verdict.ok and motions is not None, verdict
        json.dumps(verdict.detail)
        q0 = np.asarray(loaded.robot.start_configuration)
        np.testing.assert_allclose(motions["transit_path"][0], q0, atol=1e-9)
        np.testing.assert_allclose(motions["transit_path"][-1], motions["q_pregrasp"], atol=1e-9)
        np.testing.assert_allclose(motions["approach_path"][0], motions["q_pregrasp"])
        np.testing.assert_allclose(motions["approach_path"][-1], motions["q_grasp"])
        T_grasp = world.T_world_tool_rest @ grasp.T_tool_ee
        np.testing.assert_allclose(world.fk(motions["q_grasp"]), T_grasp, atol=1e-3)
        np.testing.assert_allclose(world.q, q_before)
        assert world.T_ee_tool is None

        # some grasps collide with the holder or table, or cannot retreat: failing, with words
        failures = []
        for _ in range(20):
            g = _grasp(loaded, grasp_set(loaded).names[int(rng.integers(8))], rng)
            v, m = c3_reachable(world, loaded, g, ik, rng)
            if not v.ok:
                assert m is None and v.reason and v.constraint == "C3"
                failures.append(v.reason)
        assert any("collide" in r or "retreat" in r for r in failures), failures
        assert world.T_ee_tool is None

        # the holder 2 m away: the grasp on the resting tool is out of reach
        world.T_world_tool_rest = world.T_world_tool_rest.copy()
        world.T_world_tool_rest[:3, 3] += np.array([2.0, 0.0, 0.0])
        v, m = c3_reachable(world, loaded, grasp, ik, rng)
        assert not v.ok and m is None and "no IK solution" in v.reason


# -- the shared IK table ----------------------------------------------------------------------

def test_the_ik_table_gives_the_verdicts_of_c1_and_c2(knife: tuple[LoadedTask, World]) -> None:
    """C1/C2 read from one WaypointTable agree with the plain functions on random (G, T)
    (passing and failing ones), in either order, with the same failure reasons' waypoint;
    the free solutions it hands to xi_a pass xi_a's own filter (torques, collisions)."""
    from tooluse.constraints.table import WaypointTable, c1_from_table, c2_from_table
    from tooluse.engine.samplers import sample_grasp
    from tooluse.engine.stages import stage_contacts

    loaded, world = knife
    ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    allowed = stage_contacts(loaded, "xi_a")
    rng = np.random.default_rng(11)
    outcomes = set()
    for k in range(40):
        grasp, T = sample_grasp(loaded, rng), sample_tool_start(loaded, rng)
        if k % 4 == 3:  # part of the path out of reach: failures at a later waypoint
            T = T.copy()
            T[0, 3] += 0.35
        action = ActionProblem(loaded, grasp.T_ee_tool, T)
        plain = (c1_kinematic(world, action, ik, np.random.default_rng(k)),
                 c2_force(world, action, ik, np.random.default_rng(k)))
        first, second = (c1_from_table, c2_from_table) if k % 2 else (c2_from_table,
                                                                      c1_from_table)
        table = WaypointTable(world, action, ik, seed=k, allowed=allowed)
        got = {v.constraint: v for v in (first(table), second(table))}
        for v in plain:
            assert got[v.constraint].ok == v.ok, (k, v.reason, got[v.constraint].reason)
            if not v.ok:
                assert got[v.constraint].detail["failing_waypoint"] == \
                    v.detail["failing_waypoint"]
        outcomes.add(tuple(v.ok for v in plain))
        if got["C2"].ok:
            world.attach_tool(action.T_ee_tool)
            for i in range(len(table)):
                for q in table.free_solutions(i):
                    tau = motor_torques(world, q, action.actions[i][:3, 3], action.wrenches[i])
                    assert np.all(np.abs(tau) <= world.torque_limits)
                    assert not world.in_collision(q, allowed)
            world.place_tool(world.T_world_tool_rest)
    assert len(outcomes) >= 2  # some pass and some fail
