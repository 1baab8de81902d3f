"""``tooluse bench all``: the trial store, resuming after a real SIGKILL, workers and Dask giving
the records one process gives, replay, and trials that fail, raise or time out."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tooluse.bench import catalogue
from tooluse.bench.catalogue import Entry, expand, resolve_names
from tooluse.bench.experiment import Context, Selection
from tooluse.bench.record import TrialRecord, trial_seed
from tooluse.bench.runner import execute, new_run, run_trials
from tooluse.bench.store import Store
from tooluse.cli import app
from tooluse.errors import ToolUseError

ROOT = Path(__file__).resolve().parents[1]
SCREW = ROOT / "specs" / "screw_driving.yaml"
KNIFE = ROOT / "specs" / "knife_cutting.yaml"  # its quick run is the shortest: 48 s, the
# screw's 118 s (both of its friction-contact executions plan; the knife's grasp_on fails C0)
WRENCH = ROOT / "specs" / "wrench_turning.yaml"
runner = CliRunner()


@pytest.fixture
def toy(monkeypatch: pytest.MonkeyPatch) -> None:
    """The toy experiment of tests/toy_bench.py and tests/toy_report.py in the catalogue: two
    modules and this one line."""
    monkeypatch.setattr(catalogue, "CATALOGUE", [
        *catalogue.CATALOGUE, Entry("toy", "tests.toy_bench", "tests.toy_report")])


def _comparable(records: list[TrialRecord]) -> dict[str, dict]:
    return {r.id: r.comparable() for r in records}


def test_trial_seeds_are_fixed_by_master_seed_experiment_task_variant_and_index() -> None:
    a = trial_seed(0, "grasps", "screw_driving", "", 3)
    assert a == trial_seed(0, "grasps", "screw_driving", "", 3)
    others = {trial_seed(1, "grasps", "screw_driving", "", 3),
              trial_seed(0, "layers", "screw_driving", "", 3),
              trial_seed(0, "grasps", "knife_cutting", "", 3),
              trial_seed(0, "grasps", "screw_driving", "adaptive", 3),
              trial_seed(0, "grasps", "screw_driving", "", 4)}
    assert a not in others and len(others) == 5
    assert 0 <= a < 2**63


@pytest.mark.xdist_group("knife_quick")  # one worker computes the session's quick run
def test_quick_run_writes_full_records_for_every_experiment(knife_quick) -> None:
    store, summary = knife_quick
    assert {"wall_seconds", "trials", "failed_trials", "experiments"} <= set(summary)
    records = Store(store).records()
    assert summary["trials"] == len(records) > 0
    assert {r.experiment for r in records} == set(resolve_names(None))
    lines = (store / "trials.jsonl").read_text().splitlines()
    assert len(lines) == len(records)
    models = catalogue.result_models()
    for line, rec in zip(lines, records, strict=True):  # every field present, results typed
        raw = json.loads(line)
        assert raw["schema"] == "tooluse.trial/2"
        assert set(raw) == set(TrialRecord.model_fields) - {"schema_"} | {"schema"}
        assert rec.code["commit"] and "dirty" in rec.code
        assert {"cpu", "cores", "os", "python", "packages"} <= set(rec.machine)
        assert rec.spec_sha256 and len(rec.spec_sha256) == 64
        assert rec.result is None or isinstance(rec.result, models[rec.experiment])
        assert rec.task_file == "knife_cutting"  # a built-in task by name: portable
    grasps = [r for r in records if r.experiment == "grasps"]
    t61 = summary["experiments"]["grasps"]["knife_cutting"]
    assert t61["Table 6.1 C0"] == {"k": sum(r.result.C0 for r in grasps), "n": len(grasps)}
    assert t61["Table 6.1 All"]["k"] == sum(r.result.C0 and r.result.C1 and r.result.C2
                                            and r.result.C3 for r in grasps)
    for r in grasps:
        # the critical load scales agree with the constraints' own verdicts at the reference
        s = r.result.scales["statics"]
        assert (s.C0 >= 1.0) == r.result.C0 and (s.C2 >= 1.0) == r.result.C2
        assert s.joint <= min(s.C0, s.C2) + 1e-6  # one distribution for both: no more
        assert r.result.level_scales["hard"] == 1.0 and r.result.level_scales["none"] == 0.0
    for r in (r for r in records if r.experiment == "layers" and r.status == "ok"):
        # a heavier wrench never lets more IK solutions through (same solutions at each level)
        for i in range(r.result.waypoints):
            assert r.result.passing["hard"][i] <= r.result.ik_solutions[i]
    runs = Store(store).runs()
    assert [e["event"] for e in runs] == ["start", "end"]

    # the store holds trials: a second run into it is refused unless it says --resume
    refused = runner.invoke(app, ["bench", "all", "--quick", "--task", str(KNIFE), "--out",
                                  str(store)])
    assert refused.exit_code == 2 and "--resume" in refused.output
    assert len(refused.output.strip().splitlines()) == 1
    again = runner.invoke(app, ["bench", "all", "--quick", "--task", str(KNIFE), "--out",
                                str(store), "--resume", "--json"])
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout)["ran_now"] == 0  # nothing to do, nothing duplicated
    assert len((store / "trials.jsonl").read_text().splitlines()) == len(records)
    assert len(Store(store).runs()) == 2  # a run with nothing to run only read the store

    # replay one trial alone: the same record, times aside
    trial = next(r for r in records if r.experiment == "grasps").id
    rep = runner.invoke(app, ["bench", "replay", trial, "--store", str(store), "--json"])
    assert rep.exit_code == 0, rep.output
    assert json.loads(rep.stdout)["same"] is True


def _cmd(store: Path, trials: int) -> list[str]:
    return [str(Path(sys.executable).parent / "tooluse"), "bench", "all", "--experiment", "grasps",
            "--task", str(WRENCH), "--trials", str(trials), "--out", str(store), "--resume",
            "--json"]


def test_a_run_killed_with_sigkill_resumes_to_the_same_records(tmp_path: Path) -> None:
    trials = 8
    ref = tmp_path / "ref"
    subprocess.run(_cmd(ref, trials), check=True, capture_output=True, cwd=ROOT, timeout=600)
    reference = _comparable(Store(ref).records())
    assert len(reference) == trials

    store = tmp_path / "killed"
    proc = subprocess.Popen(_cmd(store, trials), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    lines = store / "trials.jsonl"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        if lines.exists() and len(lines.read_bytes().splitlines()) >= 3:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = len(Store(store).records())
    assert 3 <= before < trials, "the kill came too late to test a resume"
    # a write cut short by a crash: a torn last line without its newline
    with open(lines, "ab") as f:
        f.write(b'{"schema": "tooluse.trial/2", "id": "s0/grasps/wrench_tu')
    assert len(Store(store).records()) == before  # the torn line is not a record

    subprocess.run(_cmd(store, trials), check=True, capture_output=True, cwd=ROOT, timeout=600)
    text = lines.read_text()
    assert text.endswith("\n") and "wrench_tu\n" not in text and "wrench_tu{" not in text
    ids = [json.loads(line)["id"] for line in text.splitlines()]
    assert len(ids) == len(set(ids)) == trials  # nothing redone, nothing lost
    assert _comparable(Store(store).records()) == reference


def test_two_workers_and_a_dask_cluster_give_the_records_of_one_process(
        tmp_path: Path) -> None:
    sel = Selection(tasks=(SCREW,), engines=("adaptive",), trials=3, quick=True)
    specs = expand(["grasps", "layers"], sel)
    run = new_run()
    one = run_trials(specs, Store(tmp_path / "one"), run, workers=1)
    two = run_trials(specs, Store(tmp_path / "two"), run, workers=2)
    assert _comparable(one) == _comparable(two)
    assert len(one) == len(specs)

    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        on_dask = run_trials(specs[:3], Store(tmp_path / "dask"), run,
                             dask=cluster.scheduler_address)
    assert _comparable(on_dask) == {k: v for k, v in _comparable(one).items()
                                    if k in {s.id for s in specs[:3]}}


def test_a_trial_that_fails_raises_or_times_out_is_a_record_with_its_reason(
        tmp_path: Path, toy: None) -> None:
    specs = expand(["toy"], Selection(tasks=(), quick=True))
    store = Store(tmp_path)
    ran = run_trials(specs, store, new_run())
    recs = {r.variant: r for r in ran}
    assert recs["ok"].status == "ok"
    assert recs["fail"].status == "failed" and recs["fail"].failed_constraint == "C2"
    assert recs["fail"].result is not None  # what it measured is kept
    assert recs["raise"].status == "error" and recs["raise"].result is None
    assert recs["raise"].reason.startswith("ZeroDivisionError: division by zero (at ")
    assert recs["hang"].status == "timeout" and "0.5 s" in recs["hang"].reason
    assert recs["hang"].wall_seconds < 5
    assert len(store.records()) == len(specs)
    again = execute(specs[0], new_run(), Context())
    assert again.result == next(r for r in ran if r.id == specs[0].id).result


def test_the_store_drops_a_torn_tail_and_names_the_line_and_field_of_a_bad_record(
        tmp_path: Path, toy: None) -> None:
    specs = expand(["toy"], Selection(tasks=()))[:1]
    store = Store(tmp_path)
    rec = execute(specs[0], new_run(), Context())
    store.append(rec)
    with open(store.trials_file, "a") as f:
        f.write('{"id": "half')
    assert [r.id for r in store.records()] == [rec.id]
    store.append(rec)  # cuts the torn tail first; the duplicate id is read once
    assert store.trials_file.read_text().count("\n") == 2
    assert len(store.records()) == 1
    bad = rec.line().replace(f'"draw":{rec.result.draw}', '"draw":"lots"')
    assert bad != rec.line()
    with open(store.trials_file, "a") as f:
        f.write(bad)
    with pytest.raises(ToolUseError, match=r"trials\.jsonl:3: result\.draw: Input should be a "
                       r"valid number.*'lots'"):
        store.records()
    store.trials_file.write_text(rec.line().replace('"draw":', '"drew":'))
    with pytest.raises(ToolUseError, match=r"trials\.jsonl:1: result\.draw: Field required"):
        store.records()
    store.trials_file.write_text(rec.line().replace('"experiment":"toy"', '"experiment":"top"'))
    with pytest.raises(ToolUseError, match=r"trials\.jsonl:1: experiment: unknown experiment "
                       r"'top'; known: grasps"):
        store.records()
    # strictly read: no "yes" for a bool; every bad line said, each with its line and field
    good = execute(specs[0], new_run(), Context()).line()
    store.trials_file.write_text(good.replace('"status":"ok"', '"status":"okay"') + good
                                 + good[:40] + "\n")
    with pytest.raises(ToolUseError) as bad:
        store.records()
    assert str(bad.value).splitlines() == [
        f"{store.trials_file}:1: status: Input should be 'ok', 'failed', 'error' or 'timeout' "
        "(got 'okay')",
        f"{store.trials_file}:3: (record): not a whole JSON record (a line cut short, or "
        "corrupt)"]


def test_a_store_of_the_first_schema_reads_as_the_second(tmp_path: Path) -> None:
    """A ``tooluse.trial/1`` store (before results were typed and robots recorded: as
    dbdf7ba wrote them) reads as ``/2``: the same result, typed; ``{}`` as no result."""
    line = next(x for x in (ROOT / "results" / "trials.jsonl").read_text().splitlines()
                if '"experiment":"grasps"' in x)
    new = json.loads(line)
    old = {k: v for k, v in new.items() if k != "robot"} | {"schema": "tooluse.trial/1"}
    errored = old | {"id": old["id"] + "x", "status": "error", "result": {}}
    (tmp_path / "trials.jsonl").write_text(json.dumps(old) + "\n" + json.dumps(errored) + "\n")
    rec, err = Store(tmp_path).records()
    assert rec.schema_ == "tooluse.trial/2" and rec.robot == ""
    assert rec.result.model_dump() == new["result"] and rec.result.C0 is new["result"]["C0"]
    assert err.result is None


def test_a_toy_experiment_runs_through_bench_all_replay_and_report(
        tmp_path: Path, toy: None) -> None:
    store = tmp_path / "store"
    run = runner.invoke(app, ["bench", "all", "--experiment", "toy", "--out", str(store)])
    assert run.exit_code == 0, run.output
    assert "bench all: 3 trials" in run.output
    (rec, *_) = Store(store).records()
    rep = runner.invoke(app, ["bench", "replay", rec.id, "--store", str(store)])
    assert rep.exit_code == 0 and "the same record as stored" in rep.output
    out = runner.invoke(app, ["report", str(store), "--json"])
    assert out.exit_code == 0, out.output
    summary = json.loads(out.stdout)
    assert summary["figures"] == ["fig_toy"] and "toy.md" in summary["files"]
    draws = [r.result.draw for r in Store(store).records()]
    assert summary["experiments"]["toy"]["mean_draw"]["ok"] == pytest.approx(
        sum(draws) / len(draws))
    assert "| ok | " in (store / "report" / "toy.md").read_text()


def test_bench_all_without_out_writes_a_new_folder_and_leaves_results_alone(
        tmp_path: Path, toy: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    runner.invoke(app, ["bench", "all", "--experiment", "toy", "--out", "results"])
    before = {p.name: p.read_bytes() for p in (tmp_path / "results").iterdir()}
    run = runner.invoke(app, ["bench", "all", "--experiment", "toy", "--json"])
    assert run.exit_code == 0, run.output
    made = Path(json.loads(run.stdout)["store"])
    assert made.parent == Path("tooluse-runs") and made.name.startswith("all-")
    assert len(Store(made).records()) == 3
    again = runner.invoke(app, ["bench", "all", "--experiment", "toy", "--out", "results"])
    assert again.exit_code == 2
    assert again.output.strip().splitlines() == [
        "error: --out results: already holds a results store (3 trials); add --resume to run "
        "only the trials it lacks into it, or give a new --out"]
    assert {p.name: p.read_bytes() for p in (tmp_path / "results").iterdir()} == before
    other = runner.invoke(app, ["bench", "all", "--experiment", "toy", "--trials", "5", "--out",
                                "results", "--resume"])
    assert other.exit_code == 2 and "other params" in other.output  # one selection a store
    assert {p.name: p.read_bytes() for p in (tmp_path / "results").iterdir()} == before


def test_a_single_bench_gives_the_records_of_bench_all_for_the_same_seed(
        tmp_path: Path) -> None:
    one = runner.invoke(app, ["bench", "birrt", "--task", str(WRENCH), "--runs", "1", "--seed",
                              "3", "--out", str(tmp_path / "single")])
    assert one.exit_code == 0, one.output
    assert "BiRRT bench" in one.output and "transit" in one.output
    both = runner.invoke(app, ["bench", "all", "--experiment", "birrt", "--task", str(WRENCH),
                               "--trials", "1", "--seed", "3", "--out", str(tmp_path / "all")])
    assert both.exit_code == 0, both.output
    single = _comparable(Store(tmp_path / "single").records())
    assert len(single) >= 3 and single == _comparable(Store(tmp_path / "all").records())


def test_bench_all_refuses_unknown_experiments_and_engines(tmp_path: Path) -> None:
    bad = runner.invoke(app, ["bench", "all", "--experiment", "grasp", "--out", str(tmp_path)])
    assert bad.exit_code == 2 and "valid: " in bad.output and "grasps" in bad.output
    bad = runner.invoke(app, ["bench", "all", "--engine", "nope", "--out", str(tmp_path)])
    assert bad.exit_code == 2
    assert not (tmp_path / "trials.jsonl").exists()


def test_report_refuses_an_output_it_cannot_write(tmp_path: Path) -> None:
    store = ROOT / "results"
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    bad = runner.invoke(app, ["report", str(store), "--out", str(blocker)])
    assert bad.exit_code == 2 and "--out" in bad.output and "is a file" in bad.output
    bad = runner.invoke(app, ["report", str(store), "--out", str(tmp_path / "rep"),
                              "--ompl-db", str(blocker / "x.db")])
    assert bad.exit_code == 2 and "--ompl-db" in bad.output and "not a directory" in bad.output
    assert not (tmp_path / "rep").exists()  # refused before any work
    assert blocker.read_text() == "not a directory"  # nothing already written is lost
