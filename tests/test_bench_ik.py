"""The single benches end to end on a few trials: each runs its experiment into a store and
prints that experiment's tables; their JSON holds the view's summary and the run's provenance."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from tooluse.bench.store import Store
from tooluse.cli import app

from .conftest import SPECS

runner = CliRunner()


def test_bench_ik_reports_every_solver_from_its_store(tmp_path: Path) -> None:
    store = tmp_path / "ik"
    result = runner.invoke(app, [
        "bench", "ik", "--task", str(SPECS / "wrench_turning.yaml"), "--targets", "150",
        "--solvers", "fast,dls", "--seed", "7", "--out", str(store), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    records = Store(store).records()
    assert report["trials"] == len(records) == 4  # 150 targets: 2 trials of 100 per solver
    assert {r.variant for r in records} == {"fast", "dls"} and all(r.master_seed == 7
                                                                   for r in records)
    ik = report["experiments"]["ik"]
    fast, dls = ik["wrench_turning fast"], ik["wrench_turning dls"]
    assert fast["Solved"] == {"k": 200, "n": 200}  # the analytic solver solves every target
    for r in records:  # every solution the bench counts was checked by FK
        assert r.result.max_position_error_m <= 1e-4
        assert r.result.max_orientation_error_rad <= 1e-3
    assert fast["Distinct solutions"]["mean"] > 1
    assert fast["Time per solved target"]["unit"] == "ms"
    assert fast["Time per solved target"]["median"] < dls["Time per solved target"]["median"]
    assert report["code"]["commit"] and report["store"] == str(store)
    text = runner.invoke(app, ["bench", "ik", "--task", str(SPECS / "wrench_turning.yaml"),
                               "--targets", "150", "--solvers", "fast,dls", "--seed", "7",
                               "--out", str(store), "--resume"])
    words = " ".join(text.output.split())  # rich wraps at the terminal's width, the path varies
    assert text.exit_code == 0 and "(0 run now, 4 already there)" in words
    assert "IK bench" in words and "less solve time per solved target" in words


def test_bench_ik_rejects_an_unknown_solver_with_the_valid_names() -> None:
    result = runner.invoke(app, ["bench", "ik", "--targets", "2", "--solvers", "magic"])
    assert result.exit_code == 2
    assert "unknown IK solver 'magic'" in result.output and "analytic" in result.output
    assert "Traceback" not in result.output


def test_bench_birrt_and_follow_report_their_problems_as_json(tmp_path: Path) -> None:
    birrt = runner.invoke(app, ["bench", "birrt", "--task", str(SPECS / "wrench_turning.yaml"),
                                "--runs", "2", "--planners", "tooluse", "--out",
                                str(tmp_path / "b"), "--json"])
    assert birrt.exit_code == 0, birrt.output
    problems = json.loads(birrt.stdout)["experiments"]["birrt"]
    assert list(problems) == ["wrench_turning tooluse transit", "wrench_turning tooluse transfer",
                              "wrench_turning tooluse return"]
    assert all(p["Found"] == {"k": 2, "n": 2} and p["Time"]["median"] > 0
               for p in problems.values())
    follow = runner.invoke(app, ["bench", "follow", "--task", str(SPECS / "knife_cutting.yaml"),
                                 "--runs", "2", "--out", str(tmp_path / "f"), "--json"])
    assert follow.exit_code == 0, follow.output
    row = json.loads(follow.stdout)["experiments"]["follow"]["knife_cutting"]
    assert row["Found"] == {"k": 2, "n": 2} and row["Fréchet distance"]["unit"] == "mm"
    store = Store(tmp_path / "f")
    assert all(r.result.frechet_m <= r.result.tolerance_m for r in store.records())
    bad = runner.invoke(app, ["bench", "birrt", "--runs", "1", "--planners", "prm"])
    assert bad.exit_code == 2 and "unknown planner 'prm'" in bad.output


def test_ompl_is_a_peer_in_bench_birrt_with_our_certificate(tmp_path: Path) -> None:
    """OMPL's RRTConnect (the ``ompl`` package, in the test extra) runs on the same problems
    with our fast check and resolution; its simplified path counts as found only when our
    certification passes it, and its time includes that certification."""
    from tooluse.bench.birrt import available_planners

    assert "ompl" in available_planners()
    res = runner.invoke(app, ["bench", "birrt", "--task", str(SPECS / "screw_driving.yaml"),
                              "--runs", "2", "--planners", "tooluse,ompl", "--out",
                              str(tmp_path / "b"), "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)["experiments"]["birrt"]
    ours = [v for k, v in rows.items() if " tooluse " in k]
    theirs = [v for k, v in rows.items() if " ompl " in k]
    assert len(ours) == len(theirs) == 3
    assert sum(v["Found"]["k"] for v in theirs) >= 4  # of 6: the screw's problems are open
    records = [r for r in Store(tmp_path / "b").records() if r.result.planner == "ompl"]
    assert len(records) == 6 and all(r.status in ("ok", "failed") for r in records)
    for r in records:  # a failure is a path that did not certify, or none in the budget
        assert r.result.ok or "certify" in r.result.reason or "budget" in r.result.reason
