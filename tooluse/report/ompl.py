"""The motion-planning trials of a results store as an OMPL benchmark database.

:func:`export_ompl_db` writes the ``birrt`` and ``transit`` trials to the SQLite database that
OMPL's ``ompl_benchmark_statistics.py`` builds from benchmark logs, so the file opens in Planner
Arena (plannerarena.org, "Change database") and in OMPL's own scripts.

Schema source: ``scripts/ompl_benchmark_statistics.py`` of github.com/ompl/ompl at commit
``94670b354c618b8d305e98a675887737421f850f`` (``readBenchmarkLog``, ``plotStatistics``,
``computeViews``); the run properties ``src/ompl/tools/benchmark/src/Benchmark.cpp`` (same
commit) logs; the status enum ``StatusType`` of ``src/ompl/base/PlannerStatus.h`` (``UNKNOWN``
= 0, ``INVALID_START``, ``INVALID_GOAL``, ``UNRECOGNIZED_GOAL_TYPE``, ``TIMEOUT``,
``APPROXIMATE_SOLUTION``, ``EXACT_SOLUTION``, ``CRASH``, ``ABORT``, ``INFEASIBLE`` = 9) with the
texts of ``PlannerStatus::asString``; and Planner Arena's ``scripts/plannerarena/server.R``
(it reads the tables ``experiments``, ``plannerConfigs``, ``runs``, ``progress`` and
``enums``, takes the ``runs`` columns after the first three as attributes and the
``experiments`` columns after the first twelve as problem parameters, and selects experiments
by ``name`` and ``version``). Checked against OMPL 2.0.1 (the ``ompl`` wheel on PyPI): its
``ompl/_benchmark_statistics.py`` creates the same tables, and the log its ``Benchmark`` writes
has the enum line ``status|Unknown status|Invalid start|Invalid goal|Unrecognized goal
type|Timeout|Approximate solution|Exact solution|Crash|Unknown status|Unknown status``
(``ABORT`` and ``INFEASIBLE`` have no text of their own) and ``Starting at YYYY-MM-DD
HH:MM:SS``. The tables, as the script creates them::

    experiments(id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL,
                timelimit REAL, memorylimit REAL, runcount INTEGER, version VARCHAR(128),
                hostname VARCHAR(1024), cpuinfo TEXT, date DATETIME, seed VARCHAR(24),
                setup TEXT)
    plannerConfigs(id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL,
                   settings TEXT)
    enums(name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value))
    runs(id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
         <one column per run property>, foreign keys to experiments and plannerConfigs)
    progress(runid INTEGER, time REAL, PRIMARY KEY (runid, time), foreign key to runs)

The script adds a column to ``runs`` per logged property ``"<words> <TYPE>"``, named by the
words joined with ``_`` (``"solution length REAL"`` is ``solution_length REAL``), in the sorted
order ``Benchmark`` logs them. The properties written here are the ones the trials know:
``graph_states INTEGER`` (tree nodes, birrt only), ``solution_length REAL`` (rad of joint space;
null when unsolved, as OMPL logs it only for a solution), ``solved BOOLEAN``, ``status ENUM``
(a ``value`` of ``enums`` where ``name = 'status'``) and ``time REAL`` (s). ``progress`` is
created empty (the trials record no anytime progress). The views
``bestPlannerConfigsPerExperiment`` and ``bestPlannerConfigs`` that the script computes after
reading logs are created too.

Mapping. One OMPL experiment per motion-planning problem, code version, master seed and host:
for ``birrt`` the problem (``knife_cutting/transit``: the record's ``problem``, or for a trial
that timed out or raised the name its ``problem_index`` has in the other trials), for
``transit`` the task and path variable (``knife_cutting xi_m``; the runs of all the task's
feasible assignments together). Planners are ``plannerConfigs`` named as OMPL names geometric
planners (``geometric_<planner>``; Planner Arena and the script strip the prefix for display),
one row per distinct name and settings, shared between experiments. One ``runs`` row per planner
run. ``status``: ``EXACT_SOLUTION`` when solved; a failed run by its reason (start or goal in
collision: ``INVALID_START`` / ``INVALID_GOAL``; a path found that does not certify: ``ABORT``;
otherwise ``TIMEOUT``, OMPL's status for no solution found). A trial that timed out is one
unsolved ``TIMEOUT`` run of time ``time_limit_s``, one that raised an unsolved ``CRASH`` run of
time ``wall_seconds``: for a transit trial, one such run for each path variable it has no run of
(its own and those the store's other trials of the task name; ``<task> (all paths)`` when none
names any). A transit trial that failed for want of a feasible assignment planned no path and is
left out (counted in the summary's ``skipped``). Experiment columns: ``version`` ``tooluse
<version> <commit[:12]>[+dirty]`` (the full ``code`` is in ``setup``), ``hostname`` and
``cpuinfo`` from the record's ``machine``, ``date`` the earliest ``started_utc`` (``YYYY-MM-DD
HH:MM:SS``, UTC), ``seed`` the master seed, ``timelimit`` the largest ``time_limit_s``,
``memorylimit`` 0 (none), ``runcount`` the most runs of one planner, ``totaltime`` the wall time
of its trials (for transit, whose trials span several experiments, the sum of its runs' times).

Why one module over 400 lines: about a third of it is this description of a foreign format,
and the mapping from records to runs and the writing of its tables are one schema.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import sqlite3
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tooluse.atomic import temp_path
from tooluse.bench.birrt import BirrtResult
from tooluse.bench.record import TrialRecord
from tooluse.bench.transit import PathRun, TransitResult
from tooluse.errors import ToolUseError
from tooluse.report.experiments.birrt import problem_names
from tooluse.report.fmt import plural

__all__ = ["MOTION_EXPERIMENTS", "RUN_PROPERTIES", "STATUS", "export_ompl_db"]

MOTION_EXPERIMENTS = ("birrt", "transit")
"""The experiments of a store whose trials are motion-planning runs."""

STATUS = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type",
          "Timeout", "Approximate solution", "Exact solution", "Crash", "Unknown status",
          "Unknown status")
"""The ``status`` enum's descriptions, indexed by ``PlannerStatus::StatusType`` value, as OMPL
2.0.1's ``Benchmark`` logs them (``asString`` has no text of its own for ``ABORT`` and
``INFEASIBLE``)."""

UNKNOWN, INVALID_START, INVALID_GOAL, UNRECOGNIZED_GOAL_TYPE, TIMEOUT = range(5)
APPROXIMATE_SOLUTION, EXACT_SOLUTION, CRASH, ABORT, INFEASIBLE = range(5, 10)

RUN_PROPERTIES = (("graph_states", "INTEGER"), ("solution_length", "REAL"),
                  ("solved", "BOOLEAN"), ("status", "ENUM"), ("time", "REAL"))
"""The ``runs`` columns after ``id, experimentid, plannerid``, in OMPL's (sorted) order."""

