"""A corpus of broken specs: each gives its own clear message (file, line, field) and exit 2."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tooluse.cli import app


@dataclass(frozen=True)
class Breakage:
    """Replace ``old`` by ``new`` in ``file``; expect one problem at the line of ``new``."""

    id: str
    file: str
    old: str
    new: str
    field: str
    message: tuple[str, ...]  # substrings of the message
    line_of: str | None = None  # text whose line the problem is on (default: ``new``)


CASES = [
    # the reaction of issue 20: what the part supplies besides the work
    Breakage("reaction-all-six", "wrench_turning.yaml",
             "bilateral: {forces: [x, y, z], moments: [x, y]}",
             "bilateral: {forces: [x, y, z], moments: [x, y, z]}", "wrench.reaction.bilateral",
             ("all six axes", "nothing for the hand")),
    Breakage("reaction-holds-the-work", "wrench_turning.yaml",
             "bilateral: {forces: [x, y, z], moments: [x, y]}",
             "bilateral: {forces: [x, y], moments: [z]}", "wrench.reaction",
             ("holds the work wrench of level", "nothing is left for the hand"),
             line_of="  reaction:"),
    Breakage("contact-negative-friction", "hammer_pulling.yaml",
             "        friction_coefficient: 0.3", "        friction_coefficient: -0.3",
             "wrench.reaction.contacts[0].friction_coefficient", ("greater than or equal to 0",)),
    Breakage("contact-unknown-fixture", "hammer_pulling.yaml", "        fixture: nail_block",
             "        fixture: nail_blok", "wrench.reaction.contacts[0].fixture",
             ("unknown fixture 'nail_blok'", "valid:", "nail_block")),
    Breakage("contact-off-the-part", "hammer_pulling.yaml", "        point: rolling",
             "        point: [0.02, 0.0, 0.01]", "wrench.reaction.contacts[0].point",
             ("from the surface of fixture 'nail_block'", "within 1 mm")),
    Breakage("contact-rolling-without-a-roll", "knife_cutting.yaml",
             "    bilateral: {forces: [y]}",
             "    bilateral: {forces: [y]}\n    contacts: [{name: c, fixture: sheet, point: "
             "rolling, normal: [0, 0, 1], friction_coefficient: 0.1}]",
             "wrench.reaction.contacts[0].point", ("point: rolling needs a roll tool path",
                                                   "got a line path"), line_of="contacts: ["),
    Breakage("profile-wrong-length", "hammer_pulling.yaml", "      profile: *withdrawal",
             "      profile: [1.0, 0.5]", "wrench.levels.hard.profile",
             ("expected 11 factors", "got 2")),
    Breakage("unknown-key", "tools/hammer.yaml", "mesh_scale: 0.001", "mesh_scal: 0.001",
             "mesh_scal", ("unknown field 'mesh_scal'", "valid fields:", "mesh_scale")),
    Breakage("wrong-type", "robots/panda.yaml", "grip_force_n: 70.0", "grip_force_n: strong",
             "gripper.grip_force_n", ("valid number", "got the string 'strong'")),
    Breakage("missing-mesh-file", "tools/hammer.yaml", "mesh: ../../tools_stl/hammer.stl",
             "mesh: ../../tools_stl/hamer.stl", "mesh", ("file not found", "hamer.stl")),
    Breakage("tsr-lower-above-upper", "hammer_pulling.yaml",
             "  - name: yfaces_from_px_a\n    chain:\n      - Tw_e: {rpy: [0.0, -1.570796327, "
             "0.0]}\n        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05]",
             "  - name: yfaces_from_px_a\n    chain:\n      - Tw_e: {rpy: [0.0, -1.570796327, "
             "0.0]}\n        Bw: [[0.0, 0.0], [0.0, 0.0], [0.05, -0.05]",
             "grasp_set[0].chain[0].Bw", ("row 2 (z)", "expected lower <= upper",
                                          "got [0.05, -0.05]"), line_of="Bw: [[0.0, 0.0], "
             "[0.0, 0.0], [0.05, -0.05]"),
    Breakage("unknown-robot", "hammer_pulling.yaml", "robot: panda", "robot: pandas", "robot",
             ("unknown robot 'pandas'", "valid names: panda")),
    Breakage("unknown-tool", "screw_driving.yaml", "tool: screwdriver", "tool: screwdrivr",
             "tool", ("unknown tool 'screwdrivr'", "hammer, knife, screwdriver, wrench")),
    Breakage("malformed-yaml", "knife_cutting.yaml", "tool: knife", "tool: [knife",
             "(yaml)", ("malformed YAML",), line_of="scene: knife_bench"),
    Breakage("missing-field", "wrench_turning.yaml", "  default: easy\n", "", "wrench.default",
             ("missing required field",), line_of="wrench:\n"),
    Breakage("unknown-action-frame", "knife_cutting.yaml", "action_frame: edge",
             "action_frame: blade", "tool_start.action_frame",
             ("unknown action frame 'blade'", "valid: edge")),
    Breakage("unknown-fixture-frame", "hammer_pulling.yaml", "relative_to: nail_block.nail_entry",
             "relative_to: nail_block.nail_top", "tool_start.relative_to",
             ("unknown frame 'nail_top'", "nail_block.nail_entry")),
    Breakage("unknown-joint", "robots/panda.yaml", "panda_joint6, panda_joint7]",
             "panda_joint6, panda_joint77]", "arm_joints[6]",
             ("unknown movable joint 'panda_joint77'", "panda_joint7")),
    Breakage("bad-path-type", "wrench_turning.yaml", "  type: screw\n", "  type: spiral\n",
             "tool_path.type", ("'arc'", "'roll'", "'spiral'")),
    Breakage("wrong-kind", "scenes/knife_bench.yaml", "kind: scene", "kind: scenery", "kind",
             ("unknown kind 'scenery'", "robot, tool, scene, task")),
    Breakage("duplicate-key", "tools/wrench.yaml", "mesh_scale: 0.001",
             "mesh_scale: 0.001\nmesh_scale: 0.002", "mesh_scale",
             ("duplicate key", "first given on line"), line_of="mesh_scale: 0.002"),
    Breakage("grip-above-max", "robots/panda.yaml", "grip_force_n: 70.0", "grip_force_n: 700.0",
             "gripper", ("expected at most max_grip_force_n = 140.0 N", "got 700.0 N"),
             line_of="gripper:"),
    Breakage("duplicate-fixture-name", "scenes/hammer_bench.yaml", "  - name: nail_block\n",
             "  - name: holder\n", "fixtures", ("expected distinct names", "holder twice"),
             line_of="fixtures:"),
    Breakage("unknown-contact-body", "screw_driving.yaml",
             "[[tool, screw_head], [tool, screw_block]]\n    - name: act",
             "[[tool, screw_hed], [tool, screw_block]]\n    - name: act",
             "skeleton.stages[1].allowed_contacts[0][1]",
             ("unknown body 'screw_hed'", "screw_head"), line_of="[[tool, screw_hed]"),
    Breakage("dependency-cycle", "hammer_pulling.yaml",
             "{name: G, kind: grasp, constraints", "{name: G, kind: grasp, depends_on: [xi_g], "
             "constraints", "skeleton", ("dependencies form a cycle", "G -> xi_g -> G"),
             line_of="skeleton:"),
    Breakage("constraint-on-wrong-variable", "knife_cutting.yaml",
             "{name: T, kind: tool_pose, constraints: [C1, C2]}",
             "{name: T, kind: tool_pose, constraints: [C1, C2, C3]}",
             "skeleton.variables[1].constraints[2]",
             ("'C3' cannot guard a tool_pose variable", "valid for tool_pose: C0, C1, C2")),
    Breakage("unknown-constraint", "knife_cutting.yaml",
             "{name: T, kind: tool_pose, constraints: [C1, C2]}",
             "{name: T, kind: tool_pose, constraints: [C1, C9]}",
             "skeleton.variables[1].constraints[1]",
             ("unknown constraint 'C9'", "valid: C0, C1, C2, C3, collision_free, torque, "
              "stable")),
    Breakage("constraint-twice", "knife_cutting.yaml",
             "{name: T, kind: tool_pose, constraints: [C1, C2]}",
             "{name: T, kind: tool_pose, constraints: [C1, C1]}",
             "skeleton.variables[1].constraints", ("expected distinct names", "C1 twice")),
    Breakage("transit-from-the-action", "wrench_turning.yaml",
             "{name: xi_g, kind: transit, depends_on: [G], from: start, to: grasp,",
             "{name: xi_g, kind: transit, depends_on: [G], from: action_start, to: grasp,",
             "skeleton.variables[3]",
             ("from: a transit path runs between start, grasp, got 'action_start'",)),
    Breakage("path-to-itself", "wrench_turning.yaml",
             "{name: xi_g, kind: transit, depends_on: [G], from: start, to: grasp,",
             "{name: xi_g, kind: transit, depends_on: [G], from: start, to: start,",
             "skeleton.variables[3]", ("expected two different configurations",)),
    Breakage("action-without-its-tool-pose", "hammer_pulling.yaml",
             "{name: xi_a, kind: action, depends_on: [G, T],",
             "{name: xi_a, kind: action, depends_on: [G],", "skeleton",
             ("variable 'xi_a': expected it to depend on 'T' (kind tool_pose)",),
             line_of="skeleton:"),
    Breakage("grasp-not-the-root", "hammer_pulling.yaml",
             "{name: G, kind: grasp, constraints", "{name: G, kind: grasp, depends_on: [T], "
             "constraints", "skeleton", ("the grasp is the root of the graph",),
             line_of="skeleton:"),
    Breakage("a-field-nothing-reads", "hammer_pulling.yaml", "  n_tool_poses: 10\n",
             "  n_tool_poses: 10\n  ik_attempts: 50\n", "planner.ik_attempts",
             ("unknown field 'ik_attempts'",), line_of="ik_attempts"),
]


def _line_of(text: str, needle: str) -> int:
    idx = text.index(needle)
    return text.count("\n", 0, idx) + 1 + (1 if needle.startswith("\n") else 0)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_broken_spec_gives_one_located_message_and_exit_2(case: Breakage, spec_copy: Path) -> None:
    path = spec_copy / case.file
    text = path.read_text()
    assert case.old in text, f"corpus out of date: {case.old!r} not in {case.file}"
    broken = text.replace(case.old, case.new, 1)
    path.write_text(broken)
    line = _line_of(broken, case.line_of or case.new.strip("\n"))

    result = CliRunner().invoke(app, ["validate", str(spec_copy)])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = [ln for ln in result.output.splitlines() if ln.startswith(str(path))]
    assert len(lines) == 1, result.output  # its own message, once, even when files share it
    where, _, rest = lines[0].partition(": ")
    assert where.startswith(f"{path}:{line}:"), lines[0]
    field, _, message = rest.partition(": ")
    assert field == case.field, lines[0]
    for part in case.message:
        assert part in message, lines[0]


def test_validate_json_lists_problems_and_a_clean_run_exits_0(spec_copy: Path) -> None:
    runner = CliRunner()
    ok = runner.invoke(app, ["validate", str(spec_copy), "--json"])
    assert ok.exit_code == 0, ok.output
    report = json.loads(ok.stdout)
    assert report["ok"] is True and report["problems"] == [] and len(report["files"]) >= 13

    hammer = spec_copy / "tools" / "hammer.yaml"
    hammer.write_text(hammer.read_text().replace("mass_kg: 0.151399", "mass_kg: -1"))
    bad = runner.invoke(app, ["validate", str(spec_copy), "--json"])
    assert bad.exit_code == 2
    report = json.loads(bad.stdout)
    assert report["ok"] is False
    [problem] = report["problems"]
    assert problem["file"] == str(hammer) and problem["field"] == "mass.mass_kg"
    assert "greater than 0" in problem["message"] and problem["line"] > 1


def test_validate_of_a_missing_path_or_empty_dir_is_a_clear_error(tmp_path: Path) -> None:
    runner = CliRunner()
    missing = runner.invoke(app, ["validate", str(tmp_path / "nope.yaml")])
    assert missing.exit_code == 2 and "file not found" in missing.output
    empty = runner.invoke(app, ["validate", str(tmp_path)])
    assert empty.exit_code == 2 and "no .yaml files" in empty.output
    assert "Traceback" not in missing.output + empty.output
