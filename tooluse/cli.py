"""The ``tooluse`` command line: thin typer commands that parse, call one core function,
render with rich and map errors to exit codes (0 ok, 1 no result, 2 bad input)."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.table import Table

from tooluse import __version__
from tooluse.errors import ToolUseError

app = typer.Typer(
    name="tooluse",
    help="Benchmark and planner for robot tool use under force and motion constraints.\n\n"
    "Example: tooluse validate specs/",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="rich",
)
tools_app = typer.Typer(
    help="Printable tool models, holders and part rigs.\n\nExample: tooluse tools build",
    no_args_is_help=True,
)
app.add_typer(tools_app, name="tools")
bench_app = typer.Typer(
    help="Benchmarks with provenance (commit, machine, seed).\n\nExample: tooluse bench ik",
    no_args_is_help=True,
)
app.add_typer(bench_app, name="bench")

out = Console()
err = Console(stderr=True)

F = TypeVar("F", bound=Callable[..., Any])

JsonOption = Annotated[bool, typer.Option("--json", help="print one JSON object on stdout")]
TasksOption = Annotated[list[Path] | None, typer.Option(
    "--task", help="task file (repeat for several); default: the four built-in tasks")]
SeedOption = Annotated[int, typer.Option("--seed", help="master seed")]
BenchOutOption = Annotated[Path | None, typer.Option(
    "--out", help="also write the results (with provenance) to this JSON file")]


def user_errors(func: F) -> F:
    """Turn a :class:`ToolUseError` into its message on stderr and its exit code."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except ToolUseError as exc:
            err.print(f"[bold red]error:[/] {exc}", markup=True, highlight=False)
            raise typer.Exit(exc.exit_code) from None

    return wrapper  # type: ignore[return-value]


def _version(value: bool) -> None:
    if value:
        print(f"tooluse {__version__}")
        raise typer.Exit(0)


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="print the version")
    ] = False,
) -> None:
    """Benchmark and planner for robot tool use under force and motion constraints."""


@app.command()
@user_errors
def validate(
    paths: Annotated[list[Path], typer.Argument(help="spec files or directories (recursive)")],
    as_json: JsonOption = False,
) -> None:
    """Check spec files: one line per problem (file:line:column: field: message).

    Exit code 0 when every file is valid, 2 otherwise.

    Example: tooluse validate specs/ ; tooluse validate specs/hammer_pulling.yaml --json
    """
    from tooluse.spec.validate import validate_paths

    report = validate_paths(paths)
    if not report.files:
        raise ToolUseError(f"no .yaml files found in {', '.join(map(str, paths))}")
    if as_json:
        print(json.dumps({
            "ok": report.ok,
            "files": [str(f) for f in report.files],
            "problems": [
                {"file": str(p.file), "line": p.line, "column": p.column, "field": p.field,
                 "message": p.message} for p in report.problems
            ],
        }))
    else:
        for p in report.problems:
            err.print(str(p), markup=False, highlight=False, soft_wrap=True)
        bad = len({p.file for p in report.problems})
        if report.ok:
            n = len(report.files)
            out.print(f"[green]✓[/] {n} spec file{'s' if n > 1 else ''} valid")
        else:
            err.print(f"[red]✗[/] {len(report.problems)} problems in {bad} of "
                      f"{len(report.files)} files")
    if not report.ok:
        raise typer.Exit(2)


@app.command()
@user_errors
def schema(
    markdown: Annotated[bool, typer.Option("--markdown", help="the Markdown reference instead "
                                           "of the JSON Schema")] = False,
    output: Annotated[Path | None, typer.Option("--out", help="write to this file")] = None,
) -> None:
    """Print the JSON Schema of spec files (for editors) or the Markdown language reference.

    Example: tooluse schema --out tooluse.schema.json ; tooluse schema --markdown --out
    docs/spec-reference.md
    """
    from tooluse.spec.schema import json_schema, markdown_reference

    text = markdown_reference() if markdown else json.dumps(json_schema(), indent=2)
    if output is None:
        sys.stdout.write(text + "\n")
    else:
        _write_text(output, text + "\n")
        err.print(f"wrote {output}")