TRANSIT_PLANNER = "tooluse BiRRT"

_SCHEMA = """
CREATE TABLE experiments (
    id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL, timelimit REAL,
    memorylimit REAL, runcount INTEGER, version VARCHAR(128), hostname VARCHAR(1024),
    cpuinfo TEXT, date DATETIME, seed VARCHAR(24), setup TEXT);
CREATE TABLE plannerConfigs (
    id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL, settings TEXT);
CREATE TABLE enums (
    name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value));
CREATE TABLE runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
    FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
    FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE TABLE progress (
    runid INTEGER, time REAL, PRIMARY KEY (runid, time),
    FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
"""

# ompl_benchmark_statistics.py's views of the best configuration of each planner (the highest
# mean success, then the lowest mean time), per experiment and over all experiments
_PER_RUN = """SELECT runs.plannerid AS plannerid, plannerConfigs.name AS plannerName,
    runs.experimentid AS experimentid, runs.solved AS solved, runs.time AS total_time
    FROM plannerConfigs INNER JOIN experiments INNER JOIN runs
    ON plannerConfigs.id = runs.plannerid AND experiments.id = runs.experimentid"""
_VIEWS = f"""
CREATE VIEW bestPlannerConfigsPerExperiment AS
    SELECT plannerid, experimentid, MIN(avg_solved) AS avg_solved, avg_total_time FROM (
        SELECT plannerid, plannerName, experimentid, AVG(solved) AS avg_solved,
            AVG(total_time) AS avg_total_time
        FROM ({_PER_RUN}) GROUP BY plannerid, experimentid)
    GROUP BY plannerName, experimentid ORDER BY avg_solved DESC, avg_total_time ASC;
CREATE VIEW bestPlannerConfigs AS
    SELECT plannerid, MIN(avg_solved) AS avg_solved, avg_total_time FROM (
        SELECT plannerid, plannerName, AVG(solved) AS avg_solved,
            AVG(total_time) AS avg_total_time
        FROM ({_PER_RUN}) GROUP BY plannerid)
    GROUP BY plannerName ORDER BY avg_solved DESC, avg_total_time ASC;
"""


