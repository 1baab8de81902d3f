"""Fuzzing the loader: hypothesis mutates one field of a built-in spec file at a time (a value
of another type, an absurd number, NaN, a deleted key) and the CLI must answer with success
or a located input error (exit 0 or 2), never an internal error or a traceback, within a time
bound; a mutant that still validates must also plan or fail to plan cleanly (exit 0 or 1)."""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tests.fuzzing import DELETE, VALUES, clean, leaves, mutate
from tooluse.cli import app

ROOT = Path(__file__).resolve().parents[1]
FILES = ["screw_driving.yaml", "knife_cutting.yaml", "robots/panda.yaml", "robots/xarm6.yaml",
         "tools/screwdriver.yaml", "scenes/screw_bench.yaml"]
SECONDS_PER_EXAMPLE = 30.0
"""The time bound of one mutant: validate, then (if it validates) a plan of 3 samples."""
runner = CliRunner()


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_a_mutated_spec_is_valid_or_a_located_input_error_never_a_crash(data: st.DataObject
                                                                        ) -> None:
    file = data.draw(st.sampled_from(FILES), label="file")
    tree = yaml.safe_load((ROOT / "specs" / file).read_text())
    path = data.draw(st.sampled_from(leaves(tree)), label="path")
    value = data.draw(st.one_of(VALUES, st.just(DELETE)), label="value")
    mutate(tree, path, value)
    with tempfile.TemporaryDirectory() as tmp:
        specs = Path(tmp) / "specs"
        shutil.copytree(ROOT / "specs", specs)
        (Path(tmp) / "tools_stl").symlink_to(ROOT / "tools_stl")
        (specs / file).write_text(yaml.safe_dump(tree, allow_unicode=True))
        t0 = time.perf_counter()
        res = runner.invoke(app, ["validate", str(specs)])
        clean(res, {0, 2})
        if res.exit_code == 0:  # it validates: it must plan, or fail to, cleanly
            task = file if "/" not in file else "screw_driving.yaml"  # uses the others
            robot = ["--robot", str(specs / file)] if file == "robots/xarm6.yaml" else []
            res = runner.invoke(app, ["plan", str(specs / task), "--max-samples", "3",
                                      "--time-budget", "10", *robot, "--out",
                                      str(Path(tmp) / "plan.json")])
            clean(res, {0, 1})
        assert time.perf_counter() - t0 < SECONDS_PER_EXAMPLE