def _write_text(path: Path, text: str) -> None:
    """Write atomically: a partial file never replaces a good one."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    except OSError as exc:
        raise ToolUseError(f"cannot write {path}: {exc}") from exc


@tools_app.command("build")
@user_errors
def tools_build(
    output: Annotated[Path, typer.Option("--out", help="directory for the STL files")] = Path(
        "tools_stl"),
    check: Annotated[bool, typer.Option("--check", help="write nothing; exit 1 if the files "
                                        "in --out differ from a fresh build")] = False,
    as_json: JsonOption = False,
) -> None:
    """Generate the printable STL files (mm) of tools, holders and part rigs.

    Example: tooluse tools build --out tools_stl ; tooluse tools build --check
    """
    from tooluse.tools.build import build_all, build_meshes, compare_with
    from tooluse.tools.checks import check_printable

    meshes = build_meshes()
    problems = {name: check_printable(m) for name, m in meshes.items()}
    bad = {k: v for k, v in problems.items() if v}
    if bad:
        raise ToolUseError("generated meshes are not printable: " + "; ".join(
            f"{k}: {', '.join(v)}" for k, v in bad.items()))
    if check:
        stale = compare_with(output, meshes)
        if as_json:
            print(json.dumps({"out": str(output), "up_to_date": not stale, "differ": stale}))
        elif stale:
            err.print(f"[red]✗[/] differ from a fresh build: {', '.join(stale)}")
        else:
            out.print(f"[green]✓[/] {len(meshes)} STL files in {output} match a fresh build")
        raise typer.Exit(1 if stale else 0)
    try:
        written = build_all(output)
    except OSError as exc:
        raise ToolUseError(f"cannot write to {output}: {exc}") from exc
    if as_json:
        print(json.dumps({"out": str(output), "files": [str(p) for p in written], "parts": {
            name: {"volume_mm3": float(m.volume), "extents_mm": m.extents.tolist(),
                   "faces": len(m.faces)} for name, m in meshes.items()}}))
        return
    table = Table("part", "volume (cm³)", "extents (mm)", "faces", title=f"wrote {output}/")
    for name, m in meshes.items():
        table.add_row(name, f"{m.volume / 1000:.1f}",
                      " × ".join(f"{e:.0f}" for e in m.extents), str(len(m.faces)))
    out.print(table)


@app.command()
@user_errors
def plan(
    spec: Annotated[Path, typer.Argument(help="task spec file")],
    seed: Annotated[int, typer.Option(help="seed: the same seed gives the same plan")] = 0,
    engine: Annotated[str, typer.Option(help="engine: rejection, adaptive or an entry point's "
                                        "name, with options as name:option=value (e.g. "
                                        "adaptive:t_retries=4)")] = "adaptive",
    level: Annotated[str | None, typer.Option(help="wrench level (default: the task's)")] = None,
    time_budget: Annotated[float | None, typer.Option(help="seconds (default: the task's "
                                                      "planner.time_budget_s)")] = None,
    max_samples: Annotated[int | None, typer.Option(help="(G, T) samples (default: the "
                                                    "task's planner.max_samples)")] = None,
    output: Annotated[Path, typer.Option("--out", help="where to write the plan")] = Path(
        "plan.json"),
    as_json: JsonOption = False,
) -> None:
    """Plan a task: grasp G, tool pose T, and the paths xi_g, xi_m, xi_a, xi_p, checked against
    C0-C3, then re-checked independently; writes plan.json. Exit code 0 when solved, 1 when no
    plan was found within the budget, 2 for bad input.

    Example: tooluse plan specs/hammer_pulling.yaml --seed 3 --engine adaptive --out plan.json
    """
    from tooluse.engine.solve import solve_task

    outcome = solve_task(spec, seed=seed, engine=engine, level=level,
                         time_budget_s=time_budget, max_samples=max_samples)
    _write_text(output, json.dumps(outcome.record) + "\n")
    summary = {**outcome.summary, "plan_file": str(output)}
    if as_json:
        print(json.dumps(summary))
    else:
        _print_plan(summary)
    if outcome.plan.status != "solved":
        raise typer.Exit(1)


def _print_plan(s: dict[str, Any]) -> None:
    if s["status"] != "solved":
        err.print(f"[red]✗ no plan[/] ({s['engine']}, {s['wall_seconds']:.2f} s): "
                  f"{s['reason']}", highlight=False)
        return
    g, t = s["grasp"], s["tool_start"]
    out.print(f"[green]✓ solved[/] by {s['engine']} in {s['wall_seconds']:.2f} s (re-check "
              f"{s['recheck_seconds']:.2f} s: every listed constraint holds); plan in "
              f"{s['plan_file']}", highlight=False)
    margin = s["stability_margin"]
    out.print(f"{g['variable']}: grasp {g['family']} at "
              f"{g['offset_along_handle_m'] * 1000:+.1f} mm along the handle"
              + (f"; stability margin {margin:.3f} (1 - worst limit-surface value)"
                 if margin is not None else ""), highlight=False)
    out.print(f"{t['variable']}: tool start xyz " + " ".join(f"{x:.3f}" for x in t["xyz"])
              + " m, rpy " + " ".join(f"{x:.2f}" for x in t["rpy"])
              + f" rad (tool pose {t['candidate'] + 1} of the grasp)", highlight=False)
    table = Table("path", "kind", "waypoints", "length (rad)", "segments")
    for name, p in s["paths"].items():
        table.add_row(name, p["kind"], str(p["waypoints"]), f"{p['length_rad']:.2f}",
                      ", ".join(p["segments"]))
    out.print(table)
    out.print(f"{s['action']} Fréchet error {s['frechet_m'] * 1000:.2f} mm (hand frame); peak "
              "torque / limit per joint: " + " ".join(f"{r:.2f}" for r in s["peak_torque_ratio"]),
              highlight=False)
    out.print("counts: " + ", ".join(f"{k} {v}" for k, v in s["counts"].items()),
              highlight=False)


def _run_bench(name: str, title: str, total: int, seed: int, output: Path | None,
               run: Callable[[Callable[[str], None]], dict[str, Any]],
               **header: Any) -> dict[str, Any]:
    """Run a benchmark under a progress bar (stderr) and add its provenance; write ``output``.

    ``run(advance)`` does the work and calls ``advance(description)`` once per unit of
    ``total``."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from tooluse.provenance import provenance

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  console=err, transient=True) as bar:
        tid = bar.add_task(title, total=total)
        report = run(lambda d: bar.update(tid, advance=1, description=d))
    report = {"benchmark": name, **header, **report, "provenance": provenance(seed)}
    if output is not None:
        _write_text(output, json.dumps(report, indent=2) + "\n")
    return report