@dataclass
class _Run:
    planner: str
    settings: str
    time: float | None
    solved: bool
    status: int
    length: float | None = None
    nodes: int | None = None


@dataclass
class _Experiment:
    name: str
    version: str
    seed: int
    hostname: str
    kind: str  # the store's experiment: birrt or transit
    records: list[TrialRecord] = field(default_factory=list)
    runs: list[_Run] = field(default_factory=list)
    setup: dict[str, Any] = field(default_factory=dict)


def _finite(x: Any) -> float | None:
    """A finite float, or None (OMPL's script stores nan and inf as null)."""
    if x is None or isinstance(x, bool):
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _failure_status(reason: str) -> int:
    """The OMPL status of a planner run that found no (certified) path, from its reason."""
    r = reason.lower()
    if "collision" in r and "start" in r:
        return INVALID_START
    if "collision" in r and "goal" in r:
        return INVALID_GOAL
    if "does not certify" in r:
        return ABORT
    return TIMEOUT


def _version(code: dict[str, Any]) -> str:
    version = code.get("tooluse_version") or code.get("version") or "0.0.0"
    text = f"tooluse {version}"
    commit = code.get("commit")
    if commit:
        text += f" {str(commit)[:12]}"
    if code.get("dirty"):
        text += "+dirty"
    return text


def _hostname(machine: dict[str, Any]) -> str:
    for key in ("hostname", "host", "node"):
        if machine.get(key):
            return str(machine[key])
    return "UNKNOWN"  # what OMPL's Benchmark logs for an unknown host


def _cpuinfo(machine: dict[str, Any]) -> str:
    return "".join(f"{k}: {json.dumps(v) if isinstance(v, dict | list) else v}\n"
                   for k, v in sorted(machine.items()))


def _date(started_utc: str) -> str:
    """``YYYY-MM-DD HH:MM:SS`` (UTC), the form of OMPL's ``Starting at`` line."""
    try:
        t = datetime.datetime.fromisoformat(started_utc.replace("Z", "+00:00"))
    except ValueError:
        return started_utc
    if t.tzinfo is not None:
        t = t.astimezone(datetime.UTC)
    return t.strftime("%Y-%m-%d %H:%M:%S")


def _unsolved_trial_run(rec: TrialRecord, planner: str, settings: str) -> _Run:
    """The one unsolved run that stands for a trial that timed out or raised."""
    if rec.status == "timeout":
        return _Run(planner, settings, rec.time_limit_s, False, TIMEOUT)
    if rec.status == "error":
        return _Run(planner, settings, _finite(rec.wall_seconds), False, CRASH)
    return _Run(planner, settings, _finite(rec.wall_seconds), False,
                _failure_status(rec.reason or rec.failed_constraint or ""))


def _settings(rec: TrialRecord) -> str:
    # OMPL's format: one "name = value" line per common planner property, each followed by ';'
    return f"tooluse experiment = {rec.experiment}\n;"


def _problem_name(task: str, problem: str) -> str:
    """``<task>/<problem>``: the record's name, task-qualified once (``knife_cutting
    knife_cutting/transit`` and ``transit`` of ``knife_cutting`` are ``knife_cutting/transit``)."""
    if task and problem.startswith(f"{task} ") and task in problem[len(task) + 1:]:
        problem = problem[len(task) + 1:]
    if task and task not in problem:
        problem = f"{task}/{problem}"
    return problem


def _birrt_problem(rec: TrialRecord, known: dict[tuple[str, Any], str]) -> str:
    index = rec.params.get("problem_index")
    problem = (rec.result.problem if rec.result is not None else None) or known.get(
        (rec.task, index)) or (f"problem {index}" if index is not None else "problem ?")
    return _problem_name(rec.task, problem)


