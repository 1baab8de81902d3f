"""``tooluse bench ik`` end to end on a few targets: figures present, checked, provenance kept."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from tooluse.cli import app

from .conftest import SPECS


def test_bench_ik_reports_every_solver_and_writes_results_with_provenance(
    tmp_path: Path,
) -> None:
    out = tmp_path / "bench_ik.json"
    result = CliRunner().invoke(app, [
        "bench", "ik", "--task", str(SPECS / "wrench_turning.yaml"), "--targets", "12",
        "--solvers", "fast,dls", "--solutions", "4", "--seed", "7", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert json.loads(out.read_text()) == report
    names = [s["name"] for s in report["solvers"]]
    assert names == ["analytic", "dls"]  # "fast" resolves to the analytic Panda solver
    for s in report["solvers"]:
        for key in ("success_rate", "median_seconds_per_solved", "p95_seconds_per_solved",
                    "mean_distinct_solutions"):
            assert key in s
        assert s["targets"] == 12 and 0 <= s["solved"] <= 12
        assert s["max_position_error_m"] <= 1e-4 and s["max_orientation_error_rad"] <= 1e-3
    assert report["solvers"][0]["success_rate"] == 1.0
    assert report["solvers"][0]["mean_distinct_solutions"] > 1
    assert report["ratio"]["baseline"] == "dls" and report["ratio"]["seconds_per_solved"] > 0
    prov = report["provenance"]
    assert prov["seed"] == 7 and prov["machine"]["cpus"] >= 1 and "commit" in prov


def test_bench_ik_rejects_an_unknown_solver_with_the_valid_names() -> None:
    result = CliRunner().invoke(app, ["bench", "ik", "--targets", "2", "--solvers", "magic"])
    assert result.exit_code == 2
    assert "unknown IK solver 'magic'" in result.output and "analytic" in result.output
    assert "Traceback" not in result.output


def test_bench_birrt_and_follow_report_their_problems_as_json() -> None:
    runner = CliRunner()
    birrt = runner.invoke(app, ["bench", "birrt", "--task", str(SPECS / "wrench_turning.yaml"),
                                "--runs", "2", "--planners", "tooluse", "--json"])
    assert birrt.exit_code == 0, birrt.output
    report = json.loads(birrt.stdout)
    names = [p["name"] for p in report["problems"]]
    assert names == ["wrench_turning/transit", "wrench_turning/transfer",
                     "wrench_turning/return"]
    for p in report["problems"]:
        assert p["planner"] == "tooluse" and p["runs"] == 2
        assert p["success_rate"] == 1.0 and p["median_seconds"] > 0
        assert p["median_length_after"] <= p["median_length_before"] + 1e-9
    follow = runner.invoke(app, ["bench", "follow", "--task", str(SPECS / "knife_cutting.yaml"),
                                 "--runs", "2", "--json"])
    assert follow.exit_code == 0, follow.output
    [row] = json.loads(follow.stdout)["problems"]
    assert row["name"] == "knife_cutting" and row["runs"] == 2
    assert row["success_rate"] == 1.0 and row["max_frechet_m"] <= row["tolerance_m"]
    assert len(row["mean_kept_per_layer"]) == row["waypoints"]
    bad = runner.invoke(app, ["bench", "birrt", "--runs", "1", "--planners", "prm"])
    assert bad.exit_code == 2 and "unknown planner 'prm'" in bad.output