def _show(report: dict[str, Any], as_json: bool, output: Path | None,
          *renderables: Any) -> None:
    """A bench command's output: the report as one JSON object, or the renderables (tables,
    lines) for people and where the report was written."""
    if as_json:
        print(json.dumps(report))
        return
    for r in renderables:
        out.print(r)
    if output is not None:
        out.print(f"wrote {output}")


DEFAULT_TASK = Path("specs/hammer_pulling.yaml")


@bench_app.command("ik")
@user_errors
def bench_ik(
    task: Annotated[Path, typer.Option(help="task whose robot is benchmarked")] = DEFAULT_TASK,
    targets: Annotated[int, typer.Option(min=1, help="random reachable targets")] = 1000,
    seed: Annotated[int, typer.Option(help="seed of the targets and the solvers")] = 0,
    solvers: Annotated[str, typer.Option(help="comma-separated solver names; the first is "
                                         "compared with the last")] = "fast,pybullet",
    solutions: Annotated[int, typer.Option(min=1, help="solutions asked for when counting "
                                           "distinct solutions")] = 8,
    output: BenchOutOption = None,
    as_json: JsonOption = False,
) -> None:
    """Time IK solvers on the same random reachable targets: success, time per solved target,
    distinct solutions, and the speed ratio of the first solver over the last.

    Example: tooluse bench ik --targets 1000 --solvers fast,pybullet --out results/bench_ik.json
    """
    from tooluse.bench.ik import run_ik_bench
    from tooluse.spec import load_task
    from tooluse.world import World

    names = [s.strip() for s in solvers.split(",") if s.strip()]
    if not names:
        raise ToolUseError("--solvers: expected at least one solver name")
    with World(load_task(task)) as world:
        report = _run_bench("ik", "IK", targets * len(names), seed, output, lambda advance:
                            run_ik_bench(world, names, targets, seed, max_solutions=solutions,
                                         progress=lambda n, done: advance(f"IK {n}")),
                            task=str(task))
    table = Table("solver", "success", "median / solved", "p95 / solved", "total / solved",
                  "distinct", title=f"IK on {targets} reachable targets (seed {seed})")
    for s in report["solvers"]:
        table.add_row(s["name"], f"{s['success_rate']:.1%}",
                      f"{s['median_seconds_per_solved'] * 1e3:.3f} ms",
                      f"{s['p95_seconds_per_solved'] * 1e3:.3f} ms",
                      f"{s['seconds_per_solved'] * 1e3:.3f} ms",
                      f"{s['mean_distinct_solutions']:.1f}")
    lines = []
    if "ratio" in report:
        r = report["ratio"]
        lines.append(f"{r['fast']} is {r['seconds_per_solved']:.0f}x faster per solved target "
                     f"than {r['baseline']} (median: {r['median_seconds_per_solved']:.0f}x)")
    _show(report, as_json, output, table, *lines)


