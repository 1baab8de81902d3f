"""``tooluse.report.ompl``: the motion-planning trials as an OMPL benchmark database.

The database is read back with sqlite3 the way OMPL's tools read it: the tables and columns
``ompl_benchmark_statistics.py`` creates and Planner Arena (``plannerarena/server.R``) reads,
and the queries of the script's ``plotStatistics`` / ``plotAttribute`` and ``computeViews``.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tooluse.bench.catalogue import result_models
from tooluse.bench.record import TrialRecord, trial_id
from tooluse.bench.store import Store
from tooluse.errors import ToolUseError
from tooluse.report.ompl import STATUS, export_ompl_db

MASTER = 7
CODE = {"version": "0.1.0", "commit": "0123456789abcdef0123456789abcdef01234567",
        "dirty": False}
MACHINE = {"cpu": "AMD EPYC", "cores": 2, "os": "Linux-6.1-x86_64", "hostname": "bench-host",
           "python": "3.11.7", "packages": {"numpy": "2.1.0"}}
VERSION = "tooluse 0.1.0 0123456789ab"
TIME_LIMIT = 60.0

# OMPL's PlannerStatus::StatusType values
INVALID_START, TIMEOUT, EXACT_SOLUTION, CRASH = 1, 4, 6, 7


TPARAMS = {"assignments": 1, "runs": 3}
"""A transit trial's params."""


def _record(experiment: str, task: str, variant: str, index: int, status: str,
            result: dict[str, Any], params: dict[str, Any], wall: float = 1.0,
            reason: str = "") -> TrialRecord:
    return TrialRecord(
        id=trial_id(MASTER, experiment, task, variant, index), experiment=experiment,
        task=task, task_file=f"specs/tasks/{task}.yaml", variant=variant, index=index,
        master_seed=MASTER, seed=1000 + index, params=params, time_limit_s=TIME_LIMIT,
        spec_sha256="ab" * 32, code=CODE, machine=MACHINE, run_id="run-1",
        started_utc=f"2025-03-01T12:00:{index:02d}+00:00", status=status, reason=reason,
        wall_seconds=wall,
        result=result_models()[experiment].model_validate(result) if result else None)


PROBLEMS = ("transit", "transfer")


def _birrt(planner: str, p_index: int, index: int, ok: bool, seconds: float,
           length: float | None, nodes: int | None, reason: str = "") -> TrialRecord:
    """A birrt record as ``tooluse.bench.birrt`` writes it."""
    result = {"planner": planner, "problem": f"knife_cutting knife_cutting/{PROBLEMS[p_index]}",
              "ok": ok, "seconds": seconds, "length_rad": length, "nodes": nodes,
              "iterations": None, "reason": reason}
    return _record("birrt", "knife_cutting", planner, index, "ok" if ok else "failed", result,
                   {"planner": planner, "problem_index": p_index, "run": index},
                   wall=seconds + 0.5, reason=reason)


