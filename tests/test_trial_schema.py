"""The results store's record format: ``tooluse schema --trial`` gives a JSON Schema every
committed record fits (as the store reads it: ``tooluse.trial/2``), that refuses a result
which does not fit its experiment's model, and docs/trial-format.md is generated from it."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
from typer.testing import CliRunner

from tooluse.bench.store import Store
from tooluse.bench.trial_schema import trial_markdown
from tooluse.cli import app

ROOT = Path(__file__).resolve().parents[1]


def test_every_committed_record_fits_the_schema_and_a_bad_result_does_not() -> None:
    res = CliRunner().invoke(app, ["schema", "--trial"])
    assert res.exit_code == 0, res.output
    validator = jsonschema.Draft202012Validator(json.loads(res.stdout))
    records = Store(ROOT / "results").records()
    by_experiment: dict[str, dict] = {}
    for r in records:
        line = json.loads(r.line())
        validator.validate(line)
        by_experiment.setdefault(r.experiment, line)
    assert len(by_experiment) >= 9  # every built-in experiment has a record to check
    birrt = json.loads(json.dumps(by_experiment["birrt"]))
    birrt["result"]["ok"] = "yes"
    assert not validator.is_valid(birrt)
    grasps = by_experiment["grasps"]
    swapped = {**grasps, "experiment": "birrt"}  # a grasps result under another experiment
    assert not validator.is_valid(swapped)
    assert validator.is_valid({**grasps, "status": "error", "result": None})


def test_the_trial_format_page_is_generated_from_the_models() -> None:
    assert (ROOT / "docs" / "trial-format.md").read_text() == trial_markdown() + "\n"
