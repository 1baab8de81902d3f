"""docs/architecture.md, "Extending tooluse", runs: its constraint and engine listings as
plugin packages (a folder with a dist-info and entry_points.txt, as pip would install them),
its robot listing as a robot file; the engine honours a plugin constraint's ``planned``."""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from tooluse.cli import app
from tooluse.spec import load_task

from .conftest import SPECS

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "architecture.md"
runner = CliRunner()


def listing(name: str) -> str:
    """The fenced block after ``<!-- listing: name -->`` on the page."""
    found = re.search(rf"<!-- listing: {name} -->\n```\w*\n(.*?)\n```", PAGE.read_text(),
                      flags=re.S)
    assert found, f"no listing {name!r} in {PAGE}"
    return found.group(1) + "\n"


def _package(site: Path, module: str, source: str, group: str, entries: dict[str, str]) -> None:
    (site / module).mkdir(parents=True)
    (site / module / "__init__.py").write_text(source)
    dist = site / f"{module}-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module}\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        f"[{group}]\n" + "".join(f"{k} = {module}:{v}\n" for k, v in entries.items()))


@pytest.fixture
def plugins(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """The page's constraint (and, beside it, the same constraint not ``planned``) and engine,
    installed as two packages."""
    site = tmp_path / "site"
    unplanned = ("\n\nclass Checked(JointMargin):\n    name = 'joint_margin_checked'\n"
                 "    planned = False\n")
    _package(site, "my_constraints", listing("constraint") + unplanned, "tooluse.constraints",
             {"joint_margin": "JointMargin", "joint_margin_checked": "Checked"})
    _package(site, "my_engines", listing("engine"), "tooluse.engines", {"greedy": "Greedy"})
    monkeypatch.syspath_prepend(str(site))
    yield site
    for module in ("my_constraints", "my_engines"):
        sys.modules.pop(module, None)


def _task_with(spec_copy: Path, constraint: str) -> Path:
    """screw_driving with ``constraint`` listed on the action."""
    path = spec_copy / "screw_driving.yaml"
    data = yaml.safe_load(path.read_text())
    action = next(v for v in data["skeleton"]["variables"] if v["kind"] == "action")
    action["constraints"].append(constraint)
    out = spec_copy / f"screw_driving_{constraint}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def _plan(task: Path, out: Path, *more: str) -> dict[str, Any]:
    res = runner.invoke(app, ["plan", str(task), "--seed", "0", "--out", str(out), *more])
    assert res.exit_code == 0, res.output
    return json.loads(out.read_text())


def test_the_constraint_listing_plans_and_the_engine_honours_planned(
        plugins: Path, spec_copy: Path, tmp_path: Path) -> None:
    """``joint_margin`` declares ``planned``: the path follower keeps only configurations its
    filter accepts, the engine records it as enforced without checking it, the re-check
    checks it. The same constraint with ``planned = False`` is checked by the engine."""
    task = _task_with(spec_copy, "joint_margin")
    assert runner.invoke(app, ["validate", str(task)]).exit_code == 0
    plan = _plan(task, tmp_path / "planned.json")
    assert plan["recheck"]["ok"]
    assert "joint_margin_checks" not in plan["summary"]["counts"]
    engine = next(v for v in plan["verdicts"] if v["constraint"] == "joint_margin")
    assert engine["ok"] and engine["detail"] == {"enforced_while_planning": True}
    again = next(v for v in plan["recheck"]["verdicts"] if v["constraint"] == "joint_margin")
    assert again["ok"] and again["detail"] == {}  # checked for real
    loaded = load_task(task)
    joints = [loaded.urdf.joints[n] for n in loaded.robot.arm_joints]
    q = np.array(plan["values"]["xi_a"]["joint_path"])
    assert np.all(q >= np.array([j.lower for j in joints]) + 0.05)
    assert np.all(q <= np.array([j.upper for j in joints]) - 0.05)
    checked = _plan(_task_with(spec_copy, "joint_margin_checked"), tmp_path / "checked.json")
    assert checked["summary"]["counts"]["joint_margin_checked_checks"] >= 1
    engine = next(v for v in checked["verdicts"] if v["constraint"] == "joint_margin_checked")
    assert engine["ok"] and "enforced_while_planning" not in engine["detail"]


def test_the_engine_listing_solves_a_task(plugins: Path, tmp_path: Path) -> None:
    plan = _plan(SPECS / "screw_driving.yaml", tmp_path / "greedy.json", "--engine", "greedy")
    assert plan["summary"]["engine"] == "greedy" and plan["recheck"]["ok"]
    assert plan["summary"]["status"] == "solved"


def test_the_robot_listing_validates_and_plans_a_task(tmp_path: Path) -> None:
    robot = tmp_path / "robots" / "panda_thesis.yaml"
    robot.parent.mkdir()
    robot.write_text(listing("robot"))
    res = runner.invoke(app, ["validate", str(robot)])
    assert res.exit_code == 0, res.output
    plan = _plan(SPECS / "screw_driving.yaml", tmp_path / "thesis.json", "--robot", str(robot))
    assert plan["robot_file"] == str(robot) and plan["recheck"]["ok"]
    c0 = next(v for v in plan["verdicts"] if v["constraint"] == "C0")
    assert c0["detail"]["friction_model"] == "one_pad"


def test_the_experiment_listings_run_through_bench_all_replay_and_report(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The page's experiment as a package (its bench and report modules and the entry): it
    runs into a store, a trial replays to the same record, and the report has its table."""
    from tooluse.bench.store import Store

    site = tmp_path / "site"
    pkg = site / "my_margins"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(listing("experiment-entry"))
    (pkg / "bench.py").write_text(listing("experiment-bench"))
    (pkg / "report.py").write_text(listing("experiment-report"))
    dist = site / "my_margins-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my_margins\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[tooluse.experiments]\nmargins = my_margins:ENTRY\n")
    monkeypatch.syspath_prepend(str(site))
    store = tmp_path / "margins"
    try:
        run = runner.invoke(app, ["bench", "all", "--experiment", "margins", "--task",
                                  "screw_driving", "--trials", "4", "--out", str(store)])
        assert run.exit_code == 0, run.output
        records = Store(store).records()
        assert len(records) == 4 and all(r.status == "ok" for r in records)
        assert set(records[0].result.values) == {"none", "easy", "hard"}
        rep = runner.invoke(app, ["bench", "replay", records[2].id, "--store", str(store)])
        assert rep.exit_code == 0 and "the same record as stored" in rep.output
        out = runner.invoke(app, ["report", str(store), "--json"])
        assert out.exit_code == 0, out.output
        summary = json.loads(out.stdout)["experiments"]["margins"]
        holds = summary["screw_driving none soft_fingers"]["Holds (value < 1)"]
        assert holds["n"] == 4 and holds["k"] == 4  # the tool's weight alone: every grasp holds
        table = (store / "report" / "margins.md").read_text()
        assert "| screw_driving | hard | soft_fingers |" in table
    finally:
        for module in ("my_margins", "my_margins.bench", "my_margins.report"):
            sys.modules.pop(module, None)