def _records() -> list[TrialRecord]:
    p1, p2 = 0, 1
    recs = [
        _birrt("tooluse", p1, 0, True, 0.25, 3.5, 120),
        _birrt("tooluse", p1, 1, True, 0.5, 4.0, 200),
        _birrt("tooluse", p1, 2, False, 2.0, None, 5000,
               reason="no path after 5000 iterations, trees of 2500 (start) and 2500 (goal) "
                      "nodes"),
        _birrt("pybullet-planning", p1, 3, True, 0.75, 5.0, None),
        _birrt("tooluse", p2, 4, True, 0.125, 2.0, 40),
        _birrt("pybullet-planning", p2, 5, False, 0.01, None, 0,
               reason="start configuration is in collision"),
        # a trial that ran past its limit: no result at all, the problem only by its index
        _record("birrt", "knife_cutting", "pybullet-planning", 6, "timeout", {},
                {"planner": "pybullet-planning", "problem_index": p2, "run": 6},
                wall=TIME_LIMIT, reason="timed out after 60 s"),
        # a trial that raised
        _record("birrt", "knife_cutting", "tooluse", 7, "error", {},
                {"planner": "tooluse", "problem_index": p2, "run": 7}, wall=0.3,
                reason="RuntimeError: boom"),
    ]
    paths = {
        "xi_t": [{"ok": True, "seconds": 0.1, "length_rad": 1.5, "reason": ""},
                 {"ok": True, "seconds": 0.2, "length_rad": 1.25, "reason": ""},
                 {"ok": False, "seconds": 3.0, "length_rad": None,
                  "reason": "no path after 3000 iterations"}],
        "xi_m": [{"ok": True, "seconds": 0.3, "length_rad": 2.5, "reason": ""},
                 {"ok": True, "seconds": 0.4, "length_rad": 2.75, "reason": ""},
                 {"ok": True, "seconds": 0.5, "length_rad": 3.0, "reason": ""}],
    }
    recs.append(_record("transit", "knife_cutting", "", 0, "ok",
                        {"paths": paths, "kinds": {"xi_t": "transit", "xi_m": "transfer"}},
                        TPARAMS, wall=4.0))
    # a transit trial that found no feasible assignment planned no path: not a planner run
    recs.append(_record("transit", "knife_cutting", "", 1, "failed", {}, TPARAMS,
                        reason="no feasible assignment for this seed: C2 failed"))
    # other experiments are not motion planning and are left out
    recs.append(_record("ik", "knife_cutting", "tracik", 0, "ok",
                        {"solver": "tracik", "targets": 10, "solved": 9, "seconds": [0.1] * 9,
                         "total_seconds": 1.0, "distinct": [1] * 9,
                         "max_position_error_m": 0.0, "max_orientation_error_rad": 0.0},
                        {"solver": "tracik", "targets": 10}))
    return recs


@pytest.fixture
def db(tmp_path: Path) -> Iterator[tuple[sqlite3.Connection, dict[str, Any]]]:
    summary = export_ompl_db(_records(), tmp_path / "benchmark.db")
    conn = sqlite3.connect(tmp_path / "benchmark.db")
    yield conn, summary
    conn.close()


def _columns(conn: sqlite3.Connection, table: str) -> list[tuple[str, str]]:
    return [(row[1], row[2]) for row in conn.execute(f"PRAGMA table_info({table})")]


def _experiment_id(conn: sqlite3.Connection, name: str) -> int:
    (eid,) = conn.execute("SELECT id FROM experiments WHERE name = ?", (name,)).fetchone()
    return int(eid)


def _runs(conn: sqlite3.Connection, experiment: str, planner: str) -> list[dict[str, Any]]:
    """The runs of one planner in one experiment, joined as Planner Arena joins them."""
    cur = conn.execute(
        "SELECT runs.* FROM plannerConfigs INNER JOIN runs ON plannerConfigs.id = runs.plannerid"
        " INNER JOIN experiments ON runs.experimentid = experiments.id"
        " WHERE experiments.name = ? AND experiments.version = ? AND plannerConfigs.name = ?"
        " ORDER BY runs.id", (experiment, VERSION, planner))
    names = [d[0] for d in cur.description]
    return [dict(zip(names, row, strict=True)) for row in cur.fetchall()]


def test_tables_and_columns_are_ompls(db: tuple[sqlite3.Connection, dict[str, Any]]) -> None:
    conn, _ = db
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"experiments", "plannerConfigs", "enums", "runs", "progress"} <= tables
    # exactly the twelve columns the script creates (Planner Arena takes any after the
    # twelfth as problem parameters)
    assert _columns(conn, "experiments") == [
        ("id", "INTEGER"), ("name", "VARCHAR(512)"), ("totaltime", "REAL"),
        ("timelimit", "REAL"), ("memorylimit", "REAL"), ("runcount", "INTEGER"),
        ("version", "VARCHAR(128)"), ("hostname", "VARCHAR(1024)"), ("cpuinfo", "TEXT"),
        ("date", "DATETIME"), ("seed", "VARCHAR(24)"), ("setup", "TEXT")]
    assert _columns(conn, "plannerConfigs") == [
        ("id", "INTEGER"), ("name", "VARCHAR(512)"), ("settings", "TEXT")]
    assert _columns(conn, "enums") == [
        ("name", "VARCHAR(512)"), ("value", "INTEGER"), ("description", "TEXT")]
    assert _columns(conn, "progress") == [("runid", "INTEGER"), ("time", "REAL")]
    # the three ids first (both tools skip them), then Benchmark.cpp's property names with
    # '_' for ' ', in its sorted order
    assert _columns(conn, "runs") == [
        ("id", "INTEGER"), ("experimentid", "INTEGER"), ("plannerid", "INTEGER"),
        ("graph_states", "INTEGER"), ("solution_length", "REAL"), ("solved", "BOOLEAN"),
        ("status", "ENUM"), ("time", "REAL")]
    fks = {(r[2], r[3], r[4]) for r in conn.execute("PRAGMA foreign_key_list(runs)")}
    assert fks == {("experiments", "experimentid", "id"), ("plannerConfigs", "plannerid", "id")}
    assert conn.execute("PRAGMA foreign_key_check").fetchall() == []
    assert conn.execute("PRAGMA integrity_check").fetchone() == ("ok",)


