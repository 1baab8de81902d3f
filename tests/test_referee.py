"""The independent referee (tests/referee.py): real plans pass, broken plans fail for the
right reason, and its physics agrees with PyBullet's. tooluse only *produces* plans here; the
referee itself never imports it."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
import pytest

from tests.referee import (
    PENETRATION_TOL_M,
    RefereeWorld,
    expected_roles,
    frechet,
    in_tsr,
    load_specs,
    make_pose,
    referee,
    rpy_matrix,
    tool_parts,
    yaml_pose,
)
from tooluse.engine.solve import solve_task

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
REAL_TASKS = ("knife_cutting", "screw_driving")
# Shoulder forward, elbow open, wrist down: the hand ends 10 cm below the table top.
Q_THROUGH_TABLE = [0.0, 1.6, 0.0, -0.5, 0.0, 2.0, 0.785]


@pytest.fixture(scope="module")
def plans(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Fresh seed-0 plans of the real tasks, written as plan.json files."""
    out = {}
    for task in REAL_TASKS:
        outcome = solve_task(SPECS / f"{task}.yaml", seed=0)
        assert outcome.plan.status == "solved", outcome.problems
        out[task] = tmp_path_factory.mktemp(task) / "plan.json"
        out[task].write_text(json.dumps(outcome.record))
    return out


@pytest.fixture(scope="module")
def world() -> RefereeWorld:
    w = RefereeWorld(load_specs(SPECS / "knife_cutting.yaml"))
    yield w
    w.close()


