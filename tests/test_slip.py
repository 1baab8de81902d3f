"""The grasp models against friction-contact simulation: the ``slip`` experiment's records,
their confusion tables counted by hand, and the claim the Panda's spec makes from them (its
default grasp model is the one the stored results make best)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from typer.testing import CliRunner

from tests.fixtures_store import make_record
from tooluse.bench.store import Store
from tooluse.cli import app
from tooluse.report.experiments.slip import VIEW, best_grasp_model

ROOT = Path(__file__).resolve().parents[1]
SCREW = ROOT / "specs" / "screw_driving.yaml"
runner = CliRunner()


def _hold(values: dict[str, float], slip_deg: float) -> dict:
    return {"values": values, "predicted_stable": {m: v < 1.0 for m, v in values.items()},
            "slip_mm": 0.1, "slip_deg": slip_deg, "slipped": slip_deg > 2.0}


def _grasp(levels: dict) -> dict:
    return {"grasp": "xfaces", "draws": 1, "tool_pose": 0, "q": [0.0] * 7,
            "grip_width_m": 0.02, "levels": levels}


def test_confusion_tables_are_counted_per_model_and_task_and_pick_the_safer_model() -> None:
    """Two tasks, three holds: model a calls a slipping hold stable (the dangerous error),
    model b calls a held one a slip (conservative); b is best though both are right twice."""
    recs = [
        make_record("slip", "screw_driving", 0, result=_grasp({
            "easy": _hold({"a": 0.5, "b": 0.5}, 0.01),      # both stable, held
            "hard": _hold({"a": 0.5, "b": 3.0}, 40.0)}),     # a stable / b slips; slipped
            params={"slip_mm": 2.0, "slip_deg": 2.0}),
        make_record("slip", "hammer_pulling", 0, result=_grasp({
            "hard": _hold({"a": 2.0, "b": 1.5}, 0.5)}),      # both slip; held
            params={"slip_mm": 2.0, "slip_deg": 2.0}),
        make_record("slip", "hammer_pulling", 1, status="error", reason="boom"),
    ]
    agg = VIEW.aggregate(recs)
    rows = {(r.task, r.model): r for r in agg.rows}
    a, b = rows[("all", "a")], rows[("all", "b")]
    assert (a.stable_held, a.stable_slipped, a.slips_held, a.slips_slipped) == (1, 1, 1, 0)
    assert (b.stable_held, b.stable_slipped, b.slips_held, b.slips_slipped) == (1, 0, 1, 1)
    assert a.holds == b.holds == 3 and b.accuracy.k == 2 and a.accuracy.k == 1
    assert rows[("hammer_pulling", "b")].tally.n == 2  # the errored trial is shown, not lost
    assert rows[("screw_driving", "a")].stable_slipped == 1
    assert best_grasp_model(agg.rows) == "b"
    assert len(agg.holds) == 3
    (table,) = VIEW.tables(agg)
    assert any("b (b)" in n for n in table.notes) and "2 mm or 2 degrees" in table.notes[0]


def test_a_slip_trial_holds_a_grasp_under_every_level_and_each_model_judges_it(
        tmp_path: Path) -> None:
    """One screw_driving trial: a configuration whose hand is at the action's first waypoint,
    each level held in friction contact; the values are the limit surface's of the recorded
    wrench, the `none` level (the tool's weight) holds, and the report shows the table."""
    store = tmp_path / "store"
    res = runner.invoke(app, ["bench", "all", "--experiment", "slip", "--trials", "1",
                              "--task", str(SCREW), "--out", str(store), "--json"])
    assert res.exit_code == 0, res.output
    (rec,) = Store(store).records()
    assert rec.status == "ok" and len(rec.result.q) == 7
    levels = rec.result.levels
    assert set(levels) == {"none", "easy", "hard"}
    for h in levels.values():
        assert set(h.values) == {"one_pad", "two_pads", "soft_fingers", "patches"}
        assert all(h.predicted_stable[m] == (v < 1.0) for m, v in h.values.items())
        # the patches hold every wrench the soft fingers hold (any split, moments besides)
        assert h.predicted_stable["patches"] or not h.predicted_stable["soft_fingers"]
        assert h.slipped == (h.slip_mm > 2.0 or h.slip_deg > 2.0)
    assert not levels["none"].slipped and levels["none"].slip_deg < 0.5
    # one_pad carries N, two_pads 2N: on f_x, f_z, m_y alone the values are 4:1
    for h in levels.values():
        assert np.isclose(h.values["one_pad"], 4 * h.values["two_pads"], rtol=1e-4, atol=1e-6)
    rep = runner.invoke(app, ["report", str(store), "--out", str(tmp_path / "rep")])
    assert rep.exit_code == 0, rep.output
    text = (tmp_path / "rep" / "slip.md").read_text()
    assert "| screw_driving | soft fingers (all six components) |" in text
    assert (tmp_path / "rep" / "fig_slip.png").read_bytes()[:4] == b"\x89PNG"


def test_the_pandas_grasp_model_is_the_best_one_that_can_share_a_load_with_the_part() -> None:
    """specs/robots/panda.yaml says its friction_model is the best by the slip experiment of
    the models with a cone form (one_pad, two_pads, patches: the only ones the statics can
    share with the part's reaction); the committed results must agree (and have the
    experiment for every built-in task). soft_fingers, which has no cone form, may do better
    in PyBullet: the README says by how much."""
    records = [r for r in Store(ROOT / "results").records() if r.experiment == "slip"]
    rows = VIEW.aggregate(records).rows
    assert {r.task for r in rows} >= {"hammer_pulling", "screw_driving", "wrench_turning",
                                      "knife_cutting", "all"}
    chosen = yaml.safe_load((ROOT / "specs" / "robots" / "panda.yaml").read_text())
    cones = [r for r in rows if r.model in ("one_pad", "two_pads", "patches")]
    assert best_grasp_model(cones) == chosen["gripper"]["friction_model"] == "patches"
    best = next(r for r in rows if r.task == "all" and r.model == "patches")
    assert best.holds >= 300
