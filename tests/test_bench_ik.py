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