def tampered(plan: Path, tmp_path: Path, edit: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    """Referee a copy of ``plan`` changed by ``edit``."""
    record = json.loads(plan.read_text())
    edit(record)
    out = tmp_path / "tampered.json"
    out.write_text(json.dumps(record))
    return referee(out)


def test_the_referee_shares_no_code_with_tooluse() -> None:
    source = (ROOT / "tests" / "referee.py").read_text()
    roots = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0 and node.module, "no relative imports"
            roots.add(node.module.split(".")[0])
    assert roots - set(sys.stdlib_module_names) == {"numpy", "pybullet", "pybullet_data",
                                                    "trimesh", "yaml"}
    assert not roots & {"tooluse", "tests", "importlib"} and "__import__" not in source


@pytest.mark.parametrize("task", REAL_TASKS)
def test_a_real_plan_passes_and_the_referee_agrees_with_its_figures(
        task: str, plans: dict[str, Path]) -> None:
    record = json.loads(plans[task].read_text())
    report = referee(plans[task])
    assert report["ok"] and report["problems"] == [], report["problems"]
    assert report["deepest_penetration_m"] <= PENETRATION_TOL_M
    assert report["samples"] > 1000  # every path, densely
    action = next(v for v in record["values"].values() if v["kind"] == "action")
    assert report["worst_frechet_m_at_action_frame"] == pytest.approx(
        action["frechet_m_at_action_frame"], abs=1e-3)
    assert report["frechet_position_m_at_action_frame"] <= \
        report["worst_frechet_m_at_action_frame"] + 1e-12
    # the plan's figure is at the waypoints; the referee's at the dense samples too
    assert report["peak_torque_ratio"] == pytest.approx(
        max(record["summary"]["peak_torque_ratio"]), rel=0.03)
    json.dumps(report)  # serialisable


def test_a_waypoint_moved_2cm_off_the_tool_path_fails_the_frechet_check(
        plans: dict[str, Path], tmp_path: Path) -> None:
    def move(record: dict[str, Any]) -> None:
        """Move the middle waypoint's action frame 2 cm across the cut (horizontally, at
        right angles to the path there), by the least joint motion that does (tooluse's FK
        builds the tampering; the referee judges it with its own)."""
        from tooluse.engine.plan_file import PlanFile, planned_action
        from tooluse.spec import load_task
        from tooluse.world import World

        loaded = load_task(SPECS / "knife_cutting.yaml")
        action = next(v for v in record["values"].values() if v["kind"] == "action")
        T_ee_action = planned_action(PlanFile.model_validate(record), loaded).action.T_ee_action
        Q = np.array(action["joint_path"])
        i = len(Q) // 2
        with World(loaded) as w:
            def at(q: np.ndarray) -> np.ndarray:
                return (w.fk(q) @ T_ee_action)[:3, 3]

            J = np.column_stack([(at(Q[i] + 1e-6 * e) - at(Q[i] - 1e-6 * e)) / 2e-6
                                 for e in np.eye(len(Q[i]))])
            along = at(Q[i + 1]) - at(Q[i - 1])
        across = np.cross(along, [0.0, 0.0, 1.0])
        dq = np.linalg.pinv(J) @ (0.02 * across / np.linalg.norm(across))
        action["joint_path"][i] = (Q[i] + dq).tolist()

    report = tampered(plans["knife_cutting"], tmp_path, move)
    assert not report["ok"]
    assert any("Fréchet" in x and "exceeds" in x for x in report["problems"]), report["problems"]
    assert 0.01 < report["worst_frechet_m_at_action_frame"] < 0.03


def test_a_free_motion_through_the_table_fails_naming_the_pair(
        plans: dict[str, Path], tmp_path: Path) -> None:
    def dip(record: dict[str, Any]) -> None:
        path = record["values"]["xi_m"]
        i = next(i for i, s in enumerate(path["segments"]) if s["kind"] == "free")
        at = path["segments"][i]["start"] + 1  # a new configuration inside the free segment
        path["joint_path"].insert(at, Q_THROUGH_TABLE)
        path["tool_xyz_qxyzw"].insert(at, path["tool_xyz_qxyzw"][at])
        path["segments"][i]["end"] += 1
        for s in path["segments"][i + 1:]:
            s["start"] += 1
            s["end"] += 1

    report = tampered(plans["knife_cutting"], tmp_path, dip)
    assert not report["ok"]
    hits = [x for x in report["problems"] if x.startswith("xi_m segment 1 'free space'")
            and "table penetrate" in x]
    assert hits, report["problems"]
    assert "table" in report["deepest_pair"] and report["deepest_penetration_m"] > 0.01


def test_a_free_segment_relabelled_as_a_lift_to_claim_contacts_fails(
        plans: dict[str, Path], tmp_path: Path) -> None:
    def relabel(record: dict[str, Any]) -> None:
        record["values"]["xi_m"]["segments"][1].update(
            kind="straight", label="lift out of the holder", allowed_contacts=[["tool", "holder"]])
        record["values"]["xi_g"]["segments"][0]["allowed_contacts"] = [["robot", "table"]]

    problems = tampered(plans["knife_cutting"], tmp_path, relabel)["problems"]
    assert any("xi_m segment 1" in x and "expected a 'free' segment" in x for x in problems)
    assert any("xi_m segment 1" in x and "not the straight 'lift' motion" in x for x in problems)
    assert any("xi_m segment 1" in x and "the plan allows [['holder', 'tool']], the spec []" in x
               for x in problems)
    assert any("xi_g segment 0" in x and "the plan allows [['robot', 'table']]" in x
               for x in problems)


def test_a_changed_input_file_fails_the_hash_check(spec_copy: Path, tmp_path: Path) -> None:
    outcome = solve_task(spec_copy / "knife_cutting.yaml", seed=0)
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(outcome.record))
    tool = spec_copy / "tools" / "knife.yaml"
    tool.write_text(tool.read_text() + "\n# edited after planning\n")
    report = referee(plan)
    assert not report["ok"]
    assert any(x.startswith("input tool tools/knife.yaml: SHA-256 differs") for x in
               report["problems"]), report["problems"]


def test_the_allowed_contacts_follow_the_documented_rules() -> None:
    roles = expected_roles(load_specs(SPECS / "knife_cutting.yaml"))
    part = {frozenset(("tool", "sheet")), frozenset(("tool", "cutting_block"))}
    assert roles["xi_g"] == {"last": ("approach", set())}  # the grasp stage allows nothing
    assert roles["xi_m"] == {"first": ("lift", {frozenset(("tool", "holder"))}),
                             "last": ("onto", part)}
    assert roles["xi_p"] == {"first": ("off", part),
                             "last": ("lower", {frozenset(("tool", "holder"))})}
    assert roles["xi_a"] == {"action": ("action", part)}


