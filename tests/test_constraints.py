"""Grasp constraints C0-C3 (thesis §4.1-4.3, Table 6.1): hand-worked values, the built-in
tasks, and the C2 torques against PyBullet's dynamics with the force applied in simulation."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterator
from types import SimpleNamespace

import numpy as np
import pytest

from tooluse.constraints.feasibility import c1_from_table, c2_from_table
from tooluse.constraints.forces import without_reaction
from tooluse.constraints.motion import grasp_configuration
from tooluse.constraints.registry import constraint_registry
from tooluse.constraints.stability import c0_stable, grasp_wrenches, limit_surface_value
from tooluse.constraints.table import WaypointTable, ik_table
from tooluse.constraints.verdict import Verdict
from tooluse.engine.action import action_filters
from tooluse.engine.compile import Compiled, compile_task
from tooluse.model.action import ActionReference, action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.samplers import grasp_set, sample_grasp, sample_tool_start
from tooluse.model.values import Grasp, ToolPose
from tooluse.spec import load_task
from tooluse.spec.resolve import LoadedTask
from tooluse.world import World
from tooluse.world.ik.base import IKResult

from .conftest import SPECS

MU, N, R = 0.5, 70.0, 0.01


def _loaded(task: str, model: str | None = None, thesis: bool = True) -> LoadedTask:
    """A built-in task, with ``reaction: none`` (the thesis's loads, the whole wrench on the
    hand) unless not ``thesis``; with ``model``, its robot's gripper judged by that grasp
    model."""
    loaded = load_task(SPECS / f"{task}.yaml")
    if thesis:
        loaded = without_reaction(loaded)
    if model is None:
        return loaded
    gripper = loaded.robot.gripper.model_copy(update={"friction_model": model})
    return dataclasses.replace(loaded, robot=loaded.robot.model_copy(
        update={"gripper": gripper}))


@pytest.fixture(scope="module")
def knife() -> Iterator[tuple[LoadedTask, World, Compiled]]:
    loaded = _loaded("knife_cutting")
    w = World(loaded)
    yield loaded, w, compile_task(loaded, w)
    w.close()


def _pair(compiled: Compiled, grasp: Grasp, T_world_tool: np.ndarray) -> Assignment:
    graph = compiled.problem.graph
    return Assignment(graph).assign(graph.the("grasp").name, grasp).assign(
        graph.the("tool_pose").name, ToolPose(T_world_tool))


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


def test_soft_finger_model_bounds_all_six_components_worked_by_hand() -> None:
    """Two patches d apart, each with normal force N (here N = 70 N, mu = 0.5, r = 10 mm,
    d = 30 mm): with only f_x, f_z, m_y it is `two_pads`; a moment m_x about an in-plane axis
    is a couple of the patches' friction forces m_x / d, so it holds while m_x < mu N d
    (1.05 N·m here); pressing one pad off (f_y = 2N) makes it slip whatever the rest."""
    n, mu, r, d = 70.0, 0.5, 0.010, 0.030
    w = _wrench(fx=20.0, fz=10.0, my=0.1)
    assert limit_surface_value(w, n, mu, r, "soft_fingers", d) == pytest.approx(
        limit_surface_value(w, n, mu, r, "two_pads"))
    cap = mu * n * d
    assert cap == pytest.approx(1.05)
    # m_x alone: each patch carries a tangential m_x / d: value (m_x / d)^2 / (mu N)^2
    assert limit_surface_value(_wrench(mx=1.0), n, mu, r, "soft_fingers", d) == \
        pytest.approx((1.0 / cap) ** 2)  # 0.907: holds
    assert limit_surface_value(_wrench(mx=1.1), n, mu, r, "soft_fingers", d) == \
        pytest.approx((1.1 / cap) ** 2)  # 1.0975: slips
    assert limit_surface_value(_wrench(mz=1.1), n, mu, r, "soft_fingers", d) == \
        pytest.approx((1.1 / cap) ** 2)
    # eq. 4.1 does not see either of them
    assert limit_surface_value(_wrench(mx=1.1, mz=1.1), n, mu, r, "two_pads") == 0.0
    # f_y moves normal force from one pad to the other: N -+ f_y / 2
    fz = 0.9 * mu * n * 2  # 63 N of shear: 0.81 with equal pads
    assert limit_surface_value(_wrench(fz=fz), n, mu, r, "soft_fingers", d) == \
        pytest.approx(0.81)
    assert limit_surface_value(_wrench(fz=fz, fy=20.0), n, mu, r, "soft_fingers", d) == \
        pytest.approx((fz / 2) ** 2 / (mu * (n - 10.0)) ** 2)
    assert limit_surface_value(_wrench(fy=2 * n), n, mu, r, "soft_fingers", d) == math.inf
    with pytest.raises(ValueError, match="width"):
        limit_surface_value(w, n, mu, r, "soft_fingers")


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


def _limit_surface_value_before(w: np.ndarray, N: float, mu: float, r: float, model: str,
                                width_m: float | None) -> float:
    """limit_surface_value as it was before the grasp models' pieces were named once."""
    if model == "soft_fingers":
        assert width_m is not None
        n1, n2 = N + 0.5 * w[1], N - 0.5 * w[1]
        if min(n1, n2) <= 0.0:
            return math.inf
        d = width_m
        t1 = (0.5 * w[0] - w[5] / d, 0.5 * w[2] + w[3] / d)
        t2 = (0.5 * w[0] + w[5] / d, 0.5 * w[2] - w[3] / d)
        value = 0.0
        for (tx, tz), n in ((t1, n1), (t2, n2)):
            m_share = w[4] * n / (n1 + n2)
            value = max(value, (tx * tx + tz * tz) / (mu * n) ** 2
                        + m_share**2 / (0.6 * r * mu * n) ** 2)
        return float(value)
    n_eff = N * (2.0 if model == "two_pads" else 1.0)
    cap_f, cap_m = mu * n_eff, 0.6 * r * mu * n_eff
    return float((w[0] ** 2 + w[2] ** 2) / cap_f ** 2 + w[4] ** 2 / cap_m ** 2)


