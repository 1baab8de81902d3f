"""The skeleton is what the engines run: names, stages, constraint lists, registered
constraints, and the same file from the same seed."""

from __future__ import annotations

import json
import sys
import textwrap
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from tooluse.cli import app
from tooluse.engine.solve import solve_task

from .conftest import SPECS

runner = CliRunner()

RENAMES = {"G": "grip", "T": "pose", "xi_a": "wield", "xi_g": "reach", "xi_m": "bring",
           "xi_p": "put_back"}


def edit_skeleton(specs: Path, task: str, change: Callable[[dict[str, Any]], None]) -> Path:
    """Apply ``change`` to the parsed skeleton of ``task`` in the spec copy; the task file."""
    path = specs / f"{task}.yaml"
    data = yaml.safe_load(path.read_text())
    change(data["skeleton"])
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def without_times(record: Any) -> Any:
    """``record`` without the fields that are times (keys containing 'seconds') and the
    provenance's clock."""
    if isinstance(record, dict):
        return {k: without_times(v) for k, v in record.items()
                if "seconds" not in k and k != "utc"}
    if isinstance(record, list):
        return [without_times(v) for v in record]
    return record


def _paths(record: dict[str, Any], names: dict[str, str] | None = None) -> dict[str, Any]:
    names = names or {}
    return {names.get(k, k): v.get("joint_path") for k, v in record["values"].items()}