def test_the_torque_model_matches_pybullet_dynamics(world: RefereeWorld) -> None:
    """A point mass on the end-effector link, through the referee's Jacobian, against
    calculateInverseDynamics of a robot whose link carries that mass; a couple against the two
    forces that make it; a force at an offset point against virtual work by finite
    differences."""
    loaded = RefereeWorld(world.specs)
    try:  # the mass goes on before the first inverse dynamics call (PyBullet caches the tree)
        m = 0.8
        p.changeDynamics(loaded.robot, loaded.ee, mass=m, physicsClientId=loaded.c)
        rng = np.random.default_rng(0)
        start = np.asarray(world.specs.robot["start_configuration"])
        for _ in range(3):
            q = start + rng.uniform(-0.4, 0.4, 7)
            T_ee = world.set_state(q, 0.03, None)
            loaded.set_state(q, 0.03, None)
            com = np.array(p.getLinkState(world.robot, world.ee, computeForwardKinematics=1,
                                          physicsClientId=world.c)[0])
            mine = world.static_torques([(com, np.array([0.0, 0.0, -m * 9.81]), np.zeros(3))])
            assert mine == pytest.approx(loaded.static_torques([]), abs=1e-6)
            f, a = rng.normal(size=3) * 5, T_ee[:3, 3] + rng.normal(size=3) * 0.1
            b = a + rng.normal(size=3) * 0.05
            forces = world.static_torques([(a, f, np.zeros(3)), (b, -f, np.zeros(3))], False)
            couple = world.static_torques([(T_ee[:3, 3], np.zeros(3), np.cross(a - b, f))], False)
            # the link frame PyBullet reports is float32 (about 1e-7 relative)
            assert forces == pytest.approx(couple, abs=1e-7)
            # virtual work: tau_i = -f . dp/dq_i for a force f at a point fixed in the hand
            local = np.array([0.05, -0.02, 0.12, 1.0])
            tau = world.static_torques([((T_ee @ local)[:3], f, np.zeros(3))], False)
            h, fd = 3e-3, []  # PyBullet link frames are float32: not too small a step
            for i in range(7):
                dq = np.eye(7)[i] * h
                dp = (world.set_state(q + dq, 0.03, None) @ local)[:3] - \
                    (world.set_state(q - dq, 0.03, None) @ local)[:3]
                fd.append(-f @ dp / (2 * h))
            assert tau == pytest.approx(np.array(fd), abs=3e-4)
    finally:
        loaded.close()


def test_the_measured_collision_margin_is_1mm(world: RefereeWorld) -> None:
    assert world.margins["robot"] == pytest.approx(1e-3, abs=1e-6)
    # links whose PyBullet hull lies a little inside the lowest mesh vertex measure less
    assert all(0.95e-3 < m < 1.0 + 1e-6 for m in world.link_margins.values())
    assert world.margins["tool"] == pytest.approx(1e-3, abs=1e-6)
    assert all(abs(world.margins[f]) < 1e-9 for f in world.fixtures)  # meshes, boxes: exact


def test_the_tool_surfaces_are_exact_convex_decompositions() -> None:
    for tool in ("knife", "screwdriver", "hammer", "wrench"):
        _, fidelity = tool_parts(ROOT / "tools_stl" / f"{tool}.stl")
        assert fidelity["cells_volume_over_stl"] == pytest.approx(1.0, abs=1e-8), tool
        assert fidelity["cells_with_centroid_outside_stl"] == 0, tool


def test_tsr_membership_follows_the_bounds() -> None:
    task = load_specs(SPECS / "knife_cutting.yaml").task
    family = task["grasp_set"][0]["chain"][0]  # slide +-50 mm along z, pitch +-45 degrees

    def grasp(xyz: list[float], rpy: list[float]) -> np.ndarray:
        return make_pose(xyz, rpy_matrix(rpy)) @ yaml_pose(family["Tw_e"])

    assert in_tsr(family, grasp([0, 0, 0.03], [0, 0.5, 0]))
    assert in_tsr(family, grasp([0, 0, -0.05], [0, -0.785, 0]))
    assert not in_tsr(family, grasp([0, 0, 0.03], [0, 0.9, 0]))
    assert not in_tsr(family, grasp([0, 0, 0.06], [0, 0, 0]))
    assert not in_tsr(family, grasp([0, 0, 0], [0.1, 0, 0]))
    start = task["tool_start"]["chain"][0]  # 5 mm before the line, +-0.15 rad of heading
    assert in_tsr(start, make_pose([-0.003, 0, 0], rpy_matrix([0, 0, 0.1])))
    assert not in_tsr(start, make_pose([0.001, 0, 0]))