def test_the_grasp_models_judge_as_before_and_their_points_are_what_they_judge() -> None:
    """Bit-for-bit the values of before; the diagram's points (each patch in its own
    limit-surface units) have the value as their largest squared norm, for every model."""
    from tooluse.constraints.stability import MODELS, surface_points

    rng = np.random.default_rng(7)
    for _ in range(300):
        w = rng.normal(scale=[20, 40, 20, 0.5, 0.2, 0.5])
        for model in MODELS:
            value = limit_surface_value(w, N, MU, R, model, 0.02)
            assert value == _limit_surface_value_before(w, N, MU, R, model, 0.02)
            pts = surface_points(w, N, MU, R, model, 0.02)
            assert len(pts) == (2 if model == "soft_fingers" else 1)
            assert np.max(np.sum(pts**2, axis=1)) == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("model", ["one_pad", "two_pads", "soft_fingers"])
def test_the_limit_surface_diagram_draws_what_its_model_judges(model: str) -> None:
    """The diagram's points for each grasp model: one per waypoint with N' (N or 2N), two per
    waypoint for soft_fingers (each patch's share and normal force); the worst is C0's value
    under that model (it was drawn with 2N for soft_fingers before)."""
    from tooluse.constraints.stability import c0_values
    from tooluse.sim.diagrams import surface_diagram_points

    loaded = _loaded("knife_cutting", model)
    rng = np.random.default_rng(5)
    action = ActionReference(loaded, sample_grasp(loaded, rng).T_ee_tool,
                             sample_tool_start(loaded, rng), "easy")
    pts = surface_diagram_points(loaded, action)
    assert len(pts) == len(action) * (2 if model == "soft_fingers" else 1)
    assert np.max(np.sum(pts**2, axis=1)) == pytest.approx(
        c0_values(loaded, action, (model,))[model], rel=1e-12)


# -- C0 on the built-in tasks -------------------------------------------------------------------

