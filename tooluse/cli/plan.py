"""``tooluse plan``: solve a task, write plan.json, show the plan."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from tooluse.cli.common import (
    JsonOption,
    app,
    check_output,
    err,
    named_task,
    out,
    positive_finite,
    say_shadow,
    user_errors,
    write_text,
)


@app.command()
@user_errors
def plan(
    spec: Annotated[Path, typer.Argument(help="task spec file, or the name of a built-in task "
                                         "(hammer_pulling, screw_driving, wrench_turning, "
                                         "knife_cutting)")],
    seed: Annotated[int, typer.Option(min=0, help="seed: the same seed gives the same "
                                      "plan")] = 0,
    engine: Annotated[str, typer.Option(help="engine: rejection, adaptive or an entry point's "
                                        "name, with options as name:option=value (e.g. "
                                        "adaptive:retries=2)")] = "adaptive",
    level: Annotated[str | None, typer.Option(help="wrench level (default: the task's)")] = None,
    time_budget: Annotated[float | None, typer.Option(
        callback=positive_finite("--time-budget"),
        help="seconds (default: the task's planner.time_budget_s)")] = None,
    max_samples: Annotated[int | None, typer.Option(min=1, help="(G, T) samples (default: "
                                                    "the task's planner.max_samples)")] = None,
    output: Annotated[Path, typer.Option("--out", help="where to write the plan")] = Path(
        "plan.json"),
    without: Annotated[list[str] | None, typer.Option(
        "--without", help="plan without this constraint of the skeleton (repeat; an "
        "ablation, recorded in the plan), e.g. --without C0 --without stable")] = None,
    robot: Annotated[str | None, typer.Option(
        help="plan the task for this robot instead of its own: a robot name (built-in: panda, "
        "xarm6) or a robot spec file; recorded in the plan")] = None,
    loads: Annotated[str | None, typer.Option(
        help="statics (default): the part reacts what the task's wrench.reaction allows and "
        "the hand holds the rest; thesis: reaction none, the hand holds the whole wrench")
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Plan a task: every variable of its plan skeleton (the grasp, the tool pose, the action
    and the paths), each guarded by the constraints the skeleton lists for it; then the
    re-check evaluates those constraints again on the plan. Writes plan.json. Exit code 0
    when solved (and re-checked), 1 when no plan was found within the budget or the re-check
    refused it, 2 for bad input.

    Example: tooluse plan specs/hammer_pulling.yaml --seed 3 --engine adaptive --out plan.json

    Example: tooluse plan wrench_turning --robot xarm6
    """
    from tooluse.engine.solve import solve_task
    from tooluse.spec.findings import option_flags

    check_output(output)
    task = named_task(spec)
    if robot is not None:
        from tooluse.spec.resolve import robot_override

        with option_flags({"robot": "--robot"}):
            say_shadow(robot, robot_override(task, robot), "robot")
    with option_flags({"robot": "--robot", "without": "--without", "loads": "--loads"}):
        outcome = solve_task(task, seed=seed, engine=engine, level=level,
                             time_budget_s=time_budget, max_samples=max_samples,
                             without=tuple(without or ()), robot=robot, loads=loads)
    write_text(output, json.dumps(outcome.record) + "\n")
    summary = {**outcome.summary, "plan_file": str(output)}
    if as_json:
        print(json.dumps(summary))
    else:
        _print_plan(summary)
    if outcome.plan.status != "solved":
        raise typer.Exit(1)


def _print_plan(s: dict[str, Any]) -> None:
    if s["status"] != "solved":
        err.print(f"[red]✗ no plan[/] ({s['engine']}, wrench level {s['wrench_level']}, "
                  f"{s['wall_seconds']:.2f} s): "
                  f"{s['reason']}", highlight=False)
        return
    g, t = s["grasp"], s["tool_start"]
    out.print(f"[green]✓ solved[/] by {s['engine']} for wrench level {s['wrench_level']} in "
              f"{s['wall_seconds']:.2f} s (re-check "
              f"{s['recheck_seconds']:.2f} s: every listed constraint holds); plan in "
              f"{s['plan_file']}", highlight=False)
    if s.get("constraints_removed"):
        out.print("[yellow]without[/] " + ", ".join(s["constraints_removed"])
                  + " (taken out of the skeleton: an ablation)", highlight=False)
    scale = s.get("critical_scale")
    out.print(f"{g['variable']}: grasp {g['family']} at "
              f"{g['offset_along_handle_m'] * 1000:+.1f} mm along the handle"
              + (f"; it holds up to {scale:.3g} x the level's work wrench (loads by "
                 f"{s['load_model']})" if scale is not None else ""), highlight=False)
    out.print(f"{t['variable']}: tool start xyz " + " ".join(f"{x:.3f}" for x in t["xyz"])
              + " m, rpy " + " ".join(f"{x:.2f}" for x in t["rpy"])
              + f" rad (tool pose {t['candidate'] + 1} of the grasp)", highlight=False)
    table = Table("path", "kind", "waypoints", "length (rad)", "segments")
    for name, p in s["paths"].items():
        table.add_row(name, p["kind"], str(p["waypoints"]), f"{p['length_rad']:.2f}",
                      ", ".join(p["segments"]))
    out.print(table)
    out.print(f"{s['action']} Fréchet error {s['frechet_m_at_action_frame'] * 1000:.2f} mm (action "
              "frame); peak "
              "torque / limit per joint: " + " ".join(f"{r:.2f}" for r in s["peak_torque_ratio"]),
              highlight=False)
    out.print("counts: " + ", ".join(f"{k} {v}" for k, v in s["counts"].items()),
              highlight=False)


