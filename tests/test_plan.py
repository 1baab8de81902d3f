"""``tooluse plan``: every built-in task solves and re-checks; the re-check has the last word;
engines come from entry points. (Determinism and the skeleton: tests/test_skeleton.py.)"""

from __future__ import annotations

import json
import shutil
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tooluse.cli import app
from tooluse.engine.engines import engines, make_engine
from tooluse.engine.solve import solve_task
from tooluse.errors import ToolUseError

from .conftest import SPECS, TASKS

runner = CliRunner()


@pytest.mark.parametrize("task", TASKS)
def test_every_builtin_task_plans_and_passes_the_independent_recheck(task: str) -> None:
    outcome = solve_task(SPECS / f"{task}.yaml", seed=0, engine="adaptive")
    assert outcome.plan.status == "solved", outcome.plan.reason
    assert outcome.problems == []  # every listed constraint on the plan, joins, deviation
    assert outcome.record["recheck"]["ok"]
    listed = {(v["variable"], v["constraint"]) for v in outcome.record["verdicts"]}
    rechecked = {(v["variable"], v["constraint"]) for v in outcome.record["recheck"]["verdicts"]
                 if v["ok"]}
    assert listed == rechecked and ("G", "C3") in listed and ("xi_p", "collision_free") in listed
    s = outcome.summary
    assert all(r <= 1.0 for r in s["peak_torque_ratio"])
    assert s["stability_margin"] > 0 and s["frechet_m_at_action_frame"] <= 0.01
    values = outcome.record["values"]
    assert set(values) == {"G", "T", "xi_a", "xi_g", "xi_m", "xi_p"}
    # the paths join up: xi_g ends where xi_m starts, xi_m ends where xi_a starts, ...
    path = {k: np.array(values[k]["joint_path"]) for k in ("xi_g", "xi_m", "xi_a", "xi_p")}
    np.testing.assert_allclose(path["xi_g"][-1], path["xi_m"][0], atol=1e-9)
    np.testing.assert_allclose(path["xi_m"][-1], path["xi_a"][0], atol=1e-9)
    np.testing.assert_allclose(path["xi_a"][-1], path["xi_p"][0], atol=1e-9)
    np.testing.assert_allclose(path["xi_p"][-1], path["xi_g"][-1], atol=1e-9)


def test_plan_cli_writes_plan_json_and_reports_json(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    result = runner.invoke(app, ["plan", str(SPECS / "knife_cutting.yaml"), "--seed", "1",
                                 "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["status"] == "solved" and summary["plan_file"] == str(out)
    assert summary["wall_seconds"] > 0
    record = json.loads(out.read_text())
    assert record["provenance"]["seed"] == 1 and len(record["spec_sha256"]) == 64
    assert record["verdicts"] and all(v["ok"] for v in record["verdicts"])


def test_a_plan_the_recheck_refuses_is_not_solved(tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """The re-check has the last word: a plan it finds a problem in is a failed plan (exit 1,
    no ✓), naming the constraint that failed."""
    import tooluse.engine.solve as solve
    from tooluse.engine.recheck import Recheck

    def refuse(compiled, plan):  # type: ignore[no-untyped-def]
        return Recheck(problems=["xi_p: collision_free: tool x holder (0.18 mm)"],
                       failed_constraint="collision_free")

    monkeypatch.setattr(solve, "recheck", refuse)
    result = runner.invoke(app, ["plan", str(SPECS / "knife_cutting.yaml"), "--out",
                                 str(tmp_path / "p.json")])
    assert result.exit_code == 1
    assert "✓" not in result.output and "✗ no plan" in result.output
    assert "the re-check found: xi_p: collision_free" in result.output
    record = json.loads((tmp_path / "p.json").read_text())
    assert record["summary"]["status"] == "failed" and record["recheck"]["ok"] is False
    assert record["summary"]["failed_constraint"] == "collision_free"


def test_an_engine_from_the_entry_point_group_is_found_and_used(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pkg = tmp_path / "site"
    (pkg / "dummy_engine_pkg").mkdir(parents=True)
    (pkg / "dummy_engine_pkg" / "__init__.py").write_text(textwrap.dedent("""
        from tooluse.engine.compile import Plan

        class DummyEngine:
            name = "dummy"

            def solve(self, compiled, budget, rng):
                return Plan(status="failed", engine="dummy", failed_constraint="dummy",
                            reason=f"dummy engine saw task {compiled.problem.loaded.task.name}")
    """))
    dist = pkg / "dummy_engine_pkg-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: dummy-engine-pkg\n"
                                   "Version: 0.1\n")
    (dist / "entry_points.txt").write_text("[tooluse.engines]\n"
                                           "dummy = dummy_engine_pkg:DummyEngine\n")
    monkeypatch.syspath_prepend(str(pkg))
    assert "dummy" in engines() and {"rejection", "adaptive"} <= set(engines())
    assert make_engine("dummy").name == "dummy"
    result = runner.invoke(app, ["plan", str(SPECS / "hammer_pulling.yaml"), "--engine",
                                 "dummy", "--out", str(tmp_path / "p.json"), "--json"])
    assert result.exit_code == 1
    assert "dummy engine saw task hammer_pulling" in json.loads(result.stdout)["reason"]
    sys.modules.pop("dummy_engine_pkg", None)


def test_unknown_engine_and_level_are_bad_input(tmp_path: Path) -> None:
    with pytest.raises(ToolUseError, match=r"unknown engine 'magic'; valid: .*adaptive"):
        make_engine("magic")
    result = runner.invoke(app, ["plan", str(SPECS / "hammer_pulling.yaml"), "--engine",
                                 "magic", "--out", str(tmp_path / "p.json")])
    assert result.exit_code == 2 and "unknown engine" in result.output
    assert make_engine("adaptive:retries=4").retries == 4  # type: ignore[attr-defined]
    with pytest.raises(ToolUseError, match=r"option one of \(retries\), got 't_retries=4'"):
        make_engine("adaptive:t_retries=4")
    with pytest.raises(ToolUseError, match=r"retries: expected an integer >= 0, got -1"):
        make_engine("adaptive:retries=-1")
    result = runner.invoke(app, ["plan", str(SPECS / "hammer_pulling.yaml"), "--engine",
                                 "rejection:retries=1", "--out", str(tmp_path / "p.json")])
    assert result.exit_code == 2 and "of (none), got 'retries=1'" in result.output
    result = runner.invoke(app, ["plan", str(SPECS / "hammer_pulling.yaml"), "--level",
                                 "brutal", "--out", str(tmp_path / "p.json")])
    assert result.exit_code == 2 and "valid: none, easy, hard" in result.output
    shutil.rmtree(tmp_path, ignore_errors=True)


def test_a_world_brings_its_own_specs_and_must_match_the_task() -> None:
    from tooluse.spec import load_task
    from tooluse.world import World

    with World(load_task(SPECS / "knife_cutting.yaml")) as world:
        out = solve_task(SPECS / "knife_cutting.yaml", seed=1, world=world)
        assert out.plan.status == "solved"
        with pytest.raises(ValueError, match="not of"):
            solve_task(SPECS / "hammer_pulling.yaml", seed=1, world=world)
