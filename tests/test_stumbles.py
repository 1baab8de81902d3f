"""A newcomer's stumbles (issue 19), each as the console script or the command answers now: a
group without a command, help at the terminal's width, tables when piped, a misspelt task or
robot, the line of a failed plan, what simulate says in friction mode."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tooluse.cli import app

ROOT = Path(__file__).resolve().parents[1]
TOOLUSE = Path(sys.executable).parent / "tooluse"
runner = CliRunner()


def _console(*argv: str, columns: int | None = None) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    if columns is not None:
        env["COLUMNS"] = str(columns)
    return subprocess.run([str(TOOLUSE), *argv], capture_output=True, text=True, timeout=300,
                          cwd=ROOT, env=env)


@pytest.mark.parametrize("group", [(), ("bench",), ("tools",)])
def test_a_group_without_a_command_prints_its_help_and_says_what_is_missing(
        group: tuple[str, ...]) -> None:
    proc = _console(*group)
    assert proc.returncode == 2
    assert "Usage: tooluse" in proc.stdout + proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last == f"error: missing command (see {' '.join(('tooluse', *group))} --help)"


@pytest.mark.parametrize("columns", [80, 140])
def test_help_wraps_to_the_terminal_and_keeps_examples_on_their_own_lines(
        columns: int) -> None:
    for command in (("plan",), ("bench", "all")):
        text = _console(*command, "--help", columns=columns).stdout
        lines = text.splitlines()
        assert max(len(line) for line in lines) <= columns, command
        assert any(line.strip().startswith("Example: tooluse") for line in lines), command
    plan = _console("plan", "--help", columns=columns).stdout
    flat = re.sub(r"\s+", " ", plan)
    # a sentence the docstring breaks after "the action" reads as one
    assert "(the grasp, the tool pose, the action and the paths)" in flat
    if columns == 140:  # the first paragraph fills the width: no line broken at 92 columns
        assert "(the grasp, the tool pose, the action and the paths)" in plan


def test_piped_tables_keep_their_natural_width(tmp_path: Path) -> None:
    proc = _console("plan", "screw_driving", "--max-samples", "3", "--seed", "1", "--out",
                    str(tmp_path / "p.json"))
    assert proc.returncode == 0, proc.stderr
    assert "…" not in proc.stdout
    assert "lift out of the holder, free space, onto the part at the start of the action" in \
        proc.stdout
    assert any(len(line) > 100 for line in proc.stdout.splitlines())  # not cut at 80


def test_a_misspelt_task_or_robot_is_answered_with_the_built_in_names(tmp_path: Path) -> None:
    out = str(tmp_path / "p.json")
    res = runner.invoke(app, ["plan", "knife_cuting", "--out", out])
    assert res.exit_code == 2
    assert "did you mean knife_cutting?" in res.output
    for name in ("hammer_pulling", "screw_driving", "wrench_turning", "knife_cutting"):
        assert name in res.output
    assert ":1:1:" not in res.output
    res = runner.invoke(app, ["plan", "knife_cutting", "--robot", "xarm7", "--out", out])
    assert res.exit_code == 2
    assert "--robot xarm7: unknown robot 'xarm7' (did you mean xarm6?)" in res.output
    assert "panda" in res.output
    res = runner.invoke(app, ["validate", str(tmp_path / "nope.yaml")])
    assert res.exit_code == 2 and f"{tmp_path / 'nope.yaml'}: file not found" in res.output
    assert ":1:1:" not in res.output


@pytest.mark.parametrize(("engine", "level", "says"), [
    ("adaptive", "easy", "blocked at xi_a, the furthest any sample got: drawing it failed 2 "
     "times (the last: no path can exist: waypoint 0 of 11 has no IK solution passing"),
    ("rejection", "easy", "blocked at xi_a, the furthest any sample got: drawing it failed 2 "
     "times (the last: path following found no path: layer 0 of 11 is empty"),
    ("adaptive", "hard", "blocked by C0 (on G) at T, the furthest any sample got: it failed "
     "there 3 times"),
])
def test_a_failed_plan_names_what_failed_and_where(engine: str, level: str, says: str,
                                                    tmp_path: Path) -> None:
    res = runner.invoke(app, ["plan", "knife_cutting", "--max-samples", "3", "--seed", "1",
                              "--engine", engine, "--level", level, "--out",
                              str(tmp_path / "p.json"), "--json"])
    assert res.exit_code == 1, res.output
    reason = json.loads(res.stdout)["reason"]
    assert says in reason, reason
    assert not re.search(r"blocked by (\w+) at \1\b", reason)


def test_simulate_says_nothing_of_a_grasp_constraint_in_friction_mode() -> None:
    from tooluse.cli.sim import _verdict
    from tooluse.sim.result import SimResult

    def result(contact: str, slip_mm: float) -> SimResult:
        return SimResult(completed=True, torque_fault=False, fault_time=None, fault_joint=None,
                         fault_path=None, max_torque_ratio=[0.5], slip=slip_mm > 2.0,
                         max_slip_mm=slip_mm, max_slip_deg=0.1, max_tracking_error_rad=1e-4,
                         sim_seconds=30.0, wall_seconds=35.0, wrench_scale=1.0, contact=contact,
                         engine="pybullet")

    fixed = _verdict(result("fixed", 0.01))
    assert fixed.startswith("✓") and "grasp constraint error ≤ 0.01 mm" in fixed
    held = _verdict(result("friction", 0.3))
    assert held.startswith("✓") and "grasp constraint" not in held
    assert "the tool moved ≤ 0.30 mm, 0.10° in the hand (friction contact)" in held
    slipped = _verdict(result("friction", 5.0))
    assert slipped.startswith("✗ the tool slipped") and "grasp constraint" not in slipped
