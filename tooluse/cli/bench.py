"""``tooluse bench birrt|solve|ik|follow``: one experiment each, run into a results store by
the runner of ``bench all`` (same trial ids, seeds and records for the same seed and sizes) and
printed as that experiment's tables from the store; ``tooluse bench work``: the cost of the
operations the work meter counts (a calibration, written as one JSON file)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from tooluse.cli.common import (
    DEFAULT_TASK,
    BenchOutOption,
    JsonOption,
    SeedOption,
    TasksOption,
    bench_app,
    named_task,
    run_bench,
    show,
    task_files,
    user_errors,
)
from tooluse.cli.results import (
    OutOption,
    ResumeOption,
    WaitOption,
    WorkersOption,
    _robot,
    engines_of,
    open_store,
    print_run,
    run_selection,
    summary_json,
)
from tooluse.errors import ToolUseError


def _names(text: str | None, option: str) -> tuple[str, ...] | None:
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise ToolUseError(f"{option}: expected at least one name")
    return names


def _single(name: str, sel: object, store: Path | None, resume: bool, workers: int,
            as_json: bool, wait: bool = False) -> None:
    """Run experiment ``name`` for ``sel`` into its store and print its tables."""
    st = open_store(store, name, resume)
    s = run_selection([name], sel, st, workers=workers, title=f"bench {name}", wait=wait)
    if as_json:
        print(json.dumps(summary_json(s)))
        return
    print_run(s, f"bench {name}", headline_only=False)


@bench_app.command("ik")
@user_errors
def bench_ik(
    task: Annotated[Path, typer.Option(help="task whose robot is benchmarked")] = DEFAULT_TASK,
    targets: Annotated[int, typer.Option(min=1, help="random reachable targets, in trials of "
                                         "100 (rounded up)")] = 1000,
    seed: SeedOption = 0,
    solvers: Annotated[str, typer.Option(help="comma-separated solver names")] =
    "fast,dls,pybullet",
    store: OutOption = None,
    resume: ResumeOption = False,
    wait: WaitOption = False,
    workers: WorkersOption = 1,
    as_json: JsonOption = False,
) -> None:
    """Time IK solvers on the same random reachable targets: targets solved (checked by FK),
    time per solved target, distinct solutions; the `ik` experiment of bench all.

    Example: tooluse bench ik --targets 1000 --solvers fast,dls,pybullet
    """
    from tooluse.bench.experiment import Selection
    from tooluse.bench.ik import CHUNK
    from tooluse.world.ik import IK_SOLVERS

    names = _names(solvers, "--solvers") or ()
    for n in names:
        if n not in IK_SOLVERS:
            raise ToolUseError(f"--solvers: unknown IK solver {n!r}; valid: "
                               f"{', '.join(sorted(IK_SOLVERS))}")
    sel = Selection(tasks=(named_task(task),), solvers=names, master_seed=seed,
                    trials=math.ceil(targets / CHUNK))
    _single("ik", sel, store, resume, workers, as_json, wait)


@bench_app.command("birrt")
@user_errors
def bench_birrt(
    task: TasksOption = None,
    runs: Annotated[int, typer.Option(min=1, help="runs per problem and planner")] = 10,
    seed: SeedOption = 0,
    planners: Annotated[str | None, typer.Option(help="comma-separated: tooluse, "
                                                 "pybullet-planning (default: those "
                                                 "installed)")] = None,
    store: OutOption = None,
    resume: ResumeOption = False,
    wait: WaitOption = False,
    workers: WorkersOption = 1,
    as_json: JsonOption = False,
) -> None:
    """BiRRT on each task's transit (start to grasp), transfer (grasp to tool start pose, tool
    held) and return problems: paths found, planning time, length, tree nodes;
    pybullet-planning's BiRRT on the same problems when it is installed. The `birrt`
    experiment of bench all.

    Example: tooluse bench birrt --runs 10 --planners tooluse
    """
    from tooluse.bench.birrt import PLANNERS
    from tooluse.bench.experiment import Selection

    names = _names(planners, "--planners")
    for n in names or ():
        if n not in PLANNERS:
            raise ToolUseError(f"--planners: unknown planner {n!r}; valid: "
                               f"{', '.join(PLANNERS)}")
    sel = Selection(tasks=tuple(task_files(task)), planners=names, master_seed=seed,
                    trials=runs)
    _single("birrt", sel, store, resume, workers, as_json, wait)


@bench_app.command("follow")
@user_errors
def bench_follow(
    task: TasksOption = None,
    runs: Annotated[int, typer.Option(min=1, help="runs per task")] = 20,
    seed: SeedOption = 0,
    store: OutOption = None,
    resume: ResumeOption = False,
    wait: WaitOption = False,
    workers: WorkersOption = 1,
    as_json: JsonOption = False,
) -> None:
    """Force-aware layered-graph path following of each task's tool path (one feasible grasp
    and tool pose per task, the default wrench level): actions found, time, Fréchet distance,
    IK solutions kept per layer after the filters. The `follow` experiment of bench all.

    Example: tooluse bench follow --runs 20
    """
    from tooluse.bench.experiment import Selection

    sel = Selection(tasks=tuple(task_files(task)), master_seed=seed, trials=runs)
    _single("follow", sel, store, resume, workers, as_json, wait)


@bench_app.command("solve")
@user_errors
def bench_solve(
    task: TasksOption = None,
    engines: Annotated[str | None, typer.Option(
        help="comma-separated engines, each a name or name:option=value (e.g. "
        "adaptive:retries=2); default: every registered engine")] = None,
    trials: Annotated[int, typer.Option(min=1, help="plans per task and engine")] = 25,
    seed: SeedOption = 0,
    robot: Annotated[str | None, typer.Option(
        help="run every task on this robot instead of its own: a robot name (built-in: "
        "panda, xarm6) or a robot spec file")] = None,
    store: OutOption = None,
    resume: ResumeOption = False,
    wait: WaitOption = False,
    workers: WorkersOption = 1,
    as_json: JsonOption = False,
) -> None:
    """Thesis Fig. 6.7: time to a complete plan per task and engine, split into (G, T)
    rejection sampling, the action and the collision-free paths, with mean counts per stage;
    a plan counts as solved only when it passes the re-check (timed apart). The `solve`
    experiment of bench all.

    Example: tooluse bench solve --trials 25

    Example: tooluse bench solve --robot xarm6 --engines adaptive --trials 5
    """
    from tooluse.bench.experiment import Selection

    named = _names(engines, "--engines")
    sel = Selection(tasks=tuple(task_files(task)), robot=_robot(task, robot),
                    engines=engines_of(list(named) if named else None), master_seed=seed,
                    trials=trials)
    _single("solve", sel, store, resume, workers, as_json, wait)


@bench_app.command("work")
@user_errors
def bench_work(
    task: Annotated[Path, typer.Option(help="task whose world is measured")] = DEFAULT_TASK,
    configurations: Annotated[int, typer.Option(min=128, help="configurations timed per "
                                                "operation (batched ones in calls of 64)")]
    = 2000,
    seed: SeedOption = 0,
    output: BenchOutOption = None,
    as_json: JsonOption = False,
) -> None:
    """The median cost of each operation the adaptive engine's work meter counts (collision
    and clearance queries, IK solve, FK and torque calls and their further configurations),
    next to its weight.

    Example: tooluse bench work --out results/bench_work.json
    """
    from tooluse.bench.work import run_work_bench

    task = named_task(task)
    report = run_bench("work", "operations", 7, seed, output, lambda advance:
                       run_work_bench(task, configurations, seed, advance), task=str(task))
    table = Table("operation", "median (ms)", "weight (ms)", "weight / median",
                  title=f"Work meter: {configurations} configurations of {report['task']}")
    for r in report["operations"]:
        ratio = r["weight_over_measured"]
        table.add_row(r["operation"], f"{r['median_ms']:.4f}", f"{r['weight_ms']:.4f}",
                      "-" if ratio is None else f"{ratio:.2f}")
    f = report["force_problem"]
    if f["batched_median_ms_per_case"] is not None:
        table.add_row(f"force problem ({f['load_model']}, {f['grasp_model']}): one case",
                      f"{f['single_median_ms']:.4f}", "-", "-")
        table.add_row(f"force problem: per case of {f['batch']} (target {f['target_ms']:g})",
                      f"{f['batched_median_ms_per_case']:.4f}", "-", "-")
    show(report, as_json, output, table)