def test_counts(db: tuple[sqlite3.Connection, dict[str, Any]]) -> None:
    conn, summary = db
    names = [r[0] for r in conn.execute("SELECT name FROM experiments ORDER BY id")]
    assert names == ["knife_cutting/transit", "knife_cutting/transfer", "knife_cutting xi_t",
                     "knife_cutting xi_m"]
    planners = [r[0] for r in conn.execute("SELECT name FROM plannerConfigs ORDER BY id")]
    assert sorted(planners) == ["geometric_pybullet-planning", "geometric_tooluse",
                                "geometric_tooluse BiRRT"]
    (n_runs,) = conn.execute("SELECT count(*) FROM runs").fetchone()
    assert n_runs == 8 + 2 * 3  # one per birrt trial (none dropped), one per transit run
    assert summary["experiments"] == 4
    assert summary["planners"] == 3
    assert summary["runs"] == n_runs
    assert summary["solved"] == 4 + 5
    assert summary["skipped"] == 1
    # runs per (experiment, planner), as plotStatistics counts them
    eid = _experiment_id(conn, "knife_cutting/transit")
    counts = sorted(r[0] for r in conn.execute(
        "SELECT count(*) FROM runs WHERE runs.experimentid = ? GROUP BY runs.plannerid", (eid,)))
    assert counts == [1, 3]
    for var in ("xi_t", "xi_m"):
        assert len(_runs(conn, f"knife_cutting {var}", "geometric_tooluse BiRRT")) == 3


def test_experiment_rows(db: tuple[sqlite3.Connection, dict[str, Any]]) -> None:
    conn, _ = db
    cur = conn.execute("SELECT * FROM experiments WHERE name = 'knife_cutting/transfer'")
    row = dict(zip([d[0] for d in cur.description], cur.fetchone(), strict=True))
    assert row["version"] == VERSION
    assert row["hostname"] == "bench-host"
    assert "AMD EPYC" in row["cpuinfo"] and "cores: 2" in row["cpuinfo"]
    assert row["seed"] == str(MASTER)
    assert row["timelimit"] == TIME_LIMIT
    assert row["memorylimit"] == 0
    assert row["runcount"] == 2  # two runs of each planner
    assert row["date"] == "2025-03-01 12:00:04"  # the earliest trial's start, OMPL's form
    assert row["totaltime"] == pytest.approx(0.625 + 0.51 + TIME_LIMIT + 0.3)
    assert CODE["commit"] in row["setup"]
    cur = conn.execute("SELECT setup FROM experiments WHERE name = 'knife_cutting xi_m'")
    assert "path kind: transfer" in cur.fetchone()[0]


def test_solved_run(db: tuple[sqlite3.Connection, dict[str, Any]]) -> None:
    conn, _ = db
    first = _runs(conn, "knife_cutting/transit", "geometric_tooluse")[0]
    assert first["solved"] == 1
    assert first["status"] == EXACT_SOLUTION
    assert first["time"] == pytest.approx(0.25)
    assert first["solution_length"] == pytest.approx(3.5)
    assert first["graph_states"] == 120
    transfer = _runs(conn, "knife_cutting xi_m", "geometric_tooluse BiRRT")
    assert [r["solution_length"] for r in transfer] == pytest.approx([2.5, 2.75, 3.0])
    assert [r["time"] for r in transfer] == pytest.approx([0.3, 0.4, 0.5])
    assert all(r["graph_states"] is None for r in transfer)  # not recorded by transit