def test_the_discrete_frechet_distance() -> None:
    def metric(a: float, b: float) -> float:
        return abs(a - b)

    assert frechet([0.0, 1.0, 2.0], [0.0, 2.0], metric) == 1.0
    assert frechet([0.0, 2.0, 0.0], [0.0, 0.0], metric) == 2.0


def test_the_command_line_reports_every_plan_and_the_worst(plans: dict[str, Path]) -> None:
    out = subprocess.run([sys.executable, "-m", "tests.referee", str(plans["knife_cutting"])],
                         cwd=ROOT, capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout[out.stdout.index("{"):])
    report = summary["plans"][str(plans["knife_cutting"])]
    assert summary["ok"] and report["ok"] and "detail" not in report
    assert summary["worst_frechet_plan"] == str(plans["knife_cutting"])
    assert summary["deepest_penetration_m"] == report["deepest_penetration_m"]


# -- the force plan ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def force_plans(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Seed-0 plans at the hard level: the hammer (its fulcrum a contact with friction), the
    wrench (its nut a bilateral set) and the wrench with the thesis's loads."""
    out = {}
    for key, task, loads in (("hammer", "hammer_pulling", None), ("wrench", "wrench_turning", None),
                             ("wrench_thesis", "wrench_turning", "thesis")):
        outcome = solve_task(SPECS / f"{task}.yaml", seed=0, level="hard", loads=loads)
        assert outcome.plan.status == "solved", outcome.problems
        out[key] = tmp_path_factory.mktemp(key) / "plan.json"
        out[key].write_text(json.dumps(outcome.record))
    return out


@pytest.mark.parametrize("key", ["hammer", "wrench", "wrench_thesis"])
def test_the_referee_checks_the_force_plan_in_its_own_terms(
        key: str, force_plans: dict[str, Path]) -> None:
    """Equilibrium with the referee's own weight, work and reaction points, the pads in their
    cones, the torques from its own dynamics: all agree with the plan to 1e-5."""
    record = json.loads(force_plans[key].read_text())
    report = referee(force_plans[key])
    assert report["ok"], report["problems"]
    res = report["force_residuals"]
    assert res["equilibrium"] < 1e-5 and res["torque"] < 1e-5 and res["cone"] < 1e-6, res
    assert report["force_peak_torque_ratio"] == pytest.approx(
        max(record["summary"]["peak_torque_ratio"]), rel=1e-6)
    assert record["load_model"] == ("thesis" if key == "wrench_thesis" else "statics")
    assert report["least_critical_scale"]["joint"] >= 1.0


def _pad_push(record: dict[str, Any]) -> None:
    record["force_plan"]["waypoints"][3]["pads"][0][0] += 5.0  # 5 N more squeeze


def _slide(record: dict[str, Any]) -> None:
    f = record["force_plan"]["waypoints"][6]["reactions"]["contacts"]["fulcrum"]
    f[0] *= 4.0  # the claw's back slides on the block


def _torque(record: dict[str, Any]) -> None:
    record["force_plan"]["waypoints"][2]["joint_torques"][3] += 0.5


def _hand(record: dict[str, Any]) -> None:
    record["force_plan"]["waypoints"][8]["hand_wrench"][1] += 2.0


def _drop(record: dict[str, Any]) -> None:
    record["force_plan"] = None


@pytest.mark.parametrize(("edit", "says"), [
    (_pad_push, "pads do not give"), (_slide, "friction cone"), (_torque, "joint torques"),
    (_hand, "not in equilibrium"), (_drop, "no force plan")])
def test_the_referee_rejects_a_tampered_force_plan(edit: Callable[[dict[str, Any]], None],
                                                   says: str, force_plans: dict[str, Path],
                                                   tmp_path: Path) -> None:
    report = tampered(force_plans["hammer"], tmp_path, edit)
    assert not report["ok"]
    assert any(says in x for x in report["problems"]), report["problems"]
