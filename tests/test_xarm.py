"""The xArm 6, a second robot from YAML alone (specs/robots/xarm6.yaml): its gripper's opening
table is the linkage's (FK of the finger meshes, independent of the table), its grasp frame is
the pads' centre, its allowed pairs are the ones always in contact, the hand closes on the
handle, and a built-in task plans on it for five
seeds, re-checked, the last plan accepted by the independent referee (tests/referee.py) and
executed in dynamics."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
import pytest
import trimesh
from typer.testing import CliRunner

from tests.referee import referee
from tooluse.cli import app
from tooluse.model.samplers import sample_grasp
from tooluse.spec.resolve import load_task
from tooluse.world.clearance import ROBOT_HULL_MARGIN_M
from tooluse.world.world import World

ROOT = Path(__file__).resolve().parents[1]
SCREW = ROOT / "specs" / "screw_driving.yaml"
DATA = Path(pybullet_data.getDataPath()) / "xarm"
GRIPPER = ["drive_joint", "left_finger_joint", "left_inner_knuckle_joint",
           "right_outer_knuckle_joint", "right_finger_joint", "right_inner_knuckle_joint"]
runner = CliRunner()


class Linkage:
    """The xArm URDF in a client of its own: every gripper joint at one drive value (the
    URDF's <mimic>, multiplier 1), the pads' inner faces from the finger meshes."""

    def __init__(self) -> None:
        self.c = p.connect(p.DIRECT)
        self.r = p.loadURDF(str(DATA / "xarm6_with_gripper.urdf"), useFixedBase=True,
                            physicsClientId=self.c)
        n = p.getNumJoints(self.r, physicsClientId=self.c)
        info = [p.getJointInfo(self.r, j, physicsClientId=self.c) for j in range(n)]
        self.joint = {i[1].decode(): i[0] for i in info}
        self.link = {i[12].decode(): i[0] for i in info}
        self.mesh = {s: trimesh.load(DATA / "xarm_gripper" / "meshes" / f"{s}_finger.STL")
                     for s in ("left", "right")}

    def pose(self, link: str) -> np.ndarray:
        s = p.getLinkState(self.r, self.link[link], computeForwardKinematics=1,
                           physicsClientId=self.c)
        T = np.eye(4)
        T[:3, :3] = np.reshape(p.getMatrixFromQuaternion(s[5]), (3, 3))
        T[:3, 3] = s[4]
        return T

    def pads(self, values: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """The vertices (k, 3) of the left and right finger meshes in link6's frame."""
        for name, v in zip(GRIPPER, values, strict=True):
            p.resetJointState(self.r, self.joint[name], v, physicsClientId=self.c)
        T6 = np.linalg.inv(self.pose("link6"))
        out = []
        for side in ("left", "right"):
            V = self.mesh[side].vertices
            out.append((T6 @ self.pose(f"{side}_finger") @ np.c_[V, np.ones(len(V))].T).T[:, :3])
        return out[0], out[1]

    def opening(self, values: list[float]) -> float:
        left, right = self.pads(values)
        return float(left[:, 1].min() - right[:, 1].max())


@pytest.fixture(scope="module")
def linkage() -> Linkage:
    out = Linkage()
    yield out
    p.disconnect(out.c)


@pytest.fixture(scope="module")
def loaded():
    return load_task(SCREW, robot="xarm6")


def test_the_opening_table_is_the_linkage(linkage: Linkage, loaded) -> None:
    grip = loaded.robot.gripper
    rows = grip.opening.rows
    # at the rows and half-way between them (where the table interpolates), the pads are
    # where the table says to 0.05 mm
    for a, b in itertools.pairwise(rows):
        for w in (a.opening_m, 0.5 * (a.opening_m + b.opening_m)):
            assert linkage.opening(grip.joint_values(w)) == pytest.approx(w, abs=5e-5)
    # the World puts the joints there too
    with World(loaded) as world:
        for w in (0.02, 0.03, grip.max_opening_m):
            world.set_finger_opening(w)
            assert linkage.opening(world.finger_positions) == pytest.approx(w, abs=5e-5)


def test_the_grasp_frame_is_the_pads_centre(linkage: Linkage, loaded) -> None:
    """What the robot file says of its TCP: the centre of the pad faces to 0.6 mm for openings
    of 18-35 mm (the tools' grips are 20 and 30 mm), sunk to 142 mm along z fully open."""
    grip = loaded.robot.gripper
    tcp = np.asarray(loaded.robot.end_effector_offset.xyz)

    def centre(w: float) -> np.ndarray:
        left, right = linkage.pads(grip.joint_values(w))
        faces = [left[left[:, 1] < left[:, 1].min() + 1e-5],
                 right[right[:, 1] > right[:, 1].max() - 1e-5]]
        return 0.5 * (faces[0].mean(axis=0) + faces[1].mean(axis=0))

    for w in (0.018, 0.020, 0.025, 0.030, 0.035):
        assert np.linalg.norm(centre(w) - tcp) < 6e-4, (w, centre(w))
    assert centre(grip.max_opening_m)[2] == pytest.approx(0.142, abs=5e-4)


def test_the_allowed_pairs_are_those_always_within_the_clearance(loaded) -> None:
    """The robot file's allowed_collisions: over 50 random configurations and openings, every
    listed pair of links is within the planner's clearance between robot links (0.2 mm, by
    PyBullet's closest points, its hull margin added back) in all of them, and every other
    pair is clear in at least 40 of them (so none that always touches is missing)."""
    limit = 2.0 * loaded.task.planner.clearance_m
    with World(loaded) as world:
        c, r = world.client, world.robot_id
        links = sorted(world.link_index.values())
        rng = np.random.default_rng(0)
        near: dict[frozenset[str], int] = {}
        for _ in range(50):
            world.set_finger_opening(rng.uniform(0.0, loaded.robot.gripper.max_opening_m))
            world.set_configuration(rng.uniform(np.maximum(world.lower, -np.pi),
                                                np.minimum(world.upper, np.pi)))
            for a, b in itertools.combinations(links, 2):
                pts = c.getClosestPoints(r, r, 0.001, a, b)
                if pts and min(q[8] for q in pts) + 2 * ROBOT_HULL_MARGIN_M < limit:
                    key = frozenset((world.link_name[a], world.link_name[b]))
                    near[key] = near.get(key, 0) + 1
    listed = {frozenset(pair) for pair in loaded.robot.allowed_collisions}
    assert {tuple(sorted(p)): near.get(p, 0) for p in listed if near.get(p, 0) < 50} == {}
    assert max(n for p, n in near.items() if p not in listed) <= 10


def test_the_hand_closes_on_the_handle(loaded) -> None:
    """Holding the screwdriver at grasps of its grasp set (both grips, 20 and 30 mm), the pads
    touch the handle (within 0.01 mm, PyBullet's hull margin added back) and the knuckles and
    the gripper base stay at least 5 mm clear of it."""
    with World(loaded) as world:
        c = world.client

        def gap(link: str) -> float:
            pts = c.getClosestPoints(world.robot_id, world.tool_id, 0.05,
                                     world.link_index[link], -1)
            return min(q[8] for q in pts) + ROBOT_HULL_MARGIN_M if pts else 0.05

        widths = set()
        for seed in range(4):
            G = sample_grasp(loaded, np.random.default_rng(seed))
            world.attach_tool(G.T_ee_tool)
            widths.add(round(world.grip_width(G.T_ee_tool), 6))
            for pad in ("left_finger", "right_finger"):
                assert abs(gap(pad)) < 1e-5, (seed, pad, gap(pad))
            for link in ("left_inner_knuckle", "right_inner_knuckle", "left_outer_knuckle",
                         "right_outer_knuckle", "xarm_gripper_base_link"):
                assert gap(link) > 5e-3, (seed, link, gap(link))
        assert widths == {0.02, 0.03}
        assert world.finger_links == ["robot.left_finger", "robot.right_finger"]


def test_screw_driving_plans_on_the_xarm_for_five_seeds(tmp_path: Path) -> None:
    for seed in range(5):
        out = tmp_path / f"plan_{seed}.json"
        res = runner.invoke(app, ["plan", "screw_driving", "--robot", "xarm6", "--seed",
                                  str(seed), "--out", str(out), "--json"])
        assert res.exit_code == 0, res.output
        plan = json.loads(out.read_text())
        assert plan["recheck"]["ok"] and plan["robot_file"].endswith("xarm6.yaml")
        assert plan["arm_joints"] == [f"joint{i}" for i in range(1, 7)]
    # the referee (16 s a plan) replays the last one, with the robot the plan records
    report = referee(out)
    assert report["ok"], report["problems"]
    # a plan of the xArm executes in dynamics (fixed grasp) without a fault; friction
    # contact is refused: the linkage has no one joint whose force is the grip
    res = runner.invoke(app, ["simulate", str(out), "--json"])
    assert res.exit_code == 0, res.output
    sim = json.loads(res.stdout)
    assert sim["completed"] and not sim["torque_fault"]
    res = runner.invoke(app, ["simulate", str(out), "--contact", "friction"])
    assert res.exit_code == 2 and "prismatic fingers" in res.output


def test_an_unknown_robot_names_the_valid_ones(tmp_path: Path) -> None:
    res = runner.invoke(app, ["plan", "screw_driving", "--robot", "ur5",
                              "--out", str(tmp_path / "p.json")])
    assert res.exit_code == 2
    assert "unknown robot 'ur5'" in res.output and "xarm6" in res.output
    assert not (tmp_path / "p.json").exists()