def _birrt_run(rec: TrialRecord) -> _Run:
    name, settings = f"geometric_{rec.variant or '?'}", _settings(rec)
    res: BirrtResult | None = rec.result
    if rec.status in ("timeout", "error") or res is None:
        return _unsolved_trial_run(rec, name, settings)
    return _Run(name, settings, res.seconds, res.ok,
                EXACT_SOLUTION if res.ok else _failure_status(res.reason),
                length=res.length_rad if res.ok else None, nodes=res.nodes)


def _path_run(rec: TrialRecord, planner: str, run: PathRun) -> _Run:
    return _Run(planner, _settings(rec), run.seconds, run.ok,
                EXACT_SOLUTION if run.ok else _failure_status(run.reason),
                length=run.length_rad if run.ok else None)


def _group(records: Iterable[TrialRecord]) -> tuple[list[_Experiment], int]:
    """The records' runs, gathered into OMPL experiments (in the order first seen), and how
    many motion-planning trials had no planner run (a transit trial that found no feasible
    assignment: status ``failed``, no paths)."""
    experiments: dict[tuple[str, str, int, str], _Experiment] = {}
    skipped = 0

    def experiment(rec: TrialRecord, name: str) -> _Experiment:
        key = (name, _version(rec.code), rec.master_seed, _hostname(rec.machine))
        if key not in experiments:
            experiments[key] = _Experiment(*key, kind=rec.experiment)
        exp = experiments[key]
        if not exp.records or exp.records[-1] is not rec:
            exp.records.append(rec)
        return exp

    motion = [r for r in records if r.experiment in MOTION_EXPERIMENTS]
    problems = problem_names([r for r in motion if r.experiment == "birrt"])
    # the path variables (and their kinds) of each task, from the transit trials that ran
    variables: dict[str, dict[str, str]] = {}
    for rec in motion:
        if rec.experiment == "transit" and rec.result is not None:
            for var in rec.result.paths:
                variables.setdefault(rec.task, {})[var] = rec.result.kinds.get(var, "")
    for rec in motion:
        if rec.experiment == "birrt":
            exp = experiment(rec, _birrt_problem(rec, problems))
            exp.runs.append(_birrt_run(rec))
            continue
        planner = f"geometric_{TRANSIT_PLANNER}"
        res: TransitResult | None = rec.result
        paths = res.paths if res is not None else {}
        kinds = res.kinds if res is not None else {}
        known = variables.get(rec.task) or {}
        names = list(paths) + [v for v in kinds if v not in paths]
        if not names and rec.status == "failed":
            skipped += 1  # no feasible assignment: no path was planned
            continue
        if rec.status in ("error", "timeout") or not names:
            # a trial cut short planned (or failed to plan) the task's other paths too
            names += [v for v in known if v not in names]
        for var in names or [""]:
            exp = experiment(rec, f"{rec.task} {var}" if var else f"{rec.task} (all paths)")
            if var:
                exp.setup.setdefault("path kind", kinds.get(var) or known.get(var, ""))
            runs = paths.get(var) or []
            if runs:
                exp.runs += [_path_run(rec, planner, run) for run in runs]
            else:  # no run recorded: one unsolved run for the trial, never dropped
                exp.runs.append(_unsolved_trial_run(rec, planner, _settings(rec)))
    return list(experiments.values()), skipped


def _setup_text(exp: _Experiment) -> str:
    recs = exp.records
    lines = [f"tooluse experiment: {exp.kind}",
             f"problem: {exp.name}"]
    lines += [f"{k}: {v}" for k, v in exp.setup.items() if v]
    for label, values in (("task", {r.task for r in recs}),
                          ("task file", {r.task_file for r in recs}),
                          ("spec sha256", {r.spec_sha256 or "" for r in recs}),
                          ("run id", {r.run_id for r in recs})):
        values.discard("")
        if values:
            lines.append(f"{label}: {', '.join(sorted(values))}")
    codes = sorted({json.dumps(r.code, sort_keys=True) for r in recs})
    lines += [f"code: {c}" for c in codes]
    statuses = {s: sum(r.status == s for r in recs) for s in ("ok", "failed", "error", "timeout")}
    lines.append(f"trials: {len(recs)} ("
                 + ", ".join(f"{n} {s}" for s, n in statuses.items() if n) + ")")
    return "\n".join(lines) + "\n"


