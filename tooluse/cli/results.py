"""``tooluse bench all``, ``tooluse bench replay`` and ``tooluse report``: the thesis's
experiments into a results store, one trial replayed, the tables and figures from the store."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from tooluse.cli.common import (
    JsonOption,
    TasksOption,
    app,
    bench_app,
    err,
    out,
    task_files,
    user_errors,
)
from tooluse.errors import ToolUseError

StoreOption = Annotated[Path, typer.Option("--out", help="the results store (a directory)")]


def _engines(given: list[str] | None) -> tuple[str, ...]:
    from tooluse.engine.engines import engines, make_engine

    if not given:
        return tuple(engines())
    for e in given:
        make_engine(e)  # refuses an unknown engine or option with the valid ones
    return tuple(given)


@bench_app.command("all")
@user_errors
def bench_all(
    experiment: Annotated[list[str] | None, typer.Option(
        "--experiment", help="experiment to run (repeat for several; default: all): grasps "
        "(Tables 6.1, 6.6, binding), layers (6.3), transit (§6.3), solve (Fig. 6.7), ik, "
        "birrt, follow, validate (dynamics: torque faults, torque model), slip (grasp models "
        "against friction contact); timing and binding select grasps")] = None,
    task: TasksOption = None,
    engine: Annotated[list[str] | None, typer.Option(
        "--engine", help="engine of the solve experiment (repeat; default: every registered "
        "engine)")] = None,
    seed: Annotated[int, typer.Option(min=0, help="master seed of every trial")] = 0,
    trials: Annotated[int | None, typer.Option(
        min=1, help="trials per task and variant, instead of each experiment's size")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="small sizes: a smoke test of every "
                                        "experiment")] = False,
    store: StoreOption = Path("results"),
    workers: Annotated[int, typer.Option(min=1, help="parallel worker processes")] = 1,
    dask: Annotated[str | None, typer.Option(
        help="address of a Dask distributed scheduler (tcp://host:8786) to run the trials "
        "on")] = None,
    time_limit: Annotated[float | None, typer.Option(
        "--time-limit", min=0.001, help="per-trial limit in s (default: each experiment's)")]
    = None,
    as_json: JsonOption = False,
) -> None:
    """Run the thesis's experiments (§6) into a results store: one JSON line per trial in
    STORE/trials.jsonl, appended as each trial ends. Started again, it runs only the trials the
    store lacks (a run killed at any moment resumes). Then `tooluse report` makes the tables.

    Example: tooluse bench all --workers 2 ; tooluse bench all --quick --out /tmp/store
    """
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from tooluse.bench.experiment import Selection
    from tooluse.bench.registry import expand, resolve_names
    from tooluse.bench.runner import new_run, run_trials
    from tooluse.bench.store import Store
    from tooluse.report.aggregate import table_6_1

    names = resolve_names(experiment)
    tasks = tuple(task_files(task))
    for t in tasks:
        if not t.is_file():
            raise ToolUseError(f"--task {t}: no such file")
    sel = Selection(tasks=tasks, engines=_engines(engine), master_seed=seed, quick=quick,
                    trials=trials, time_limit_s=time_limit)
    specs = expand(names, sel)
    st = Store(store)
    done = st.done_ids()
    todo = sum(s.id not in done for s in specs)
    run = new_run()
    st.add_run({"run_id": run.run_id, "event": "start", "argv": sys.argv[1:],
                "experiments": names, "tasks": [str(t) for t in tasks],
                "engines": list(sel.engines), "seed": seed, "quick": quick, "trials": trials,
                "workers": workers, "dask": dask, "selected": len(specs), "to_run": todo,
                "code": run.code, "machine": run.machine,
                "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
    t0 = time.perf_counter()
    counts = {"ok": 0, "failed": 0, "error": 0, "timeout": 0}
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("ok {task.fields[ok]} failed {task.fields[bad]}"),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=err,
                  transient=True) as bar:
        tid = bar.add_task("trials", total=todo, ok=0, bad=0)

        def advance(rec: Any) -> None:
            counts[rec.status] += 1
            bar.update(tid, advance=1, description=f"{rec.experiment} {rec.task}",
                       ok=counts["ok"], bad=sum(counts.values()) - counts["ok"])

        new = run_trials(specs, st, run, workers=workers, dask=dask, on_record=advance,
                         done=done)
    wall = time.perf_counter() - t0
    selected = {s.id for s in specs}
    records = [r for r in st.records() if r.id in selected]
    st.add_run({"run_id": run.run_id, "event": "end", "wall_seconds": wall,
                "ran": len(new), "counts": counts})
    failed = sum(r.status != "ok" for r in records)
    report = {"store": str(store), "wall_seconds": wall, "trials": len(records),
              "ran_now": len(new), "skipped_done": len(specs) - todo,
              "failed_trials": failed,
              "by_status": {s: sum(r.status == s for r in records)
                            for s in ("ok", "failed", "error", "timeout")},
              "experiments": names, "seed": seed, "workers": workers,
              "table_6_1": {c.task: {"n": c.measured, **c.counts, "expected": c.expected,
                                     "missing": c.missing, "not_ok": c.n - c.ok}
                            for c in table_6_1(records)}, "run_id": run.run_id,
              "code": run.code}
    if as_json:
        print(json.dumps(report))
        return
    table = Table("experiment", "trials", "ok", "failed", "error", "timeout",
                  title=f"bench all: {len(records)} trials in {store} ({len(new)} run now, "
                  f"{len(specs) - todo} already there) in {wall:.1f} s")
    for name in names:
        mine = [r for r in records if r.experiment == name]
        table.add_row(name, str(len(mine)),
                      *(str(sum(r.status == s for r in mine))
                        for s in ("ok", "failed", "error", "timeout")))
    out.print(table)
    t61 = report["table_6_1"]
    if t61:
        t = Table("task", "N", "C0", "C1", "C2", "C3", "Kin", "Force", "All",
                  title="Table 6.1: grasps satisfying each constraint")
        for name, c in t61.items():
            t.add_row(name, str(c["n"]), *(str(c[k]) for k in
                                           ("C0", "C1", "C2", "C3", "Kin", "Force", "All")))
        out.print(t)
    out.print(f"next: tooluse report {store}")


@bench_app.command("replay")
@user_errors
def bench_replay(
    trial_id: Annotated[str, typer.Argument(help="a trial id of the store, e.g. "
                                            "s0/grasps/hammer_pulling/-/0007")],
    store: StoreOption = Path("results"),
    as_json: JsonOption = False,
) -> None:
    """Run one trial of the store again, alone, and compare its record with the stored one
    (times aside). Exit 0 when they agree, 1 when they differ.

    Example: tooluse bench replay s0/grasps/hammer_pulling/-/0007
    """
    from tooluse.bench.experiment import Context
    from tooluse.bench.runner import execute, new_run
    from tooluse.bench.store import Store

    stored = Store(store).find(trial_id)
    if stored is None:
        raise ToolUseError(f"{trial_id}: no such trial in {store / 'trials.jsonl'}")
    ctx = Context()
    try:
        again = execute(stored.spec(), new_run(), ctx)
    finally:
        ctx.close()
    a, b = stored.comparable(), again.comparable()
    diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    same = not diff
    if as_json:
        print(json.dumps({"id": trial_id, "same": same, "differs_in": diff,
                          "record": json.loads(again.line()),
                          "stored": json.loads(stored.line())}))
    else:
        out.print_json(again.line())
        out.print("✓ the same record as stored (times aside)" if same else
                  f"✗ differs from the stored record in: {', '.join(diff)}")
    raise typer.Exit(0 if same else 1)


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
    """The thesis's tables (6.1, 6.3, 6.6, §6.3, the binding sweep, Fig. 6.7's data) as
    Markdown, CSV and LaTeX, the figures as PNG and one self-contained HTML page, from the
    results store alone (no planner runs).

    Example: tooluse report results ; tooluse report results --ompl-db results/ompl.db
    """
    from tooluse.report.build import build_report

    summary = build_report(store, out_dir, compare)
    if ompl_db is not None:
        from tooluse.bench.store import Store
        from tooluse.report.ompl import export_ompl_db

        summary["ompl_db"] = export_ompl_db(Store(store).records(), ompl_db)
    if as_json:
        print(json.dumps(summary, default=str))
        return
    from tooluse.report.thesis import TABLE_6_1, TABLE_6_1_CONSTRAINTS

    t = summary["trials"]
    out.print(f"{t['n']} trials in {store}: {t['ok']} ok, {t['failed']} failed, "
              f"{t['error']} error, {t['timeout']} timeout", highlight=False)
    if summary["table_6_1"]:
        table = Table("task", "grasps", *TABLE_6_1_CONSTRAINTS,
                      title=f"Table 6.1: grasps satisfying each constraint, ours / thesis "
                      f"(of {TABLE_6_1.n})")
        for task, c in summary["table_6_1"].items():
            theirs = TABLE_6_1.counts.get(task, {})
            table.add_row(task, str(c["measured"]),
                          *(f"{c[k]} / {theirs.get(k, '-')}" for k in TABLE_6_1_CONSTRAINTS))
        out.print(table)
    if compare is not None:  # the change of every figure, with its interval
        out_path = Path(summary["out_dir"])
        for name in ["compare.md", *sorted(f for f in summary["files"]
                                           if f.startswith("compare_") and f.endswith(".md"))]:
            out.print((out_path / name).read_text(encoding="utf-8"), markup=False,
                      highlight=False, soft_wrap=True)
    out.print(f"wrote {len(summary['files'])} files (Markdown, CSV and LaTeX tables, "
              f"{len(summary['figures'])} figures, report.html) to {summary['out_dir']} in "
              f"{summary['seconds']:.1f} s", highlight=False)
    if ompl_db is not None:
        out.print(f"wrote {ompl_db}")