def test_failed_timeout_and_error_runs_are_unsolved(
        db: tuple[sqlite3.Connection, dict[str, Any]]) -> None:
    conn, _ = db
    failed = _runs(conn, "knife_cutting/transit", "geometric_tooluse")[2]
    assert (failed["solved"], failed["status"], failed["solution_length"]) == (0, TIMEOUT, None)
    assert failed["time"] == pytest.approx(2.0)
    assert failed["graph_states"] == 5000
    pb = _runs(conn, "knife_cutting/transfer", "geometric_pybullet-planning")
    assert [(r["solved"], r["status"]) for r in pb] == [(0, INVALID_START), (0, TIMEOUT)]
    assert pb[1]["time"] == TIME_LIMIT  # a timed-out trial takes its limit
    assert pb[1]["solution_length"] is None
    (other,) = _runs(conn, "knife_cutting/transit", "geometric_pybullet-planning")
    assert other["solved"] == 1 and other["graph_states"] is None  # it counts no nodes
    ours = _runs(conn, "knife_cutting/transfer", "geometric_tooluse")
    assert [(r["solved"], r["status"]) for r in ours] == [(1, EXACT_SOLUTION), (0, CRASH)]
    assert ours[1]["time"] == pytest.approx(0.3)
    xi_t = _runs(conn, "knife_cutting xi_t", "geometric_tooluse BiRRT")
    assert [(r["solved"], r["status"]) for r in xi_t] == [
        (1, EXACT_SOLUTION), (1, EXACT_SOLUTION), (0, TIMEOUT)]


def test_status_values_map_through_the_enums_table(
        db: tuple[sqlite3.Connection, dict[str, Any]]) -> None:
    conn, _ = db
    enum = conn.execute(
        "SELECT value, description FROM enums WHERE name = 'status' ORDER BY value").fetchall()
    assert enum == list(enumerate(STATUS))
    assert len(enum) == 10  # PlannerStatus::TYPE_COUNT
    # every status written is a value of the enum
    orphans = conn.execute("SELECT count(*) FROM runs LEFT JOIN enums ON enums.name = 'status'"
                           " AND enums.value = runs.status WHERE enums.value IS NULL")
    assert orphans.fetchone() == (0,)
    described = dict(conn.execute(
        "SELECT enums.description, count(*) FROM runs INNER JOIN enums ON enums.name = 'status'"
        " AND enums.value = runs.status GROUP BY runs.status").fetchall())
    assert described == {"Exact solution": 9, "Timeout": 2 + 1, "Invalid start": 1,
                         "Crash": 1}
    # solved exactly when the status is an exact solution
    assert conn.execute("SELECT count(*) FROM runs WHERE solved != (status = 6)").fetchone() \
        == (0,)


