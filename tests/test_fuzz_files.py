"""Fuzzing what tooluse reads besides specs (issue 22): hypothesis mutates one value of a real
plan.json, or of a real trial record, at a time. A mutated plan is either read, and then holds
every invariant the reader promises (finite numbers, rows as wide as the arm, joints within
their limits, an execution naming its paths), or refused with a :class:`PlanFileError` located
in the file; a mutated record gives ``tooluse report`` exit 0 or a located exit 2, never a
crash, an internal error or a hang."""

from __future__ import annotations

import json
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tests.fuzzing import DELETE, VALUES, clean, leaves, mutate
from tooluse.cli import app
from tooluse.engine.plan_file import PathValue
from tooluse.engine.plan_read import PlanFileError, check_against_task, json_offset, read_plan
from tooluse.errors import safe_text

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "results" / "quick"
runner = CliRunner()
SECONDS_PER_EXAMPLE = 10.0
"""The time bound of reading one mutant (a plan, or a store of one record through report)."""
EXAMPLES = int(os.environ.get("TOOLUSE_FUZZ_EXAMPLES", "100"))
"""Mutants per test (``TOOLUSE_FUZZ_EXAMPLES=5000 pytest tests/test_fuzz_files.py``: a
longer run)."""
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])


def _target(data: st.DataObject, tree: dict[str, Any]) -> tuple[Any, ...]:
    """A value of ``tree`` to mutate: a top-level key first, uniformly, then a value under it
    (so the paths' thousands of numbers do not crowd out the keys that name things)."""
    key = data.draw(st.sampled_from(sorted(tree)), label="key")
    return data.draw(st.sampled_from([(key,), *leaves(tree[key], (key,))]), label="path")


def _holds_what_the_reader_promises(plan: Any, loaded: Any) -> None:
    n = len(loaded.robot.arm_joints)
    assert list(plan.arm_joints) == list(loaded.robot.arm_joints)
    assert plan.wrench_level in loaded.task.wrench.levels
    lim = loaded.urdf.joints
    paths = {k: v for k, v in plan.values.items() if isinstance(v, PathValue)}
    assert any(v.kind == "action" for v in paths.values())
    for v in paths.values():
        q = np.asarray(v.joint_path, dtype=float)
        assert q.ndim == 2 and q.shape[1] == n and np.all(np.isfinite(q))
        assert len(v.tool_xyz_qxyzw) == len(q)
        for j, name in enumerate(plan.arm_joints):
            lo, hi = lim[name].lower, lim[name].upper
            if lo is not None and hi is not None:
                assert np.all(q[:, j] >= lo - 1e-6) and np.all(q[:, j] <= hi + 1e-6)
    for step in plan.execution:
        if step.step == "path":
            assert step.variable in paths
    for v in plan.values.values():
        for T in (getattr(v, "T_tool_ee", None), getattr(v, "T_world_tool", None)):
            if T is not None:
                assert all(math.isfinite(x) for row in T for x in row)


@FUZZ
@given(data=st.data())
def test_a_mutated_plan_is_read_whole_or_refused_at_a_located_line(
        data: st.DataObject, planned: tuple[str, dict[str, Any]]) -> None:
    tree = json.loads(json.dumps(planned[1]))
    path = _target(data, tree)
    value = data.draw(st.one_of(VALUES, st.just(DELETE)), label="value")
    mutate(tree, path, value)
    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "plan.json"
        file.write_text(json.dumps(tree))
        t0 = time.perf_counter()
        try:
            plan = read_plan(file)
            loaded = check_against_task(plan, file)
        except PlanFileError as exc:
            assert str(exc).startswith(str(file)), str(exc)
            OUTCOMES["refused"] += 1
            res = runner.invoke(app, ["simulate", str(file)])  # the command says the same
            clean(res, {2})
            said = " ".join(safe_text(str(exc)).splitlines()[0].split())
            assert said in " ".join(res.output.split()), res.output
        else:
            OUTCOMES["read"] += 1
            _holds_what_the_reader_promises(plan, loaded)
        assert time.perf_counter() - t0 < SECONDS_PER_EXAMPLE


OUTCOMES = {"read": 0, "refused": 0}
"""How the plan mutants ended (for a longer run's report)."""
@settings(max_examples=100, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), indent=st.sampled_from([None, 1, 4]))
def test_a_location_points_at_its_value_in_the_text(data: st.DataObject, indent: int | None,
                                                    planned: tuple[str, dict[str, Any]]
                                                    ) -> None:
    """``json_offset`` finds the value at any path of a real plan, compact or indented: the
    JSON decoded at the offset is the value at that path."""
    tree = planned[1]
    path = _target(data, tree)
    text = json.dumps(tree, indent=indent)
    value: Any = tree
    for part in path:
        value = value[part]
    offset = json_offset(text, path)
    assert offset is not None
    assert json.JSONDecoder().raw_decode(text, offset)[0] == value


RECORDS = [json.loads(line) for line in (QUICK / "trials.jsonl").read_text().splitlines()]


@FUZZ
@given(data=st.data())
def test_a_mutated_trial_record_is_reported_or_a_located_error(data: st.DataObject) -> None:
    record = json.loads(json.dumps(data.draw(st.sampled_from(RECORDS), label="record")))
    path = _target(data, record)
    value = data.draw(st.one_of(VALUES, st.just(DELETE)), label="value")
    mutate(record, path, value)
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "store"
        store.mkdir()
        (store / "trials.jsonl").write_text(json.dumps(record) + "\n")
        t0 = time.perf_counter()
        res = runner.invoke(app, ["report", str(store)])
        clean(res, {0, 2})
        if res.exit_code == 2:
            assert "trials.jsonl:1" in " ".join(res.output.split()), res.output[-1000:]
        assert time.perf_counter() - t0 < SECONDS_PER_EXAMPLE
