"""plan.json is a complete record of the plan (issue 10), in the documented format."""

from __future__ import annotations

import copy
from collections.abc import Iterator
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import trimesh

from tooluse.engine.plan_file import input_files, plan_json_schema, plan_markdown, spec_hash
from tooluse.engine.solve import SolveOutcome, solve_task
from tooluse.geometry.se3 import quat_xyzw_to_matrix
from tooluse.spec import load_task
from tooluse.world import World

from .conftest import ROOT, SPECS


@pytest.fixture(scope="module")
def solved() -> Iterator[tuple[SolveOutcome, World]]:
    world = World(load_task(SPECS / "wrench_turning.yaml"))
    outcome = solve_task(SPECS / "wrench_turning.yaml", seed=0, world=world)
    assert outcome.plan.status == "solved"
    yield outcome, world
    world.close()


def test_the_plan_format_doc_is_generated_from_the_models() -> None:
    assert (ROOT / "docs" / "plan-format.md").read_text() == plan_markdown() + "\n"


def test_the_schema_refuses_a_record_with_a_field_missing_or_wrong(
        solved: tuple[SolveOutcome, World]) -> None:
    record = solved[0].record
    validator = jsonschema.Draft202012Validator(plan_json_schema())
    validator.validate(record)
    for broken in ("no inputs", "bad hash", "segment without gripper", "stray field"):
        r = copy.deepcopy(record)
        if broken == "no inputs":
            del r["inputs"]
        elif broken == "bad hash":
            r["spec_sha256"] = "not a hash"
        elif broken == "segment without gripper":
            del r["values"]["xi_m"]["segments"][0]["gripper"]
        else:
            r["values"]["xi_m"]["speed"] = 1.0
        assert not validator.is_valid(r), broken


def test_inputs_are_every_file_the_plan_depends_on(solved: tuple[SolveOutcome, World]) -> None:
    record = solved[0].record
    roles = [i["role"] for i in record["inputs"]]
    assert roles[:5] == ["task", "robot", "tool", "scene", "urdf"]
    meshes = [i["path"] for i in record["inputs"] if i["role"] == "urdf_mesh"]
    assert len(meshes) == 18 and any(p.endswith("collision/hand.obj") for p in meshes)
    assert all(p.startswith("pybullet_data:franka_panda/") for p in meshes)
    assert "tool_mesh" in roles
    fixtures = {r.split(":")[1] for r in roles if r.startswith("fixture_mesh:")}
    scene = load_task(SPECS / "wrench_turning.yaml").scene
    assert fixtures == {f.name for f in scene.fixtures if f.shape.type == "mesh"}


def test_the_spec_hash_changes_when_a_fixture_mesh_does(spec_copy: Path) -> None:
    task = spec_copy / "wrench_turning.yaml"
    loaded = load_task(task)
    before = spec_hash(loaded)
    path = dict(input_files(loaded))["fixture_mesh:holder"]
    assert path.is_relative_to(spec_copy.parent)  # the copy's
    mesh = trimesh.load_mesh(path)
    mesh.apply_translation([0.0, 0.0, 1e-3])  # a holder 1 µm higher (mesh in mm)
    mesh.export(path)
    assert spec_hash(load_task(task)) != before


def test_segments_say_the_gripper_and_the_execution_says_when_it_moves(
        solved: tuple[SolveOutcome, World]) -> None:
    outcome, world = solved
    record = outcome.record
    grasp = outcome.plan.assignment.grasp  # type: ignore[union-attr]
    width = world.grip_width(grasp.T_ee_tool)
    for name in record["execution_order"]:
        for seg in record["values"][name]["segments"]:
            g = seg["gripper"]
            if seg["held"]:
                assert g == {"state": "closed", "opening_m": pytest.approx(width), "grasp": "G"}
            else:
                assert g["state"] == "open" and g["grasp"] is None
    assert [(s["step"], s["variable"]) for s in record["execution"]] == [
        ("path", "xi_g"), ("close_gripper", "G"), ("path", "xi_m"), ("path", "xi_a"),
        ("path", "xi_p"), ("open_gripper", None)]
    labels = [s["label"] for s in record["values"]["xi_m"]["segments"]]
    assert labels == ["lift out of the holder", "free space",
                      "onto the part at the start of the action"]
    assert record["values"]["xi_m"]["segments"][1]["allowed_contacts"] == []


def test_tool_poses_are_where_the_tool_is(solved: tuple[SolveOutcome, World]) -> None:
    outcome, world = solved
    record = outcome.record
    grasp = outcome.plan.assignment.grasp  # type: ignore[union-attr]
    for name in ("xi_g", "xi_m"):
        value = record["values"][name]
        q = np.array(value["joint_path"])
        rows = np.array(value["tool_xyz_qxyzw"])
        assert rows.shape == (len(q), 7)
        for seg in value["segments"]:
            for i in range(seg["start"], seg["end"] + 1):
                T = world.fk(q[i]) @ grasp.T_ee_tool if seg["held"] else world.T_world_tool_rest
                np.testing.assert_allclose(rows[i, :3], T[:3, 3], atol=1e-9)
                np.testing.assert_allclose(quat_xyzw_to_matrix(rows[i, 3:]), T[:3, :3],
                                           atol=1e-9)
    assert record["values"]["xi_a"]["frechet_m_at_action_frame"] <= 0.01
    assert record["recheck"]["frechet_m_at_action_frame"] == pytest.approx(
        record["values"]["xi_a"]["frechet_m_at_action_frame"], abs=1e-9)