def test_a_skeleton_with_every_name_changed_solves_to_the_same_plan(spec_copy: Path) -> None:
    def rename(sk: dict[str, Any]) -> None:
        for v in sk["variables"]:
            v["name"] = RENAMES[v["name"]]
            v["depends_on"] = [RENAMES[d] for d in v.get("depends_on", [])]
        for i, st in enumerate(sk["stages"]):
            st["name"] = f"stage_{i}"
            st["variables"] = [RENAMES[n] for n in st["variables"]]

    task = edit_skeleton(spec_copy, "knife_cutting", rename)
    out = spec_copy / "plan.json"
    result = runner.invoke(app, ["plan", str(task), "--seed", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    record = json.loads(out.read_text())
    assert set(record["values"]) == set(RENAMES.values())
    assert record["execution_order"] == ["reach", "bring", "wield", "put_back"]
    assert {v["variable"] for v in record["verdicts"]} == {"grip", "pose", "wield", "reach",
                                                            "bring", "put_back"}
    original = solve_task(SPECS / "knife_cutting.yaml", seed=2).record
    # names carry no meaning: the same seed gives the same values under the new names
    assert _paths(record) == _paths(original, RENAMES)


def test_a_skeleton_without_the_place_stage(spec_copy: Path) -> None:
    def drop_place(sk: dict[str, Any]) -> None:
        sk["variables"] = [v for v in sk["variables"] if v["name"] != "xi_p"]
        sk["stages"] = [s for s in sk["stages"] if s["name"] != "place"]

    outcome = solve_task(edit_skeleton(spec_copy, "hammer_pulling", drop_place), seed=1)
    assert outcome.plan.status == "solved", outcome.plan.reason
    assert set(outcome.record["values"]) == {"G", "T", "xi_a", "xi_g", "xi_m"}
    assert outcome.record["execution_order"] == ["xi_g", "xi_m", "xi_a"]
    assert "xi_p_draws" not in outcome.plan.counts


def test_a_fifth_stage_returns_the_empty_hand_to_the_start(spec_copy: Path) -> None:
    def add_return(sk: dict[str, Any]) -> None:
        sk["variables"].append({"name": "xi_r", "kind": "transit", "depends_on": ["G"],
                                "from": "grasp", "to": "start",
                                "constraints": ["collision_free"]})
        sk["stages"].append({"name": "leave", "variables": ["xi_r"]})

    outcome = solve_task(edit_skeleton(spec_copy, "screw_driving", add_return), seed=0)
    assert outcome.plan.status == "solved", outcome.plan.reason
    record = outcome.record
    assert record["execution_order"] == ["xi_g", "xi_m", "xi_a", "xi_p", "xi_r"]
    xi_p, xi_r = (np.array(record["values"][k]["joint_path"]) for k in ("xi_p", "xi_r"))
    np.testing.assert_allclose(xi_r[0], xi_p[-1], atol=1e-9)  # where the tool was put back
    start = yaml.safe_load((spec_copy / "robots" / "panda.yaml").read_text())
    np.testing.assert_allclose(xi_r[-1], start["start_configuration"], atol=1e-9)
    segments = record["values"]["xi_r"]["segments"]
    assert segments[0]["label"] == "retreat from the grasp" and not segments[0]["held"]
    assert any(v["variable"] == "xi_r" and v["constraint"] == "collision_free" and v["ok"]
               for v in record["recheck"]["verdicts"])


def test_a_constraint_taken_off_a_list_neither_runs_nor_is_rechecked(spec_copy: Path) -> None:
    def drop(sk: dict[str, Any]) -> None:
        for v in sk["variables"]:
            if v["name"] == "G":
                v["constraints"] = [c for c in v["constraints"] if c != "C3"]
            if v["name"] == "xi_m":
                v["constraints"] = []

    outcome = solve_task(edit_skeleton(spec_copy, "knife_cutting", drop), seed=3)
    assert outcome.plan.status == "solved", outcome.plan.reason
    assert "C3_checks" not in outcome.plan.counts
    checked = {(v["variable"], v["constraint"]) for v in outcome.record["recheck"]["verdicts"]}
    assert ("G", "C3") not in checked and not any(v == "xi_m" for v, _ in checked)
    assert ("xi_g", "collision_free") in checked
    # without collision_free, nothing is in the way of xi_m: BiRRT's first try, the straight
    # line, joins its two straight motions
    free = next(s for s in outcome.record["values"]["xi_m"]["segments"] if s["kind"] == "free")
    assert free["end"] - free["start"] == 1


def test_n_tool_poses_bounds_the_tool_poses_drawn_per_grasp(spec_copy: Path) -> None:
    for n in (1, 3):
        task = spec_copy / "wrench_turning.yaml"
        text = (SPECS / "wrench_turning.yaml").read_text()
        task.write_text(text.replace("n_tool_poses: 10", f"n_tool_poses: {n}"))
        outcome = solve_task(task, seed=4, engine="rejection")
        counts = outcome.plan.counts
        assert outcome.plan.status == "solved", outcome.plan.reason
        assert counts["grasps"] <= counts["samples"] <= n * counts["grasps"]
        if n == 1:
            assert counts["samples"] == counts["grasps"]
        assert outcome.record["values"]["T"]["candidate"] < n


PLUGIN = textwrap.dedent('''
    from tooluse.constraints.verdict import Verdict

    class NoYFaces:
        """Refuses the grasps whose pads are on the handle's y faces."""

        name = "no_yfaces"
        guards = ("grasp",)
        reads = ("grasp",)
        plans = False
        description = "the pads are not on the handle's y faces"

        def check(self, problem, assignment, variable, rng):
            family = assignment[variable].family
            ok = not family.startswith("yfaces")
            return Verdict(self.name, ok, "" if ok else f"{family} is a y-face grasp")
''')


def test_a_constraint_from_the_entry_point_group_runs(spec_copy: Path, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    site = tmp_path / "site"
    (site / "no_yfaces_pkg").mkdir(parents=True)
    (site / "no_yfaces_pkg" / "__init__.py").write_text(PLUGIN)
    dist = site / "no_yfaces_pkg-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: no-yfaces-pkg\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[tooluse.constraints]\n"
                                           "no_yfaces = no_yfaces_pkg:NoYFaces\n")

    def add(sk: dict[str, Any]) -> None:
        sk["variables"][0]["constraints"].insert(0, "no_yfaces")

    task = edit_skeleton(spec_copy, "screw_driving", add)
    before = runner.invoke(app, ["validate", str(task)])
    assert before.exit_code == 2 and "unknown constraint 'no_yfaces'" in before.output
    monkeypatch.syspath_prepend(str(site))
    try:
        assert runner.invoke(app, ["validate", str(task)]).exit_code == 0
        outcome = solve_task(task, seed=0)
        assert outcome.plan.status == "solved", outcome.plan.reason
        assert outcome.plan.counts["no_yfaces_checks"] >= 1
        assert outcome.record["values"]["G"]["family"].startswith("xfaces")
        assert any(v["constraint"] == "no_yfaces" and v["ok"]
                   for v in outcome.record["recheck"]["verdicts"])
        # on a transit it cannot stand: validate says so
        def misplace(sk: dict[str, Any]) -> None:
            sk["variables"][3]["constraints"].append("no_yfaces")
        wrong = runner.invoke(app, ["validate", str(edit_skeleton(spec_copy, "screw_driving",
                                                                  misplace))])
        assert wrong.exit_code == 2 and "'no_yfaces' cannot guard a transit" in wrong.output
    finally:
        sys.modules.pop("no_yfaces_pkg", None)


@pytest.mark.parametrize("engine", ["rejection", "adaptive"])
def test_the_same_seed_gives_the_same_file_even_with_a_constraint_slowed_down(
        engine: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two runs, the second with C1 taking 20 ms more per check (as on a loaded machine):
    plan.json is byte-identical but for the fields that are times (the same seed on a
    machine as loaded, and as fast, is the easier case of the same claim)."""
    import tooluse.constraints.feasibility as feasibility

    spec = SPECS / "wrench_turning.yaml"
    files = []
    for run in range(2):
        if run == 1:
            slow = feasibility.C1.check

            def sleepy(self, *args: Any, _slow=slow) -> Any:  # type: ignore[no-untyped-def]
                time.sleep(0.02)
                return _slow(self, *args)

            monkeypatch.setattr(feasibility.C1, "check", sleepy)
        out = tmp_path / f"plan{run}.json"
        result = runner.invoke(app, ["plan", str(spec), "--seed", "5", "--engine", engine,
                                     "--out", str(out)])
        assert result.exit_code == 0, result.output
        files.append(json.dumps(without_times(json.loads(out.read_text())), sort_keys=True))
    assert files[0] == files[1]
    record = json.loads((tmp_path / "plan1.json").read_text())
    assert record["summary"]["counts"]["C1_checks"] >= 1


def test_a_failed_plan_names_the_same_constraint_every_run(spec_copy: Path) -> None:
    task = spec_copy / "knife_cutting.yaml"
    task.write_text(task.read_text().replace("wrench: [-14.0, 0.0, 28.0, 0.0, 0.0, 0.0]",
                                             "wrench: [-900.0, 0.0, 1800.0, 0.0, 0.0, 0.0]"))
    seen = set()
    for _ in range(3):
        result = runner.invoke(app, ["plan", str(task), "--level", "hard", "--max-samples",
                                     "40", "--out",
                                     str(spec_copy / "plan.json"), "--json"])
        assert result.exit_code == 1, result.output
        s = json.loads(result.stdout)
        assert s["status"] == "failed" and "40 (G, T) samples" in s["reason"]
        assert "sample budget reached" in s["reason"]
        seen.add((s["failed_constraint"], s["reason"], json.dumps(s["counts"])))
    assert len(seen) == 1
    failed, reason, _ = seen.pop()
    assert failed == "C0" and "C0 failed most" in reason


def test_the_adaptive_plan_does_not_depend_on_its_check_order(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The adaptive engine orders its checks by what it learns; every check and draw is seeded
    by the values it works on, so any order gives the same plan (only the counts differ)."""
    import tooluse.engine.engines as engines

    spec = SPECS / "wrench_turning.yaml"
    a = solve_task(spec, seed=4, engine="adaptive")
    shuffle = np.random.default_rng(123)
    monkeypatch.setattr(engines._Stats, "ratio", lambda self, key: float(shuffle.random()))
    b = solve_task(spec, seed=4, engine="adaptive")
    assert a.plan.status == b.plan.status == "solved"
    assert a.plan.counts["samples"] > 5  # several samples rejected on the way
    assert a.record["values"] == b.record["values"]
