"""Shared fixtures: paths of the built-in specs and a scratch copy of them to break."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
TASKS = ("hammer_pulling", "screw_driving", "wrench_turning", "knife_cutting")


@pytest.fixture
def spec_copy(tmp_path: Path) -> Path:
    """A copy of ``specs/`` and ``tools_stl/`` side by side in a temporary directory."""
    shutil.copytree(SPECS, tmp_path / "specs")
    shutil.copytree(ROOT / "tools_stl", tmp_path / "tools_stl")
    return tmp_path / "specs"


@pytest.fixture(autouse=True)
def _every_plan_record_is_valid_against_the_schema(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every plan.json a test writes (through ``solve_task``: ``tooluse plan``, the benches)
    is validated against the JSON Schema of docs/plan-format.md."""
    import jsonschema

    from tooluse.engine import plan_file, solve

    validator = jsonschema.Draft202012Validator(_plan_schema())

    def validated(*args: object, **kwargs: object) -> dict[str, object]:
        record = plan_file.plan_record(*args, **kwargs)  # type: ignore[arg-type]
        validator.validate(record)
        return record

    monkeypatch.setattr(solve, "plan_record", validated)


_SCHEMA: list[dict[str, object]] = []


def _plan_schema() -> dict[str, object]:
    if not _SCHEMA:
        from tooluse.engine.plan_file import plan_json_schema

        _SCHEMA.append(plan_json_schema())
    return _SCHEMA[0]