def test_c0_knife_hard_depends_on_the_grasp_face() -> None:
    """The cut's forces lie in the blade plane, so about a hand on the ±y faces (pad normal
    along the blade normal) they make a torsion the pads cannot hold; on the ±x faces the same
    moment is in the pad plane, which eq. 4.1 (two_pads) leaves free and the soft-finger model
    (the Panda's) bounds by the couple of the pads' friction: 70 N, mu 0.5 and a 20 mm handle
    cannot hold the hard cut (friction-contact simulation agrees: the slip experiment)."""
    loaded = _loaded("knife_cutting", "two_pads")
    soft = _loaded("knife_cutting", "soft_fingers")
    rng = np.random.default_rng(3)
    for family in grasp_set(loaded).names:
        grasp = _grasp(loaded, family, rng)
        problem = ActionReference(loaded, grasp.T_ee_tool, sample_tool_start(loaded, rng), "hard")
        v = c0_stable(loaded, problem)
        assert isinstance(v, Verdict) and v.constraint == "C0"
        assert v.detail["margin"] == pytest.approx(1.0 - v.detail["max_value"])
        json.dumps(v.detail)
        if family.startswith("yfaces"):
            assert not v.ok and "slips" in v.reason and v.detail["max_value"] > 1.0
        else:
            assert v.ok and v.reason == "" and v.detail["max_value"] < 1.0
        vs = c0_stable(soft, problem)
        assert not vs.ok and vs.detail["friction_model"] == "soft_fingers"
        # without any task load the tool's weight alone is held by every grasp
        none = ActionReference(loaded, grasp.T_ee_tool, problem.T_world_start @ np.linalg.inv(
            loaded.tool.action_frames[loaded.task.tool_start.action_frame].pose.matrix()),
            "none")
        assert c0_stable(loaded, none).ok


def test_c0_screw_driving_hard_passes_for_every_family() -> None:
    loaded = _loaded("screw_driving")
    rng = np.random.default_rng(4)
    for family in grasp_set(loaded).names:
        for _ in range(3):
            grasp = _grasp(loaded, family, rng)
            problem = ActionReference(loaded, grasp.T_ee_tool, sample_tool_start(loaded, rng),
                                    "hard")
            v = c0_stable(loaded, problem)
            assert v.ok, (family, v.reason)


# -- the one torque function, by hand ------------------------------------------------------------

class _FixedIK:
    """An IK 'solver' that always returns the given configurations."""

    name = "fixed"

    def __init__(self, qs: np.ndarray) -> None:
        self.qs = np.atleast_2d(qs)

    def solve(self, T: np.ndarray, rng: np.random.Generator, seed: np.ndarray | None = None,
              max_solutions: int = 1) -> IKResult:
        return IKResult(self.qs[:max_solutions], "", 1)


