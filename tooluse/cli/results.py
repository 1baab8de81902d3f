"""``tooluse bench all``, ``tooluse bench replay`` and ``tooluse report``: experiments into a
results store, one trial replayed, the tables and figures from the store; and what the single
benches (``tooluse bench birrt|solve|ik|follow``, :mod:`tooluse.cli.bench`) share with
``bench all``: one store, one runner, one summary.

Why one module over 400 lines: the commands that write and read a store share its options,
its opening, its lock and its summary; split, each half would import the other's."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Annotated, Any

import typer

from tooluse.cli.common import (
    JsonOption,
    Progress,
    TasksOption,
    app,
    bench_app,
    check_output,
    check_output_dir,
    err,
    out,
    print_table,
    say_shadow,
    task_files,
    user_errors,
)
from tooluse.errors import ToolUseError

OutOption = Annotated[Path | None, typer.Option(
    "--out", help="the results store (a directory); default: a new folder "
    "tooluse-runs/NAME-UTCTIME (NAME: the command)")]
ResumeOption = Annotated[bool, typer.Option(
    "--resume", help="run only the trials the --out store lacks, into it (without it, a "
    "store that holds trials is refused)")]
WorkersOption = Annotated[int, typer.Option(min=1, help="parallel worker processes")]
WaitOption = Annotated[bool, typer.Option(
    "--wait", help="when another run is writing the store, wait for it to end (without it, "
    "this run is refused)")]
DaskOption = Annotated[str | None, typer.Option(
    help="address of a Dask distributed scheduler (tcp://host:8786) to run the trials on")]
TimeLimitOption = Annotated[float | None, typer.Option(
    "--time-limit", min=0.001, help="per-trial limit in s (default: each experiment's)")]
RUNS_DIR = Path("tooluse-runs")


def open_store(given: Path | None, name: str, resume: bool) -> Any:
    """The store a run writes: ``given`` (refused when it holds trials, unless ``resume``),
    else a new folder under ``tooluse-runs/``."""
    from tooluse.bench.store import Store

    if given is None:
        if resume:
            raise ToolUseError("--resume: name the store to resume with --out DIR")
        stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
        given, k = RUNS_DIR / f"{name}-{stamp}", 2
        while given.exists():
            given, k = RUNS_DIR / f"{name}-{stamp}-{k}", k + 1
    check_output_dir(given, "--out")
    try:
        st = Store(given)
    except ToolUseError as exc:
        raise ToolUseError(f"--out {exc}") from None
    if st.holds_trials() and not resume:
        from tooluse.report.fmt import plural

        n = plural(len(st.done_ids()), "trial")
        raise ToolUseError(f"--out {given}: already holds a results store ({n}); add --resume "
                           "to run only the trials it lacks into it, or give a new --out")
    return st


def engines_of(given: list[str] | None) -> tuple[str, ...]:
    """The engines named (each checked), else every registered engine."""
    from tooluse.engine.engines import engines, make_engine

    if not given:
        return tuple(engines())
    for e in given:
        try:
            make_engine(e)  # refuses an unknown engine or option with the valid ones
        except ToolUseError as exc:
            raise ToolUseError(f"--engine {e}: {exc}") from None
    return tuple(given)


@dataclass(frozen=True)
class RunSummary:
    """One invocation over a selection: its store, experiments, the selection's records, how
    many ran now and were there already, the wall time (s) and the run's id and code."""

    store: Path
    names: list[str]
    records: list[Any]
    ran: int
    already: int
    wall_seconds: float
    run_id: str
    code: dict[str, Any]
    others: int = 0
    """Trials of these experiments the store holds outside the selection (other planners,
    engines, robots, sizes or seeds), which ``tooluse report`` shows and this summary not."""


def selection_meta(names: list[str], sel: Any) -> dict[str, Any]:
    """The selection as ``runs.jsonl`` records it (enough to expand it again)."""
    return {"experiments": names, "selection": {**asdict(sel),
                                                 "tasks": [str(t) for t in sel.tasks]}}