BUILTIN_TASKS = [Path(f"specs/{t}.yaml") for t in
                 ("hammer_pulling", "screw_driving", "wrench_turning", "knife_cutting")]


@bench_app.command("birrt")
@user_errors
def bench_birrt(
    task: TasksOption = None,
    runs: Annotated[int, typer.Option(min=1, help="runs per problem and planner")] = 10,
    seed: Annotated[int, typer.Option(help="master seed of problems and runs")] = 0,
    planners: Annotated[str | None, typer.Option(help="comma-separated: tooluse, "
                                                 "pybullet-planning (default: those "
                                                 "installed)")] = None,
    output: BenchOutOption = None,
    as_json: JsonOption = False,
) -> None:
    """BiRRT on each task's transit (start to grasp), transfer (grasp to tool start pose, tool
    held) and return problems: success rate, median planning time, path length before and after
    shortcutting; pybullet-planning's BiRRT on the same problems when it is installed.

    Example: tooluse bench birrt --runs 20 --out results/bench_birrt.json
    """
    from tooluse.bench.birrt import available_planners, run_birrt_bench

    tasks = task or BUILTIN_TASKS
    names = [p.strip() for p in planners.split(",")] if planners else available_planners()
    report = _run_bench("birrt", "BiRRT", len(tasks) * 3 * len(names) * runs, seed, output,
                        lambda advance: run_birrt_bench(tasks, runs, seed, names, advance),
                        tasks=[str(t) for t in tasks])
    table = Table("problem", "planner", "ok", "median", "p95", "shortcut", "length (rad)",
                  title=f"BiRRT planning time, {runs} runs per problem")
    for r in report["problems"]:
        after = r["median_length_after"]
        table.add_row(r["name"].replace("_", " ", 1).split()[0][:6] + "/" +
                      r["name"].split("/")[-1], r["planner"].replace("pybullet-planning",
                                                                    "pp"),
                      f"{r['success_rate']:.0%}",
                      f"{r['median_seconds']:.3f} s", f"{r['p95_seconds']:.3f} s",
                      f"{r['median_shortcut_seconds']:.3f} s",
                      f"{r['median_length_before']:.2f} → "
                      + (f"{after:.2f}" if after == after else "-"))
    _show(report, as_json, output, table,
          *(f"{name}: pybullet-planning / tooluse median planning time = {ratio:.2f}"
            for name, ratio in report["ratio_pybullet_planning_over_tooluse"].items()))