def test_torques_by_hand_a_force_on_the_hand(knife) -> None:
    """No arm gravity, no tool held, a pure force F along world z at a point p: joint 1 (axis
    world z) feels nothing, joint 2 (axis a2 through o2) must supply -(a2 x (p - o2)) . F,
    which for q1 = 0 (a2 = world +y) is F times the horizontal lever arm p_x - o2_x."""
    _, world, _ = knife
    q = np.array([0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
    T_ee = world.fk(q)
    p = T_ee[:3, 3] + np.array([0.05, 0.02, -0.03])
    F = 40.0
    w = np.array([0.0, 0.0, F, 0.0, 0.0, 0.0])
    with world.resting():
        tau = world.static_torques(q, p, w, arm_gravity=False)
    T2 = world.fk(q, "panda_link2")
    a2, o2 = T2[:3, 2], T2[:3, 3]
    np.testing.assert_allclose(world.fk(q, "panda_link1")[:3, 2], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(a2, [0, 1, 0], atol=1e-9)
    assert tau[0] == pytest.approx(0.0, abs=1e-9)
    lever = p[0] - o2[0]
    assert lever > 0.3
    assert tau[1] == pytest.approx(F * lever, rel=1e-9)
    assert tau[1] == pytest.approx(-np.cross(a2, p - o2) @ w[:3], rel=1e-9)


def test_without_arm_gravity_the_held_tools_weight_is_still_an_external_wrench(knife) -> None:
    """include_arm_gravity: false is the thesis's J^T w_ext, w_ext = task wrench + the tool's
    weight at its centre of mass (§4.3: 'external wrenches, namely gravity and the
    task-specific wrenches'): checked against the explicit Jacobian."""
    loaded, world, _ = knife
    rng = np.random.default_rng(5)
    grasp = sample_grasp(loaded, rng)
    q = np.array([0.1, 0.2, -0.1, -1.9, 0.2, 2.1, 0.5])
    p = world.fk(q)[:3, 3] + np.array([0.02, -0.01, 0.08])
    w = np.array([3.0, -2.0, 5.0, 0.1, 0.0, -0.2])
    with world.holding(grasp.T_ee_tool):
        tau = world.static_torques(q, p, w, arm_gravity=False)
        with_arm = world.static_torques(q, p, w)
        arm = world.kinematics.gravity_torques(q)
    com = (world.fk(q) @ grasp.T_ee_tool @ np.array([*loaded.tool.mass.com_m, 1.0]))[:3]
    weight = loaded.tool.mass.mass_kg * np.array([0.0, 0.0, -9.81])
    J_p = world.jacobian(q)
    J_p = J_p.copy()
    o = world.fk(q)[:3, 3]
    def at(point: np.ndarray) -> np.ndarray:  # the Jacobian of a point carried by the hand
        J = J_p.copy()
        J[:3] += np.cross(J_p[3:].T, point - o).T
        return J
    expected = -(at(p).T @ w) - at(com)[:3].T @ weight
    np.testing.assert_allclose(tau, expected, atol=1e-9)
    np.testing.assert_allclose(with_arm - tau, arm, atol=1e-9)


def test_c2_judges_the_best_solution_against_the_limits_and_names_the_joint(knife,
                                                                            monkeypatch) -> None:
    """C2 on a one-waypoint table whose IK returns q: limits set just above and just below
    the torque the one torque function gives at joint 2 make it pass and fail."""
    loaded, world, compiled = knife
    problem = compiled.problem
    q = np.array([0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
    T_ee = world.fk(q)
    p = T_ee[:3, 3] + np.array([0.05, 0.02, -0.03])
    w = np.array([0.0, 0.0, 40.0, 0.0, 0.0, 0.0])
    grasp = Grasp("xfaces_from_py_a", np.linalg.inv(np.linalg.inv(T_ee) @ world.tool_pose()))
    T_act = np.eye(4)
    T_act[:3, 3] = p
    action = SimpleNamespace(reference=T_ee[None], actions=T_act[None], wrenches=w[None],
                             T_ee_tool=grasp.T_ee_tool)
    fixed = Problem(loaded, world, problem.graph, _FixedIK(q), problem.level)
    with world.holding(grasp.T_ee_tool):
        tau = world.static_torques(q, p, w)
    for factor, ok in ((1.01, True), (0.99, False)):
        limits = np.full(7, 1e6)
        limits[1] = abs(tau[1]) * factor
        monkeypatch.setattr(World, "torque_limits", property(lambda self, lim=limits: lim))
        table = WaypointTable(fixed, grasp, action, seed=0)  # type: ignore[arg-type]
        v = c2_from_table(table)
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
            tau = world.static_torques(q, point, np.concatenate([force, np.zeros(3)]))
            still = _sim_velocity(world, q, tau, force, point)
            assert still < 1e-4, still
            for scale in (1.2, 0.8):
                moving = _sim_velocity(world, q, tau * scale, force, point)
                assert moving > 100 * max(still, 1e-5), (still, moving)
            # the force matters: without it the same torques move the arm
            assert _sim_velocity(world, q, tau, np.zeros(3), point) > 100 * max(still, 1e-5)
        world.client.restoreState(state)
        world.set_configuration(world.q)


# -- C1, C2 over the tool poses of a grasp ----------------------------------------------------

def test_c1_and_c2_pass_for_some_tool_pose_and_fail_out_of_reach(knife) -> None:
    loaded, world, compiled = knife
    problem = compiled.problem
    rng = np.random.default_rng(11)
    grasp = _grasp(loaded, "xfaces_from_py_a", rng)
    verdicts = []
    for _ in range(10):  # thesis §6.1: up to 10 tool poses
        a = _pair(compiled, grasp, sample_tool_start(loaded, rng))
        table = ik_table(problem, a)
        verdicts.append((c1_from_table(table), c2_from_table(table)))
        if verdicts[-1][1].ok:
            break
    c1, c2 = verdicts[-1]
    assert c1.ok and c2.ok, (c1.reason, c2.reason)
    assert c1.detail["waypoints"] == len(action_reference(problem, a).reference)
    assert 0.0 < c2.detail["max_torque_ratio"] <= 1.0
    far = a.tool_pose.T_world_tool.copy()
    far[:3, 3] += np.array([2.0, 0.0, 0.0])
    b = _pair(compiled, grasp, far)
    for check in (c1_from_table, c2_from_table):
        v = check(ik_table(problem, b))
        assert not v.ok and v.detail["failing_waypoint"] == 0 and "no IK solution" in v.reason
        json.dumps(v.detail)
    assert world.T_ee_tool is None


def test_the_ik_table_is_a_function_of_the_grasp_and_tool_pose(knife) -> None:
    """Two tables of the same (G, T) agree whichever of C1 and C2 asks first; the solutions
    it hands to the action pass the action's own filters (torques, collisions, stability)."""
    loaded, world, compiled = knife
    problem = compiled.problem
    act = problem.graph.the("action").name
    rng = np.random.default_rng(11)
    outcomes = set()
    for k in range(24):
        T = sample_tool_start(loaded, rng)
        if k % 4 == 3:  # part of the path out of reach: failures at a later waypoint
            T = T.copy()
            T[0, 3] += 0.35
        a = _pair(compiled, sample_grasp(loaded, rng), T)
        b = Assignment(problem.graph, a.values)  # a fresh memo
        first = (c1_from_table(ik_table(problem, a)), c2_from_table(ik_table(problem, a)))
        second = (c2_from_table(ik_table(problem, b)), c1_from_table(ik_table(problem, b)))
        assert [(v.ok, v.detail) for v in first] == [(v.ok, v.detail) for v in second[::-1]]
        outcomes.add(tuple(v.ok for v in first))
        if first[1].ok:
            filters = action_filters(problem, compiled.constraints, a, act)
            table = ik_table(problem, a)
            action = action_reference(problem, a)
            for i in range(len(table)):
                for q in table.passing(i, filters.vertex):
                    ratio = problem.torque_ratios(a.grasp, q, action.actions[i][:3, 3],
                                                  action.wrenches[i])
                    assert np.all(ratio <= 1.0)
                    with world.holding(a.grasp.T_ee_tool):
                        assert not world.in_collision(q, problem.graph[act].allowed)
    assert len(outcomes) >= 2  # some pass and some fail


def test_the_limit_surface_in_moving_action_axes_matches_a_hand_computation(knife) -> None:
    """expressed_in: action: the task wrench turns with the action frame (carried by the
    hand); moved to the contact origin it is m + r x f, r the action point from the pads."""
    loaded, _, _ = knife
    spec = loaded.task.model_copy(update={"wrench": loaded.task.wrench.model_copy(
        update={"expressed_in": "action"})})
    moving = dataclasses.replace(loaded, task=spec)
    rng = np.random.default_rng(3)
    grasp = sample_grasp(loaded, rng)
    action = ActionReference(moving, grasp.T_ee_tool, sample_tool_start(loaded, rng), "hard")
    got = grasp_wrenches(moving, action, action.reference)
    w = np.asarray(loaded.task.wrench.levels["hard"].wrench)
    mass = loaded.tool.mass
    for T_ee, T_act, g in zip(action.reference, action.actions, got, strict=True):
        R = T_ee[:3, :3]
        f = T_act[:3, :3] @ w[:3]
        m = T_act[:3, :3] @ w[3:]
        com = (T_ee @ grasp.T_ee_tool @ np.array([*mass.com_m, 1.0]))[:3]
        weight = mass.mass_kg * np.array([0.0, 0.0, -9.81])
        f_tot = f + weight
        m_tot = m + np.cross(T_act[:3, 3] - T_ee[:3, 3], f) + np.cross(com - T_ee[:3, 3],
                                                                       weight)
        np.testing.assert_allclose(g, np.concatenate([R.T @ f_tot, R.T @ m_tot]), atol=1e-9)


def _grasp_wrenches_before(loaded: LoadedTask, action: ActionReference,
                           T_world_ee: np.ndarray) -> np.ndarray:
    """grasp_wrenches as it was before ActionReference.task_wrench (issue 19), with the
    ``expressed_in`` rule written out again: the reference the one rule is held to."""
    from tooluse.constraints.wrenches import GRAVITY, _cross

    T_ee = np.asarray(T_world_ee, dtype=float).reshape(-1, 4, 4)
    R_t = np.swapaxes(T_ee[:, :3, :3], 1, 2)
    ts, mass = loaded.task.tool_start, loaded.tool.mass
    C = action.T_ee_tool @ loaded.tool.action_frames[ts.action_frame].pose.matrix()
    com_ee = (action.T_ee_tool @ np.array([*mass.com_m, 1.0]))[:3]
    w = np.asarray(loaded.task.wrench.levels[action.level].wrench, dtype=float)
    if loaded.task.wrench.expressed_in == "start":
        R0 = action.T_world_start[:3, :3]
        f_task, m_task = R_t @ (R0 @ w[:3]), R_t @ (R0 @ w[3:])
    else:
        f_task = np.broadcast_to(C[:3, :3] @ w[:3], (len(T_ee), 3))
        m_task = np.broadcast_to(C[:3, :3] @ w[3:], (len(T_ee), 3))
    weight = R_t @ (mass.mass_kg * GRAVITY)
    moment = m_task + _cross(C[:3, 3], f_task) + _cross(com_ee, weight)
    return np.concatenate([f_task + weight, moment], axis=1)


@pytest.mark.parametrize("expressed_in", ["start", "action"])
def test_grasp_wrenches_from_the_action_reference_are_the_wrenches_of_before(
        knife, expressed_in: str) -> None:
    """The task wrench in world axes comes from one rule (ActionReference.task_wrench); the
    contact wrenches C0 and stable judge are those of the rule written twice before:
    bit-for-bit in start axes (every built-in task), within 1e-12 in moving axes, at the
    reference and at hand poses off it (as stable's configurations put the hand)."""
    loaded, _, _ = knife
    spec = loaded.task.model_copy(update={"wrench": loaded.task.wrench.model_copy(
        update={"expressed_in": expressed_in})})
    task = dataclasses.replace(loaded, task=spec)
    rng = np.random.default_rng(19)
    for _ in range(5):
        action = ActionReference(task, sample_grasp(task, rng).T_ee_tool,
                                 sample_tool_start(task, rng), "hard")
        off = action.reference.copy()
        off[:, :3, 3] += rng.normal(scale=0.01, size=(len(off), 3))
        off[:, :3, :3] = off[:, :3, :3] @ _rotation_about_z(rng.normal(scale=0.1))
        for poses in (action.reference, off, off[3]):
            got, before = grasp_wrenches(task, action, poses), _grasp_wrenches_before(
                task, action, poses)
            if expressed_in == "start":
                assert np.array_equal(got, before)
            else:
                np.testing.assert_allclose(got, before, rtol=0, atol=1e-12)


def _rotation_about_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# -- C3 ---------------------------------------------------------------------------------------

def test_c3_reachable_and_not() -> None:
    loaded = _loaded("screw_driving")
    rng = np.random.default_rng(21)
    with World(loaded) as world:
        compiled = compile_task(loaded, world)
        problem = compiled.problem
        c3 = constraint_registry()["C3"]
        name = problem.graph.the("grasp").name

        def check(grasp: Grasp) -> tuple[Verdict, Assignment]:
            a = Assignment(problem.graph).assign(name, grasp)
            return c3.check(problem, a, name, rng), a

        for _ in range(10):
            grasp = _grasp(loaded, grasp_set(loaded).names[int(rng.integers(8))], rng)
            verdict, a = check(grasp)
            if verdict.ok:
                break
        assert verdict.ok, verdict
        json.dumps(verdict.detail)
        gc = grasp_configuration(problem, a)
        T_grasp = world.T_world_tool_rest @ grasp.T_tool_ee
        np.testing.assert_allclose(world.fk(gc.q), T_grasp, atol=1e-3)
        np.testing.assert_allclose(gc.retreat[0], gc.q)
        back = world.fk(gc.retreat[-1])[:3, 3] - T_grasp[:3, 3]
        np.testing.assert_allclose(back, T_grasp[:3, :3] @ [0, 0, -0.05], atol=1e-3)
        assert world.T_ee_tool is None

        # some grasps collide with the holder or table, or cannot retreat: failing, with words
        failures = []
        for _ in range(20):
            g = _grasp(loaded, grasp_set(loaded).names[int(rng.integers(8))], rng)
            v, _ = check(g)
            if not v.ok:
                assert v.reason and v.constraint == "C3"
                failures.append(v.reason)
        assert any("collide" in r or "retreat" in r for r in failures), failures
        assert world.T_ee_tool is None

        # the holder 2 m away: the grasp on the resting tool is out of reach
        world.T_world_tool_rest = world.T_world_tool_rest.copy()
        world.T_world_tool_rest[:3, 3] += np.array([2.0, 0.0, 0.0])
        v, _ = check(grasp)
        assert not v.ok and "no IK solution" in v.reason


def test_the_torque_check_keeps_the_inertial_torques_in_reserve(knife) -> None:
    """With ``dynamic_margin`` (the default) the action's torque ratio is the static one plus
    ``|M(q_i) qdd + C(q_i, qd) qd| / lim`` over the timing law's motions on the segments
    either side of q_i (``d = D / max|D|``: starting or stopping, ``(a d, 0)``, and at the
    cruise speed, ``(±a d, v d)``), the largest, per joint: worked by hand here."""
    from tooluse.constraints.forces import inertial_margin, torque_ratios
    from tooluse.model.timing import ACCEL_RAD_S2, CORNER_COS, SPEED_RAD_S

    loaded, world, compiled = knife
    problem = compiled.problem
    assert problem.params.dynamic_margin
    rng = np.random.default_rng(4)
    a = _pair(compiled, sample_grasp(loaded, rng), sample_tool_start(loaded, rng))
    action = action_reference(problem, a)
    q0 = np.asarray(loaded.robot.start_configuration)
    Q = q0 + np.cumsum(rng.normal(0, 0.02, size=(6, 7)), axis=0)
    u = np.diff(Q, axis=0)
    u /= np.linalg.norm(u, axis=1)[:, None]
    assert np.all(np.einsum("ij,ij->i", u[:-1], u[1:]) < CORNER_COS)  # every waypoint a stop
    wp = np.arange(6) % len(action)
    margin = inertial_margin(problem, a.grasp, Q)
    static = torque_ratios(problem, a.grasp, action, Q, wp, cones=False)
    dyn = torque_ratios(problem, a.grasp, action, Q, wp, cones=False, margin=margin)
    lim = np.asarray(world.torque_limits)
    np.testing.assert_allclose(dyn - static, margin / lim)
    acc_only = np.zeros_like(margin)
    with world.holding(a.grasp.T_ee_tool):
        for i in range(6):  # by hand: the segments before and after waypoint i
            M = world.mass_matrix(Q[i])
            cands = []
            for d in [Q[j + 1] - Q[j] for j in (i - 1, i) if 0 <= j < 5]:
                d = d / np.abs(d).max()
                h = world.velocity_torques(Q[i], SPEED_RAD_S * d)
                cands += [M @ d * ACCEL_RAD_S2, M @ d * ACCEL_RAD_S2 + h,
                          -M @ d * ACCEL_RAD_S2 + h]
                acc_only[i] = np.maximum(acc_only[i], np.abs(M @ d * ACCEL_RAD_S2))
            np.testing.assert_allclose(margin[i], np.abs(cands).max(axis=0), rtol=1e-9)
    assert np.all(margin[:, 4:] > 0.01)  # the wrist's inertia at 1.5 rad/s^2: > 0.01 N·m
    assert np.any(margin > acc_only * 1.01)  # the velocity products count somewhere


def test_the_torque_check_samples_each_segments_midpoint_under_both_ends_loads(knife) -> None:
    """Between two waypoints the check evaluates the segment's midpoint: the static torques
    under either end's wrench, applied at the action frame where the midpoint puts it (as the
    execution applies it), the larger, plus the inertial torques of the segment's own motion
    (``(a d, 0)``, ``(±a d, v d)``)."""
    from tooluse.constraints.forces import edge_torque_ratios
    from tooluse.model.timing import ACCEL_RAD_S2, SPEED_RAD_S

    loaded, world, compiled = knife
    problem = compiled.problem
    rng = np.random.default_rng(6)
    a = _pair(compiled, sample_grasp(loaded, rng), sample_tool_start(loaded, rng))
    action = action_reference(problem, a)
    q0 = np.asarray(loaded.robot.start_configuration)
    Q = q0 + np.cumsum(rng.normal(0, 0.03, size=(5, 7)), axis=0)
    edges = edge_torque_ratios(problem, a.grasp, action, Q, cones=False)
    assert edges.shape == (4, 7)
    lim = np.asarray(world.torque_limits)
    for k in range(4):
        mid, d = 0.5 * (Q[k] + Q[k + 1]), Q[k + 1] - Q[k]
        d = d / np.abs(d).max()
        with world.holding(a.grasp.T_ee_tool):
            M, h = world.mass_matrix(mid), world.velocity_torques(mid, SPEED_RAD_S * d)
            inertial = np.abs([M @ d * ACCEL_RAD_S2, M @ d * ACCEL_RAD_S2 + h,
                               -M @ d * ACCEL_RAD_S2 + h]).max(axis=0)
            T_action = world.fk(mid) @ action.T_ee_action
            static = [np.abs(world.static_torques(
                mid, T_action[:3, 3], action.task_wrench(T_action) * action.profile[i],
                arm_gravity=problem.params.include_arm_gravity)) / lim for i in (k, k + 1)]
        np.testing.assert_allclose(edges[k], np.maximum(*static) + inertial / lim, rtol=1e-9)


def test_with_the_dynamic_margin_the_engine_checks_each_action_it_draws(planned) -> None:
    """The path follower's torque filter sees one configuration (the static torques), a
    necessary condition only once the margin and the midpoints count: the engine checks the
    drawn action (and draws another when it fails) instead of recording ``torque`` as
    enforced; without the margin the filter is the whole check and the engine trusts it."""
    from tooluse.constraints.base import enforced_by_planner
    from tooluse.constraints.torque import Torque

    _, record = planned
    engine = next(v for v in record["verdicts"] if v["constraint"] == "torque")
    assert engine["ok"] and "enforced_while_planning" not in engine["detail"]
    assert engine["detail"]["max_ratio"] <= 0.999 - 0.03  # SATURATION_RATIO - MODEL_RESERVE
    assert record["summary"]["counts"]["torque_checks"] >= 1

    class Params:
        dynamic_margin = False

    class Problem:
        params = Params()

    assert enforced_by_planner(Torque(), Problem())  # type: ignore[arg-type]
    Params.dynamic_margin = True
    assert not enforced_by_planner(Torque(), Problem())  # type: ignore[arg-type]
