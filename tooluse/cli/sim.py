"""``tooluse simulate``: execute a plan in PyBullet's or MuJoCo's dynamics; ``tooluse render``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from tooluse.cli.common import (
    JsonOption,
    Progress,
    app,
    check_output,
    check_output_dir,
    out,
    user_errors,
    write_text,
)
from tooluse.model.timing import SPEED_RAD_S
from tooluse.spec.findings import option_flags

FLAGS = {"contact": "--contact", "wrench_scale": "--wrench-scale", "speed_rad_s": "--speed",
         "gui": "--gui", "engine": "--engine"}
"""The flag of each core parameter whose bad value a command may be told of."""

if TYPE_CHECKING:
    from tooluse.sim.result import SimResult


@app.command()
@user_errors
def simulate(
    plan_file: Annotated[Path, typer.Argument(help="a plan.json written by tooluse plan")],
    wrench_scale: Annotated[list[float] | None, typer.Option(
        "--wrench-scale", help="the task wrench of the plan's level times this, applied at the "
        "tool's action frame along the action (repeat to run the plan once per value, e.g. "
        "1 and 10: thesis Fig. 6.5's reference load and deeper cut)")] = None,
    speed: Annotated[float, typer.Option(
        help="peak speed of the fastest joint, rad/s")] = SPEED_RAD_S,
    contact: Annotated[str, typer.Option(
        help="how the hand holds the tool: fixed (a fixed constraint) or friction (the pads "
        "squeeze the handle with the grip force and hold it by friction; slower)")] = "fixed",
    engine: Annotated[str, typer.Option(
        help="the simulator: pybullet, or mujoco (a second simulator with its own URDF "
        "compiler, dynamics and contact solver, sharing no code with PyBullet's execution but "
        "the timing law and the load)")] = "pybullet",
    dynamics: Annotated[Path | None, typer.Option(
        help="execute with the robot's inertial parameters from this dynamics file (kind: "
        "dynamics, e.g. specs/robots/panda_gaz2019.yaml: Gaz et al.'s identified Panda) "
        "instead of its URDF's")] = None,
    trace: Annotated[Path | None, typer.Option(
        help="write the traces (time, joint positions, the reference positions at the same "
        "instant, torques, torque ratios, wrench, slip) and the verdict of every run to this "
        "JSON file")] = None,
    figure: Annotated[Path | None, typer.Option(
        help="draw the wrench at the tool and the joint torque ratios over time, one column "
        "per run, with the fault marked, to this PNG file")] = None,
    as_json: JsonOption = False,
) -> None:
    """Execute a plan in PyBullet's dynamics (or MuJoCo's, --engine mujoco): the arm's motors,
    capped at the joint torque limits, track each path; the tool held at the plan's grasp;
    the task wrench applied at the action frame during the action. A torque fault is a joint
    whose motor saturates at its limit; the robot stops there. Exit code 0 when the plan
    executes cleanly, 1 on a fault, 2 for bad input.

    Example: tooluse simulate plan.json --wrench-scale 1 --wrench-scale 4 --figure fig.png

    Example: tooluse simulate plan.json --engine mujoco --json

    Example: tooluse simulate plan.json --dynamics specs/robots/panda_gaz2019.yaml
    """
    from tooluse.engine.plan_read import check_against_task, read_plan
    from tooluse.sim.engines import simulator
    from tooluse.sim.execute import simulation_steps

    for place, option in ((trace, "--trace"), (figure, "--figure")):
        if place is not None:
            check_output(place, option)
    plan = read_plan(plan_file)
    loaded = check_against_task(plan, plan_file)
    if dynamics is not None:
        from tooluse.spec.resolve import with_dynamics

        loaded = with_dynamics(loaded, dynamics)
    scales = wrench_scale or [1.0]
    with option_flags(FLAGS):
        simulate_plan = simulator(engine)
        total = len(scales) * simulation_steps(plan, speed, contact)
        with Progress("simulate", total) as bar:
            results = [simulate_plan(plan, wrench_scale=sc, speed_rad_s=speed, contact=contact,
                                     loaded=loaded, progress=bar.advance) for sc in scales]
    summaries = [{"plan": str(plan_file), "task": plan.task, "dynamics": loaded.dynamics.name
                  if loaded.dynamics is not None else "urdf", **r.summary()} for r in results]
    if trace is not None:
        write_text(trace, json.dumps({"runs": [{**s, "trace": r.trace} for s, r in
                                               zip(summaries, results, strict=True)]}) + "\n")
    if figure is not None:
        from tooluse.sim.figures import trace_figure

        trace_figure([(f"wrench x {r.wrench_scale:g} ({plan.wrench_level})", r)
                      for r in results], figure,
                     f"{plan.task}: execution in dynamics ({plan_file.name})")
    ok = all(r.ok for r in results)
    if as_json:
        print(json.dumps(summaries[0] if len(summaries) == 1 else
                         {"plan": str(plan_file), "ok": ok, "runs": summaries}))
        raise typer.Exit(0 if ok else 1)
    for result in results:
        table = Table("joint", "peak |τ| / τ_lim", title=f"{plan.task}: peak torque ratio per "
                      f"joint over the execution in {result.engine} (wrench × "
                      f"{result.wrench_scale:g})")
        for k, (name, r) in enumerate(zip(plan.arm_joints, result.max_torque_ratio,
                                          strict=True)):
            mark = " ← fault" if result.fault_joint == k else ""
            table.add_row(f"{k + 1} {name}", f"{r:.3f}{mark}")
        out.print(table)
        out.print(_verdict(result), highlight=False)
    for f in (trace, figure):
        if f is not None:
            out.print(f"wrote {f}")
    raise typer.Exit(0 if ok else 1)


def _verdict(r: SimResult) -> str:
    """One line: the fault, the slip, or a clean execution with its figures."""
    from tooluse.sim.result import SLIP_DEG, SLIP_MM

    wall = f"({r.wall_seconds:.1f} s wall)"
    in_hand = f"{r.max_slip_mm:.2f} mm, {r.max_slip_deg:.2f}° in the hand"
    if r.torque_fault and r.fault_joint is not None:
        return (f"✗ torque fault at t = {r.fault_time:.2f} s in {r.fault_path}: joint "
                f"{r.fault_joint + 1} saturated at its limit; the robot stops {wall}")
    if r.slip:
        return (f"✗ the tool slipped: it moved up to {in_hand} (more than {SLIP_MM:g} mm or "
                f"{SLIP_DEG:g}°) {wall}")
    held = (f"the tool moved ≤ {in_hand} (friction contact)" if r.contact == "friction" else
            f"grasp constraint error ≤ {r.max_slip_mm:.2f} mm" if r.engine == "pybullet" else
            "the tool a rigid body of the hand")
    return (f"✓ executed cleanly: {r.sim_seconds:.1f} s simulated, tracking error ≤ "
            f"{r.max_tracking_error_rad * 1e3:.2f} mrad, {held} {wall}")


@app.command()
@user_errors
def render(
    plan_file: Annotated[Path, typer.Argument(help="a plan.json written by tooluse plan")],
    out_dir: Annotated[Path, typer.Option("--out", help="directory for the images")] = Path(
        "render"),
    frames: Annotated[int, typer.Option(min=2, max=400, help="frames of the GIF")] = 40,
    gui: Annotated[bool, typer.Option("--gui", help="also play the plan in PyBullet's GUI "
                                      "until its window is closed (needs a display)")] = False,
    as_json: JsonOption = False,
) -> None:
    """Draw a plan with PyBullet's TinyRenderer (headless): keyframes.png (start, at the
    grasp, tool lifted, action start and end, tool placed), plan.gif (the whole execution)
    torque.png (the robot at the action's worst waypoint, each link coloured by its joint's
    torque ratio, green to red, thesis Fig. 4.2), grasp_set.png (the grasp set on the
    handle, Fig. 3.3) and limit_surface.png (the grasp models with the plan's wrenches,
    Fig. 4.1); with --gui, first plays the plan in PyBullet's GUI where a display exists.

    Example: tooluse render plan.json --out render/
    """
    from tooluse.engine.plan_read import check_against_task, read_plan
    from tooluse.sim.render import play_in_gui, render_plan

    check_output_dir(out_dir)
    plan = read_plan(plan_file)
    loaded = check_against_task(plan, plan_file)
    if gui:
        with option_flags(FLAGS):
            play_in_gui(plan)
    try:
        result = render_plan(plan, out_dir, frames=frames, loaded=loaded)
    except OSError as exc:
        from tooluse.errors import ToolUseError

        raise ToolUseError(f"{out_dir}: cannot write the images there ({exc})") from None
    if as_json:
        print(json.dumps({"plan": str(plan_file), **result.summary()}))
        return
    for name, path in result.files.items():
        out.print(f"wrote {path} ({name})", highlight=False)
    ratios = " ".join(f"{r:.2f}" for r in result.worst_ratio)
    out.print(f"the action's worst waypoint is {result.worst_waypoint}: |τ| / τ_lim per joint "
              f"{ratios}", highlight=False)