def test_ompl_benchmark_statistics_queries(
        db: tuple[sqlite3.Connection, dict[str, Any]]) -> None:
    """What ``plotStatistics`` and ``plotAttribute`` select, and the views of
    ``computeViews``."""
    conn, _ = db
    conn.execute("PRAGMA FOREIGN_KEYS = ON")
    planners = [(pid, name.replace("geometric_", "").replace("control_", ""))
                for pid, name in conn.execute("SELECT id, name FROM plannerConfigs")]
    col_info = conn.execute("PRAGMA table_info(runs)").fetchall()[3:]
    plotted = [c[1] for c in col_info if c[2] in ("BOOLEAN", "ENUM", "INTEGER", "REAL")]
    assert plotted == ["graph_states", "solution_length", "solved", "status", "time"]
    for attribute in plotted:
        for pid, _name in planners:
            values = [t[0] for t in conn.execute(
                f"SELECT {attribute} FROM runs WHERE plannerid = {pid} AND {attribute} IS NOT "
                "NULL")]
            assert all(isinstance(v, int | float) for v in values)
    descriptions = [t[0] for t in conn.execute(
        "SELECT description FROM enums where name IS \"status\"")]
    assert len(descriptions) == 10
    (tooluse,) = [pid for pid, name in planners if name == "tooluse"]
    solved = [t[0] for t in conn.execute(
        f"SELECT solved FROM runs WHERE plannerid = {tooluse} AND solved IS NOT NULL")]
    assert sum(solved) * 100.0 / len(solved) == pytest.approx(100 * 3 / 5)
    (missing,) = conn.execute(
        f"SELECT count(*) FROM runs WHERE plannerid = {tooluse} AND solution_length IS NULL"
    ).fetchone()
    assert missing == 2  # the failed and the crashed run
    for eid, _name, timelimit, memorylimit in conn.execute(
            "SELECT id, name, timelimit, memorylimit FROM experiments").fetchall():
        assert timelimit == TIME_LIMIT and memorylimit == 0
        assert conn.execute("SELECT count(*) FROM runs WHERE runs.experimentid = ? "
                            "GROUP BY runs.plannerid", (eid,)).fetchall()
    best = conn.execute("SELECT plannerid, experimentid, avg_solved, avg_total_time "
                        "FROM bestPlannerConfigsPerExperiment").fetchall()
    assert len(best) == 2 + 2 + 1 + 1  # (planner, experiment) pairs
    overall = {pid: (s, t) for pid, s, t in conn.execute(
        "SELECT plannerid, avg_solved, avg_total_time FROM bestPlannerConfigs")}
    assert overall[tooluse][0] == pytest.approx(3 / 5)
    assert overall[tooluse][1] == pytest.approx((0.25 + 0.5 + 2.0 + 0.125 + 0.3) / 5)


def test_overwrites_atomically(tmp_path: Path) -> None:
    path = tmp_path / "out" / "benchmark.db"
    export_ompl_db(_records(), path)
    recs = [r for r in _records() if r.experiment == "birrt"]
    summary = export_ompl_db(recs, path)
    assert summary["experiments"] == 2 and summary["runs"] == 8
    with sqlite3.connect(path) as conn:
        assert conn.execute("SELECT count(*) FROM runs").fetchone() == (8,)
    assert sorted(p.name for p in path.parent.iterdir()) == ["benchmark.db"]  # no .tmp left


def test_from_a_store(tmp_path: Path) -> None:
    store = Store(tmp_path / "results")
    for rec in _records():
        store.append(rec)
    summary = export_ompl_db(store.records(), tmp_path / "benchmark.db")
    assert (summary["experiments"], summary["planners"], summary["runs"]) == (4, 3, 14)


def test_transit_trial_cut_short_is_one_unsolved_run_per_path(tmp_path: Path) -> None:
    recs = [r for r in _records() if r.experiment == "transit"]
    recs.append(_record("transit", "knife_cutting", "", 2, "timeout", {}, TPARAMS,
                        wall=TIME_LIMIT))
    recs.append(_record("transit", "screw_driving", "", 0, "error", {}, TPARAMS,
                        wall=0.2, reason="ValueError: bad"))
    summary = export_ompl_db(recs, tmp_path / "benchmark.db")
    assert summary["runs"] == 6 + 2 + 1
    with sqlite3.connect(tmp_path / "benchmark.db") as conn:
        for var in ("xi_t", "xi_m"):
            last = _runs(conn, f"knife_cutting {var}", "geometric_tooluse BiRRT")[-1]
            assert (last["solved"], last["status"], last["time"]) == (0, TIMEOUT, TIME_LIMIT)
        (crash,) = _runs(conn, "screw_driving (all paths)", "geometric_tooluse BiRRT")
        assert (crash["solved"], crash["status"]) == (0, CRASH)


def test_no_motion_planning_trials_is_a_clear_error(tmp_path: Path) -> None:
    recs = [r for r in _records() if r.experiment == "ik"]
    with pytest.raises(ToolUseError, match="no motion-planning trials"):
        export_ompl_db(recs, tmp_path / "benchmark.db")
    with pytest.raises(ToolUseError, match="no trials"):
        export_ompl_db([], tmp_path / "benchmark.db")
    unplanned = [r for r in _records() if r.experiment == "transit" and r.status == "failed"]
    with pytest.raises(ToolUseError, match="found no feasible assignment"):
        export_ompl_db(unplanned, tmp_path / "benchmark.db")
    assert not (tmp_path / "benchmark.db").exists()