@bench_app.command("follow")
@user_errors
def bench_follow(
    task: TasksOption = None,
    runs: Annotated[int, typer.Option(min=1, help="runs per task")] = 10,
    seed: SeedOption = 0,
    output: BenchOutOption = None,
    as_json: JsonOption = False,
) -> None:
    """Force-aware layered-graph path following of each task's tool path (one feasible grasp
    and tool pose per task, the default wrench level): success, median time, Fréchet error,
    IK solutions kept per layer after the torque and collision filters.

    Example: tooluse bench follow --runs 20 --out results/bench_follow.json
    """
    from tooluse.bench.follow import run_follow_bench

    tasks = task or BUILTIN_TASKS
    report = _run_bench("follow", "path following", len(tasks) * runs, seed, output,
                        lambda advance: run_follow_bench(tasks, runs, seed, advance),
                        tasks=[str(t) for t in tasks])
    table = Table("task", "ok", "median time", "median Fréchet", "max Fréchet", "kept/layer",
                  title=f"Path following, {runs} runs per task")
    for r in report["problems"]:
        table.add_row(r["name"], f"{r['success_rate']:.0%}", f"{r['median_seconds']:.3f} s",
                      f"{r['median_frechet_m'] * 1000:.2f} mm",
                      f"{r['max_frechet_m'] * 1000:.2f} mm",
                      f"{min(r['mean_kept_per_layer']):.1f}-{max(r['mean_kept_per_layer']):.1f}")
    _show(report, as_json, output, table)


@bench_app.command("solve")
@user_errors
def bench_solve(
    task: TasksOption = None,
    engines: Annotated[str, typer.Option(help="comma-separated engines, each a name or "
                                         "name:option=value (e.g. adaptive:t_retries=4)")] =
    "rejection,adaptive",
    trials: Annotated[int, typer.Option(min=1, help="plans per task and engine")] = 25,
    seed: SeedOption = 0,
    output: BenchOutOption = None,
    as_json: JsonOption = False,
) -> None:
    """Thesis Fig. 6.7: time to a complete plan per task and engine, split into (G, T)
    rejection sampling, the action, and the collision-free paths, with mean counts per
    category; a plan counts as solved only when it passes the re-check (timed apart).

    Example: tooluse bench solve --trials 25 --out results/bench_solve.json
    """
    from tooluse.bench.solve import run_solve_bench

    tasks = task or BUILTIN_TASKS
    names = [e.strip() for e in engines.split(",") if e.strip()]
    report = _run_bench("solve", "plans", len(tasks) * len(names) * trials, seed, output,
                        lambda advance: run_solve_bench(tasks, names, trials, seed, advance))
    table = Table("task", "engine", "solved", "median", "sampling", "action", "paths",
                  "re-check", title=f"Time to a plan, {trials} trials (mean s; mean count)")
    for r in report["tasks"]:
        cells = [f"{r['mean_seconds'][c]:.2f} ({r['mean_counts'][c]:.1f})"
                 for c in ("sampling", "action", "paths")]
        table.add_row(r["task"], r["engine"], f"{r['solved']}/{r['trials']}",
                      f"{r['median_wall_seconds']:.2f} s", *cells,
                      f"{r['median_recheck_seconds']:.2f} s")
    _show(report, as_json, output, table)


if __name__ == "__main__":  # pragma: no cover
    app()