def _write(conn: sqlite3.Connection, experiments: list[_Experiment]) -> dict[str, int]:
    c = conn.cursor()
    c.execute("PRAGMA foreign_keys = ON")
    c.executescript(_SCHEMA)
    for name, typ in RUN_PROPERTIES:  # as the script adds each logged property
        c.execute(f"ALTER TABLE runs ADD {name} {typ}")
    c.executemany("INSERT INTO enums (name, value, description) VALUES ('status', ?, ?)",
                  list(enumerate(STATUS)))
    planner_ids: dict[tuple[str, str], int] = {}
    n_runs = n_solved = 0
    for exp in experiments:
        per_planner: dict[str, int] = {}
        for run in exp.runs:
            per_planner[run.planner] = per_planner.get(run.planner, 0) + 1
        if exp.kind == "birrt":
            totaltime = sum(_finite(r.wall_seconds) or 0.0 for r in exp.records)
        else:
            totaltime = sum(run.time or 0.0 for run in exp.runs)
        c.execute(
            "INSERT INTO experiments (name, totaltime, timelimit, memorylimit, runcount, "
            "version, hostname, cpuinfo, date, seed, setup) VALUES (?,?,?,?,?,?,?,?,?,?,?)",
            (exp.name, totaltime, max(r.time_limit_s for r in exp.records), 0.0,
             max(per_planner.values()), exp.version, exp.hostname,
             _cpuinfo(exp.records[0].machine), min(_date(r.started_utc) for r in exp.records),
             str(exp.seed), _setup_text(exp)))
        exp_id = c.lastrowid
        for run in exp.runs:
            key = (run.planner, run.settings)
            if key not in planner_ids:
                c.execute("INSERT INTO plannerConfigs (name, settings) VALUES (?, ?)", key)
                planner_ids[key] = int(c.lastrowid or 0)
            c.execute("INSERT INTO runs (experimentid, plannerid, graph_states, solution_length,"
                      " solved, status, time) VALUES (?,?,?,?,?,?,?)",
                      (exp_id, planner_ids[key], run.nodes, run.length, int(run.solved),
                       run.status, run.time))
            n_runs += 1
            n_solved += run.solved
    c.executescript(_VIEWS)
    conn.commit()
    return {"experiments": len(experiments), "planners": len(planner_ids), "runs": n_runs,
            "solved": n_solved}


def export_ompl_db(records: list[TrialRecord], path: Path) -> dict[str, Any]:
    """Write the ``birrt`` and ``transit`` trials of ``records`` to ``path`` as an OMPL
    benchmark database (the schema in the module docstring), replacing any file there.

    The database is built in a temporary file beside it (:func:`~tooluse.atomic.temp_path`)
    and moved over ``path`` when complete, so ``path``
    is the old file or the new one, never a partial one. Returns ``{"path", "experiments",
    "planners", "runs", "solved", "skipped"}``: the rows written to ``experiments``,
    ``plannerConfigs`` and ``runs``, how many runs solved, and how many transit trials were
    left out because they found no feasible assignment (no path planned). Raises
    :class:`~tooluse.errors.ToolUseError` when the records hold no motion-planning run.
    """
    path = Path(path)
    experiments, skipped = _group(records)
    if not experiments:
        found = sorted({r.experiment for r in records})
        held = (f"only {', '.join(found)} trials" if found and set(found).isdisjoint(
                    MOTION_EXPERIMENTS) else
                f"{plural(skipped, 'transit trial')} that found no feasible assignment"
                if found else
                "no trials")
        raise ToolUseError(
            f"no motion-planning trials to export to OMPL: the records hold {held} "
            f"(exported: {', '.join(MOTION_EXPERIMENTS)} trials; run those benchmarks first)")
    tmp = temp_path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.unlink(missing_ok=True)
        try:
            conn = sqlite3.connect(tmp)
            try:
                summary = _write(conn, experiments)
            finally:
                conn.close()
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    except (OSError, sqlite3.Error) as exc:  # a file in the way, no permission, a full disk
        raise ToolUseError(f"{path}: cannot write the database there ({exc})") from None
    return {"path": str(path), **summary, "skipped": skipped}