def run_selection(names: list[str], sel: Any, st: Any, *, workers: int = 1,
                  dask: str | None = None, title: str = "bench", wait: bool = False
                  ) -> RunSummary:
    """Run the trials of ``names`` for ``sel`` that ``st`` lacks, with progress on stderr,
    holding the store's lock (:mod:`tooluse.bench.lock`; ``wait``: for another writer), and
    record the invocation in ``runs.jsonl``; with nothing to run, only read the store (no
    lock: ``tooluse bench <name> --out STORE --resume`` is a view of it)."""
    from tooluse.bench.catalogue import expand
    from tooluse.bench.lock import store_lock

    specs, done = expand(names, sel), st.by_id()
    for note in st.notes:
        err.print(f"note: {note}", markup=False)
    if not any(s.id not in done for s in specs):  # a view: nothing to write
        return _run_locked(names, sel, specs, st, done, workers, dask, title)
    st.root.mkdir(parents=True, exist_ok=True)
    with store_lock(st.root, wait=wait, say=lambda m: err.print(m, markup=False)):
        return _run_locked(names, sel, specs, st, st.by_id(), workers, dask, title)


def _run_locked(names: list[str], sel: Any, specs: list[Any], st: Any, done: dict[str, Any],
                workers: int, dask: str | None, title: str) -> RunSummary:
    """:func:`run_selection`'s work, with the store's lock held when it writes."""
    from tooluse.bench.runner import check_fits, new_run, run_trials

    check_fits(specs, st, done)
    todo = sum(s.id not in done for s in specs)
    run = new_run()
    if todo:
        st.add_run({"run_id": run.run_id, "event": "start", "argv": sys.argv[1:],
                    **selection_meta(names, sel), "workers": workers, "dask": dask,
                    "selected": len(specs), "to_run": todo, "code": run.code,
                    "machine": run.machine, "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                 time.gmtime())})
    t0 = time.perf_counter()
    counts = {"ok": 0, "failed": 0, "error": 0, "timeout": 0}
    with Progress(f"{title} ({st.root})", todo) as bar:

        def advance(rec: Any) -> None:
            counts[rec.status] += 1
            bar.advance(f"{rec.experiment} {rec.task}: {rec.status}; not ok so far "
                        f"{sum(counts.values()) - counts['ok']}")

        try:
            new = run_trials(specs, st, run, workers=workers, dask=dask, on_record=advance,
                             done=done)
        except ToolUseError as exc:
            raise ToolUseError(f"--dask {exc}" if dask else str(exc)) from None
    wall = time.perf_counter() - t0
    if todo:
        st.add_run({"run_id": run.run_id, "event": "end", "wall_seconds": wall,
                    "ran": len(new), "counts": counts})
    by_id = {**done, **{r.id: r for r in new}}  # the store as it is now, without reading it
    mine = {s.id for s in specs}
    others = sum(1 for r in by_id.values() if r.experiment in names and r.id not in mine)
    return RunSummary(st.root, names, [by_id[s.id] for s in specs if s.id in by_id], len(new),
                      len(specs) - todo, wall, run.run_id, run.code, others)


def summary_json(s: RunSummary) -> dict[str, Any]:
    """The run as one JSON object: counts by status and each experiment's view's summary."""
    from tooluse.report.analysis import analyse

    a = analyse(s.records)
    by_status = {k: sum(r.status == k for r in s.records) for k in ("ok", "failed", "error",
                                                                      "timeout")}
    return {"store": str(s.store), "wall_seconds": s.wall_seconds, "trials": len(s.records),
            "ran_now": s.ran, "skipped_done": s.already, "other_trials_in_store": s.others,
            "failed_trials": len(s.records) - by_status["ok"], "by_status": by_status,
            "experiments": {v.experiment: v.summary(agg) for v, agg in a.parts},
            "run_id": s.run_id, "code": s.code}


def print_run(s: RunSummary, title: str, headline_only: bool) -> None:
    """For people: the trials by experiment and status, then the experiments' tables (only
    the headline ones when ``headline_only``: ``bench all``)."""
    from tooluse.report.analysis import analyse
    from tooluse.report.fmt import plural
    from tooluse.report.table import Table

    a = analyse(s.records)
    out.print(f"{title}: {plural(len(s.records), 'trial')} in {s.store} ({s.ran} run now, "
              f"{s.already} already there) in {s.wall_seconds:.1f} s", highlight=False)
    if s.others:
        out.print(f"(the store holds {plural(s.others, 'more trial')} of "
                  f"{', '.join(s.names) if len(s.names) < 4 else 'these experiments'} outside "
                  f"this selection, of other planners, engines, robots, sizes or seeds: "
                  f"`tooluse report {s.store}` shows every trial)", highlight=False,
                  markup=False)
    rows = [[name, *(str(sum(r.experiment == name and (k == "trials" or r.status == k)
                             for r in s.records))
                     for k in ("trials", "ok", "failed", "error", "timeout"))]
            for name in s.names]
    print_table(Table("run", "", ["experiment", "trials", "ok", "failed", "error", "timeout"],
                      rows), notes=False)
    for v, agg in a.parts:
        if v.headline or not headline_only:
            for t in v.console(agg):
                print_table(t, notes=not headline_only)


@bench_app.command("all")
@user_errors
def bench_all(
    experiment: Annotated[list[str] | None, typer.Option(
        "--experiment", help="experiment to run (repeat for several; default: all): grasps "
        "(Tables 6.1, 6.6, binding), layers (6.3), transit (§6.3), solve (Fig. 6.7), ik, "
        "birrt, follow, validate (dynamics: torque faults, torque model), slip (grasp models "
        "against friction contact); timing and binding select grasps")] = None,
    task: TasksOption = None,
    robot: Annotated[str | None, typer.Option(
        help="run every task on this robot instead of its own: a robot name (built-in: "
        "panda, xarm6) or a robot spec file")] = None,
    engine: Annotated[list[str] | None, typer.Option(
        "--engine", help="engine of the solve experiment (repeat; default: every registered "
        "engine)")] = None,
    seed: Annotated[int, typer.Option(min=0, help="master seed of every trial")] = 0,
    trials: Annotated[int | None, typer.Option(
        min=1, help="trials per task and variant, instead of each experiment's size")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="small sizes: a smoke test of every "
                                        "experiment")] = False,
    store: OutOption = None,
    resume: ResumeOption = False,
    workers: WorkersOption = 1,
    dask: DaskOption = None,
    time_limit: TimeLimitOption = None,
    wait: WaitOption = False,
    as_json: JsonOption = False,
) -> None:
    """Run the thesis's experiments (§6) into a results store: one JSON line per trial in
    STORE/trials.jsonl, appended as each trial ends. A new store unless --out names one;
    with --resume it runs only the trials the store lacks (a run killed at any moment
    resumes). Then `tooluse report STORE` makes the tables and figures.

    Example: tooluse bench all --quick --workers 2 --out /tmp/quick

    Example: tooluse bench all --workers 2 --out results --resume
    """
    from tooluse.bench.catalogue import resolve_names
    from tooluse.bench.experiment import Selection

    try:
        names = resolve_names(experiment)
    except ToolUseError as exc:
        raise ToolUseError(f"--experiment: {exc}") from None
    sel = Selection(tasks=tuple(task_files(task)), robot=_robot(task, robot),
                    engines=engines_of(engine), master_seed=seed, quick=quick, trials=trials,
                    time_limit_s=time_limit)
    st = open_store(store, "all", resume)
    s = run_selection(names, sel, st, workers=workers, dask=dask, title="bench all",
                      wait=wait)
    if as_json:
        print(json.dumps(summary_json(s)))
        return
    print_run(s, "bench all", headline_only=True)
    out.print(f"next: tooluse report {s.store}", highlight=False)


def _robot(tasks: list[Path] | None, robot: str | None) -> str | None:
    """``--robot``, checked now (a bad name fails before any trial)."""
    if robot is None:
        return None
    from tooluse.spec.findings import option_flags
    from tooluse.spec.resolve import robot_override

    with option_flags({"robot": "--robot"}):
        say_shadow(robot, robot_override(task_files(tasks)[0], robot), "robot")
    return robot


@bench_app.command("replay")
@user_errors
def bench_replay(
    trial_id: Annotated[str, typer.Argument(help="a trial id of the store, e.g. "
                                            "s0/grasps/hammer_pulling/-/0007")],
    store: Annotated[Path, typer.Option("--store", help="the results store")] = Path("results"),
    as_json: JsonOption = False,
) -> None:
    """Run one trial of the store again, alone, and compare its record with the stored one
    (times aside). Exit 0 when they agree, 1 when they differ.

    Example: tooluse bench replay s0/grasps/hammer_pulling/-/0007 --store results
    """
    from tooluse.bench.experiment import Context
    from tooluse.bench.runner import execute, new_run
    from tooluse.bench.store import Store

    if not (store / "trials.jsonl").is_file():
        raise ToolUseError(f"--store {store}: no results store here (no trials.jsonl)")
    stored = Store(store).find(trial_id)
    if stored is None:
        raise ToolUseError(f"{trial_id}: no such trial in {store / 'trials.jsonl'}")
    ctx = Context()
    try:
        again = execute(stored.spec(), new_run(), ctx)
    finally:
        ctx.close()
    diff = differences(stored.comparable(), again.comparable())
    same = not diff
    if as_json:
        print(json.dumps({"id": trial_id, "same": same,
                          "differs_in": [{"field": f, "stored": a, "now": b} for f, a, b in diff],
                          "record": json.loads(again.line()),
                          "stored": json.loads(stored.line())}))
    elif same:
        out.print(f"✓ {trial_id}: the same record as stored (times aside); status "
                  f"{again.status}", highlight=False)
    else:
        out.print(f"✗ {trial_id} differs from the stored record in: " + "; ".join(
            f"{path}: stored {a!r}, now {b!r}" for path, a, b in diff[:10]), highlight=False)
    raise typer.Exit(0 if same else 1)


def differences(a: Any, b: Any, path: str = "") -> list[tuple[str, Any, Any]]:
    """(dotted path, a's value, b's value) of every leaf where ``a`` and ``b`` differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in dict.fromkeys([*a, *b])
                for d in differences(a.get(k), b.get(k), f"{path}.{k}" if path else str(k))]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True))
                for d in differences(x, y, f"{path}[{i}]")]
    return [] if a == b else [(path, a, b)]


@app.command("report")
@user_errors
def report(
    store: Annotated[Path, typer.Argument(help="the results store (a directory)")]
    = Path("results"),
    out_dir: Annotated[Path | None, typer.Option(
        "--out", help="where the tables, figures and HTML go (default: STORE/report)")] = None,
    compare: Annotated[Path | None, typer.Option(
        help="another store: print the change of every figure, with intervals")] = None,
    ompl_db: Annotated[Path | None, typer.Option(
        "--ompl-db", help="also write the motion-planning trials as an OMPL benchmark "
        "database (opens in Planner Arena)")] = None,
    as_json: JsonOption = False,
) -> None:
    """Every table and figure of the experiments in a results store (Tables 6.1, 6.3, 6.6,
    §6.3, the binding sweep, Fig. 6.7, the benches, execution in dynamics, the grasp models)
    as Markdown, CSV and LaTeX, PNG figures and one self-contained HTML page, from the store
    alone (no planner runs).

    Example: tooluse report results ; tooluse report results --ompl-db results/ompl.db
    """
    from tooluse.report.build import build

    check_output_dir(out_dir if out_dir is not None else store / "report")
    if ompl_db is not None:
        check_output(ompl_db, "--ompl-db")
    summary, analysis = build(store, out_dir, compare)
    for note in summary["store_notes"]:  # what reading passed over, said whatever the output
        err.print(f"note: {note}", markup=False)
    if ompl_db is not None:
        from tooluse.bench.store import Store
        from tooluse.report.ompl import export_ompl_db

        try:
            summary["ompl_db"] = export_ompl_db(Store(store).records(), ompl_db)
        except ToolUseError as exc:
            raise ToolUseError(f"--ompl-db {exc}") from None
    if as_json:
        print(json.dumps(summary, default=str))
        return
    print_report(summary, analysis, compare is not None)


def print_report(summary: dict[str, Any], a: Any, compared: bool) -> None:
    """``tooluse report`` for people: the trials, the headline tables (Table 6.1's counts),
    what was written."""
    from tooluse.report.fmt import plural

    t = summary["trials"]
    out.print(f"{plural(t['n'], 'trial')} in {summary['store']}: {t['ok']} ok, "
              f"{t['failed']} failed, {t['error']} error, {t['timeout']} timeout",
              highlight=False)
    for v, agg in a.parts:
        if v.headline:
            for table in v.console(agg):
                print_table(table, notes=False)
    if compared:  # the change of every figure, with its interval
        out_path = Path(summary["out_dir"])
        for name in ["compare.md", *sorted(f for f in summary["files"]
                                           if f.startswith("compare_") and f.endswith(".md"))]:
            out.print((out_path / name).read_text(encoding="utf-8"), markup=False,
                      highlight=False, soft_wrap=True)
    n_tables, n_figures = len(summary["tables"]), len(summary["figures"])
    out.print(f"wrote {plural(len(summary['files']), 'file')} "
              f"({plural(n_tables, 'table')} as Markdown, CSV and LaTeX, "
              f"{plural(n_figures, 'figure')}, report.md, report.html) to "
              f"{summary['out_dir']} in {summary['seconds']:.1f} s", highlight=False)
    if summary.get("ompl_db"):
        out.print(f"wrote {summary['ompl_db']['path']}", highlight=False)
