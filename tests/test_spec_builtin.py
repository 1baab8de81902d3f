"""The built-in specs load, agree with the meshes, and place the tools where the physics says."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import trimesh
import yaml

from tooluse.geometry.mass import mass_properties
from tooluse.geometry.se3 import invert
from tooluse.spec import load_task, parse_spec, validate_paths
from tooluse.spec.schema import json_schema, markdown_reference
from tooluse.tools.build import features

from .conftest import ROOT, SPECS, TASKS


def all_spec_files() -> list[Path]:
    return sorted(SPECS.rglob("*.yaml"))


def test_every_builtin_spec_file_is_valid() -> None:
    report = validate_paths([SPECS])
    assert len(report.files) == len(all_spec_files()) >= 13
    assert report.problems == []


@pytest.mark.parametrize("task", TASKS)
def test_every_task_loads_with_everything_it_names(task: str) -> None:
    loaded = load_task(SPECS / f"{task}.yaml")
    assert loaded.task.name == task
    assert loaded.tool_mesh_file.is_file() and loaded.urdf_file.is_file()
    assert all(p.is_file() for p in loaded.fixture_mesh_files.values())
    np.testing.assert_allclose(loaded.torque_limits(), [87, 87, 87, 87, 12, 12, 12])
    poses = loaded.task.tool_path.poses()
    assert poses.shape[1:] == (4, 4) and len(poses) >= 2
    np.testing.assert_allclose(poses[0], np.eye(4), atol=1e-12)
    assert set(loaded.task.wrench.levels) >= {"none", "easy", "hard"}


def test_json_schema_accepts_every_builtin_spec_and_rejects_a_typo() -> None:
    schema = json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in all_spec_files():
        data = yaml.safe_load(path.read_text())
        errors = list(validator.iter_errors(data))
        assert errors == [], f"{path}: {errors[0].message if errors else ''}"
    bad = yaml.safe_load((SPECS / "tools" / "hammer.yaml").read_text())
    bad["mesh_scal"] = 0.001
    assert list(validator.iter_errors(bad))


def test_spec_reference_doc_is_generated_from_the_models() -> None:
    doc = (ROOT / "docs" / "spec-reference.md").read_text()
    assert doc == markdown_reference() + "\n", "run: tooluse schema --markdown --out " \
        "docs/spec-reference.md"
    assert "## TaskSpec" in doc and "`friction_model`" in doc
    json.dumps(json_schema())


@pytest.mark.parametrize("tool", ["hammer", "screwdriver", "wrench", "knife"])
def test_tool_mass_properties_agree_with_the_mesh_and_material(tool: str) -> None:
    parsed, problems = parse_spec(SPECS / "tools" / f"{tool}.yaml")
    assert parsed is not None, problems
    spec = parsed.spec
    assert spec.mass.source == "mesh"
    mesh = trimesh.load_mesh(SPECS / "tools" / spec.mesh)
    mp = mass_properties(mesh, spec.material.density_kg_m3, spec.material.infill)
    assert spec.mass.mass_kg == pytest.approx(mp.mass_kg, rel=1e-4)
    np.testing.assert_allclose(spec.mass.com_m, mp.com_m, atol=1e-6)
    np.testing.assert_allclose(spec.mass.inertia_kg_m2, mp.inertia_kg_m2, rtol=1e-3, atol=1e-9)


ACTION_FEATURE = {"hammer": ("claw", "claw"), "screwdriver": ("tip", "tip"),
                  "wrench": ("jaw", "jaw_center"), "knife": ("edge", "edge_mid")}


@pytest.mark.parametrize("tool", list(ACTION_FEATURE))
def test_action_frames_sit_on_the_mesh_features(tool: str) -> None:
    parsed, _ = parse_spec(SPECS / "tools" / f"{tool}.yaml")
    assert parsed is not None
    frame, feature = ACTION_FEATURE[tool]
    T = parsed.spec.action_frames[frame].pose.matrix()
    np.testing.assert_allclose(T[:3, 3] * 1000.0, features()[tool][feature], atol=1e-5)


def test_tool_rest_poses_match_the_holder_pockets() -> None:
    for task in TASKS:
        loaded = load_task(SPECS / f"{task}.yaml")
        rest = loaded.scene.tool_rest
        holder = next(f for f in loaded.scene.fixtures if f.name == rest.fixture)
        assert holder.shape.mesh.endswith(f"holder_{loaded.tool.name}.stl")
        T_mm = np.array(features()[f"holder_{loaded.tool.name}"]["T_holder_tool_rest"])
        T = rest.pose.matrix()
        np.testing.assert_allclose(T[:3, :3], T_mm[:3, :3], atol=1e-9)
        np.testing.assert_allclose(T[:3, 3] * 1000.0, T_mm[:3, 3], atol=1e-6)


def _tool_at_start(task: str) -> tuple[object, trimesh.Trimesh, np.ndarray]:
    """The tool mesh (m) placed at the nominal start pose (TSR displacement zero)."""
    loaded = load_task(SPECS / f"{task}.yaml")
    ts = loaded.task.tool_start
    T_world_action = loaded.scene.frame_pose(ts.relative_to)
    for tsr in ts.chain:
        T_world_action = T_world_action @ tsr.T0_w.matrix() @ tsr.Tw_e.matrix()
    T_tool_action = loaded.tool.action_frames[ts.action_frame].pose.matrix()
    mesh = trimesh.load_mesh(loaded.tool_mesh_file)
    mesh.apply_scale(loaded.tool.mesh_scale)
    mesh.apply_transform(T_world_action @ invert(T_tool_action))
    return loaded, mesh, T_world_action


def test_hammer_start_rests_the_claw_back_on_the_block_and_rolls_without_sinking() -> None:
    loaded, mesh, T_wa = _tool_at_start("hammer_pulling")
    block_top = loaded.scene.frame_pose("nail_block.nail_entry")[2, 3]
    assert mesh.bounds[0][2] == pytest.approx(block_top, abs=2e-4)  # touches, 48-gon facets
    assert T_wa[2, 2] == pytest.approx(1.0)  # claw z (nail axis) points up
    # rolling keeps the lowest point on the block and lifts the claw point
    poses = loaded.task.tool_path.poses()
    for T_start_action in poses[1:]:
        moved = mesh.copy()
        moved.apply_transform(T_wa @ T_start_action @ invert(T_wa))
        assert moved.bounds[0][2] == pytest.approx(block_top, abs=5e-4)
    rise = (T_wa @ poses[-1])[2, 3] - T_wa[2, 3]
    assert rise == pytest.approx(0.04533 * (1 - np.cos(np.pi / 4)), abs=1e-4)


def test_screwdriver_tip_sits_in_the_slot_and_knife_edge_on_the_sheet() -> None:
    loaded, mesh, T_wa = _tool_at_start("screw_driving")
    slot = loaded.scene.frame_pose("screw_block.slot")
    np.testing.assert_allclose(T_wa[:3, 3], slot[:3, 3], atol=1e-9)
    assert mesh.bounds[0][2] == pytest.approx(slot[2, 3], abs=1e-6)  # the blade edge is lowest
    loaded, mesh, T_wa = _tool_at_start("knife_cutting")
    sheet_top = loaded.scene.frame_pose("cutting_block.cut_start")[2, 3]
    assert mesh.bounds[0][2] == pytest.approx(sheet_top, abs=1e-6)
    end = T_wa @ loaded.task.tool_path.poses()[-1]
    assert end[2, 3] == pytest.approx(sheet_top - 0.003, abs=1e-5)  # 3 mm deep at the end


def test_wrench_jaw_is_coaxial_with_the_bolt() -> None:
    loaded, _, T_wa = _tool_at_start("wrench_turning")
    nut = loaded.scene.frame_pose("bolt_base.nut_center")
    np.testing.assert_allclose(T_wa[:3, 3], nut[:3, 3], atol=1e-9)
    np.testing.assert_allclose(T_wa[:3, 2], [0, 0, 1], atol=1e-9)


def test_builtin_tasks_are_found_by_name_from_any_directory(tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch
                                                            ) -> None:
    """`tooluse plan screw_driving` away from the checkout plans the built-in task, and the
    bench commands' default tasks are absolute paths."""
    from typer.testing import CliRunner

    from tooluse.cli import app
    from tooluse.cli.common import BUILTIN_TASKS
    from tooluse.spec.builtin import builtin_specs, task_file

    monkeypatch.chdir(tmp_path)
    assert task_file("knife_cutting") == builtin_specs() / "knife_cutting.yaml"
    assert task_file("knife_cutting.yaml").is_file()
    assert task_file("./mine.yaml") == Path("./mine.yaml")  # a path stays a path
    assert all(p.is_absolute() and p.is_file() for p in BUILTIN_TASKS)
    res = CliRunner().invoke(app, ["plan", "screw_driving", "--out", "plan.json", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "plan.json").read_text())["task"] == "screw_driving"
    res = CliRunner().invoke(app, ["plan", "screwdriving", "--out", "plan.json"])
    assert res.exit_code == 2 and "no built-in task 'screwdriving'" in res.output
    assert "did you mean screw_driving?" in res.output


def test_the_wheel_ships_the_builtin_specs_and_their_meshes(tmp_path: Path) -> None:
    """pyproject.toml's force-include puts specs/ and tools_stl/ in the wheel under
    tooluse/_builtin/, side by side as in the checkout (the specs' mesh paths are relative)."""
    import subprocess
    import sys
    import zipfile

    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                           str(tmp_path), str(ROOT)], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (wheel,) = tmp_path.glob("tooluse-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for task in TASKS:
        assert f"tooluse/_builtin/specs/{task}.yaml" in names
    for p in (ROOT / "tools_stl").glob("*.stl"):
        assert f"tooluse/_builtin/tools_stl/{p.name}" in names
    for p in (ROOT / "specs").rglob("*.yaml"):
        assert f"tooluse/_builtin/specs/{p.relative_to(ROOT / 'specs')}" in names
