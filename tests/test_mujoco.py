"""MuJoCo as the second simulator (issue 23): the robot compiled by MuJoCo's own URDF compiler
maps to the plan's joints (forward kinematics against the project's model), a hold under a
known wrench gives the hand-computed torques, and a plan executes in MuJoCo with the same
result format as in PyBullet."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tooluse.cli import app
from tooluse.geometry.se3 import make_pose, rpy_to_matrix
from tooluse.sim.mujoco_run import mujoco_holds
from tooluse.sim.mujoco_world import MjWorld
from tooluse.spec.resolve import load_task
from tooluse.world.kinematics import KinematicModel, Payload

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"


def _model(loaded):  # the project's kinematic model, fingers open as in MjWorld at rest
    robot = loaded.robot
    return KinematicModel(loaded.urdf, robot.arm_joints, base_pose=robot.base_pose.matrix(),
                          fixed_positions=dict(zip(robot.gripper.finger_joints,
                                                   loaded.finger_values(
                                                       robot.gripper.max_opening_m),
                                                   strict=True)))


@pytest.mark.parametrize("task, robot", [("screw_driving", None), ("screw_driving", "xarm6")])
def test_mujocos_robot_is_the_plans_robot_by_forward_kinematics(task: str, robot: str | None
                                                                ) -> None:
    """Joint by joint, by name: the end effector and every arm link where the project's
    kinematic model puts them, over random configurations within the limits."""
    loaded = load_task(SPECS / f"{task}.yaml", robot=robot)
    mj = MjWorld(loaded, np.eye(4))
    km = _model(loaded)
    rng = np.random.default_rng(0)
    joints = [loaded.urdf.joints[n] for n in loaded.robot.arm_joints]
    lo = np.array([j.lower for j in joints])
    hi = np.array([j.upper for j in joints])
    fingers = loaded.finger_values(loaded.robot.gripper.max_opening_m)
    for q in rng.uniform(lo, hi, (25, len(joints))):
        mj.set_arm(q, fingers)
        for link in (loaded.ee_link, *(j.child for j in joints)):
            T = mj.body_pose(mj.model.body(link).id)
            assert np.allclose(T, km.fk(q, link), atol=1e-9), link


def test_a_hold_in_mujoco_gives_the_hand_computed_torques() -> None:
    """A tool held at an offset grasp, under a known wrench at a point of the tool: MuJoCo's
    motor torques after the hold are g(q) (arm and tool) - J^T w, within 0.5 % of each
    joint's limit (the target is 5 %)."""
    loaded = load_task(SPECS / "screw_driving.yaml")
    km = _model(loaded)
    rng = np.random.default_rng(1)
    T_ee_tool = make_pose([0.0, 0.01, 0.05], rpy_to_matrix([0.3, 0.1, 0.2]))
    Q = np.asarray(loaded.robot.start_configuration) + rng.uniform(-0.6, 0.6, (6, 7))
    W = rng.uniform(-10.0, 10.0, (6, 6)) * [1, 1, 1, 0.3, 0.3, 0.3]
    point = np.array([0.02, 0.0, 0.1])
    tau = mujoco_holds(loaded, Q, T_ee_tool, point, W, seconds=0.5)
    mass = loaded.tool.mass
    com_ee = tuple((T_ee_tool @ np.append(mass.com_m, 1.0))[:3])
    lim = loaded.torque_limits()
    for q, w, t in zip(Q, W, tau, strict=True):
        p = (km.fk(q, loaded.ee_link) @ T_ee_tool @ np.append(point, 1.0))[:3]
        expected = km.static_torques(q, [Payload(loaded.ee_link, mass.mass_kg, com_ee)],
                                     link=loaded.ee_link, point_world=p, wrench_world=w)
        assert np.all(np.abs(t - expected) <= 0.005 * lim), (t - expected) / lim
    # and the wrench matters: without it the torques are g(q) alone, far from the above
    bare = mujoco_holds(loaded, Q[:1], T_ee_tool, point, np.zeros((1, 6)), seconds=0.5)
    assert np.max(np.abs(bare[0] - tau[0]) / lim) > 0.02


def test_simulate_engine_mujoco_runs_a_plan_with_the_same_json(planned: tuple[str, dict],
                                                               tmp_path: Path) -> None:
    """`tooluse simulate --engine mujoco` executes a real plan: it completes without a fault,
    its JSON has the keys PyBullet's has, and both simulators time the plan by one law (the
    same simulated duration). How far their torques agree is the cross-simulator table's
    question (issue 23), not asserted here."""
    _, record = planned
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(record))
    runner = CliRunner()
    mj = runner.invoke(app, ["simulate", str(plan), "--engine", "mujoco", "--json"])
    assert mj.exit_code == 0, mj.output
    pb = runner.invoke(app, ["simulate", str(plan), "--json"])
    assert pb.exit_code == 0, pb.output
    a, b = json.loads(mj.stdout), json.loads(pb.stdout)
    assert set(a) == set(b) and a["engine"] == "mujoco" and b["engine"] == "pybullet"
    assert a["completed"] and not a["torque_fault"]
    assert abs(a["sim_seconds"] - b["sim_seconds"]) < 0.05
    assert a["max_slip_mm"] == 0.0 and len(a["max_torque_ratio"]) == 7
