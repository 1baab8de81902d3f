"""Solving a task end to end: compile, run an engine, summarise, re-check, serialise.

``solve_task`` is what ``tooluse plan`` calls. ``recheck`` verifies a solved plan independently
of the engine: collisions along every path at a finer resolution, torques at every xi_a waypoint
under the task wrench, grasp stability along the tool path, and xi_a's deviation from its
reference.
"""

from __future__ import annotations

import hashlib
import itertools
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tooluse.constraints.stability import c0_stable
from tooluse.constraints.wrench import motor_torques
from tooluse.engine.engines import make_engine
from tooluse.engine.problem import Budget, Plan, Problem, as_jsonable, compile_task
from tooluse.geometry.frechet import discrete_frechet, pose_curve_distance
from tooluse.geometry.se3 import matrix_to_rpy
from tooluse.provenance import provenance
from tooluse.spec.resolve import LoadedTask, load_task
from tooluse.world.world import World

__all__ = ["SolveOutcome", "plan_record", "recheck", "solve_task", "spec_hash"]


def spec_hash(loaded: LoadedTask) -> str:
    """SHA-256 of the task, robot, tool and scene files (the inputs of a plan)."""
    h = hashlib.sha256()
    for f in (loaded.task_file, loaded.robot_file, loaded.tool_file, loaded.scene_file):
        h.update(Path(f).read_bytes())
    return h.hexdigest()


@dataclass
class SolveOutcome:
    """A plan with what is needed to report it."""

    plan: Plan
    summary: dict[str, Any]
    record: dict[str, Any]
    problems: list[str]  # from the independent re-check (empty when solved and sound)


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0


def _torque_ratios(problem: Problem, plan: Plan) -> np.ndarray:
    world, action = problem.world, plan.values["action"]
    world.attach_tool(plan.values["G"].T_ee_tool)
    try:
        taus = np.stack([motor_torques(world, q, action.actions[i][:3, 3], action.wrenches[i],
                                       problem.loaded.task.planner.include_arm_gravity)
                         for i, q in enumerate(plan.values["xi_a"])])
    finally:
        world.place_tool(world.T_world_tool_rest)
    return np.abs(taus) / world.torque_limits


def summarise(problem: Problem, plan: Plan) -> dict[str, Any]:
    """The figures a person reads first (all JSON-serialisable)."""
    out: dict[str, Any] = {"status": plan.status, "engine": plan.engine,
                           "wall_seconds": plan.seconds.get("total", 0.0),
                           "seconds": plan.seconds, "counts": plan.counts}
    if plan.status != "solved":
        out.update(failed_constraint=plan.failed_constraint, reason=plan.reason)
        return out
    v = plan.values
    T_tool_ee = v["G"].T_tool_ee
    T = v["T"]
    stability = next((x for x in plan.verdicts if x["constraint"] == "C0"), None)
    out.update(
        grasp={"family": v["G"].family, "offset_along_handle_m": float(T_tool_ee[2, 3])},
        tool_start={"xyz": T[:3, 3].tolist(), "rpy": matrix_to_rpy(T[:3, :3]).tolist()},
        paths={n.name: {"length_rad": _length(v[n.name]), "waypoints": len(v[n.name]),
                        "seconds": v.get(f"{n.name}_seconds", 0.0)}
               for n in [*problem.paths(), problem.node("action")] if n is not None},
        frechet_m=v["xi_a_frechet_m"],
        peak_torque_ratio=_torque_ratios(problem, plan).max(axis=0).tolist(),
        stability_margin=stability["detail"].get("margin") if stability else None,
    )
    return out


RECHECK_PENETRATION_M = 1e-4
"""Contacts deeper than this (m) are collisions in :func:`recheck`. Planning checks edges at
``collision_resolution_rad`` (0.02 rad), the recheck at half of that, so a path may graze an
obstacle between the planner's checks; a graze under 0.1 mm is below the accuracy of the
collision geometry itself (the tools' convex parts lie within 1.5 mm of their meshes)."""


def recheck(problem: Problem, plan: Plan, resolution: float = 0.01,
            penetration_m: float = RECHECK_PENETRATION_M) -> list[str]:
    """Every problem an independent check finds in a solved plan (empty when sound):
    contacts deeper than ``penetration_m`` every ``resolution`` rad along every path, joint
    limits, torques at every xi_a waypoint, stability, xi_a's deviation."""
    if plan.status != "solved":
        return []
    world, loaded, v = problem.world, problem.loaded, plan.values
    found: list[str] = []
    holder = ("tool", loaded.scene.tool_rest.fixture)
    for node in problem.paths():
        path = v[node.name]
        world.place_tool(world.T_world_tool_rest)
        world.set_configuration(path[0])
        if node.kind == "transfer":
            world.attach_tool(v["G"].T_ee_tool)
        allowed = [*node.allowed, holder] if node.kind == "transfer" else list(node.allowed)
        for a, b in itertools.pairwise(path):
            steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
            for s in range(steps + 1):
                q = a + (b - a) * s / steps
                if not world.kinematics.within_limits(q, tol=1e-9):
                    found.append(f"{node.name}: a configuration leaves the joint limits")
                contacts = world.contacts(q, allowed, tolerance=penetration_m)
                if contacts:
                    found.append(f"{node.name}: collision {contacts[0]}")
                    break
            else:
                continue
            break
        world.place_tool(world.T_world_tool_rest)
    ratios = _torque_ratios(problem, plan)
    if np.any(ratios > 1.0 + 1e-9):
        i, j = np.unravel_index(np.argmax(ratios), ratios.shape)
        found.append(f"xi_a: joint {j + 1} at {ratios[i, j]:.2f} of its limit at waypoint {i}")
    c0 = c0_stable(loaded, v["action"])
    if not c0.ok:
        found.append(f"C0: {c0.reason}")
    poses = world.fk(v["xi_a"])
    err = discrete_frechet(poses, v["action"].reference,
                           lambda a, b: pose_curve_distance(a, b))
    if err > loaded.task.planner.frechet_tolerance_m + 1e-9:
        found.append(f"xi_a: waypoints deviate {err:.4f} m from the reference")
    return found


def plan_record(loaded: LoadedTask, problem: Problem, plan: Plan, summary: dict[str, Any],
                seed: int) -> dict[str, Any]:
    """plan.json: every variable's value, the verdicts, seed, spec hash and code version."""
    v = plan.values
    values: dict[str, Any] = {}
    if plan.status == "solved":
        values = {"G": {"family": v["G"].family, "T_tool_ee": v["G"].T_tool_ee},
                  "T": {"T_world_tool": v["T"]}}
        for node in problem.nodes:
            if node.kind in ("transit", "transfer", "action"):
                values[node.name] = {"kind": node.kind, "from": node.start, "to": node.end,
                                     "joint_path": v[node.name]}
    return as_jsonable({
        "task": loaded.task.name, "task_file": str(loaded.task_file),
        "spec_sha256": spec_hash(loaded), "wrench_level": problem.level,
        "arm_joints": list(loaded.robot.arm_joints), "summary": summary, "values": values,
        "verdicts": plan.verdicts, "provenance": provenance(seed),
    })


def solve_task(task_file: Path, *, seed: int = 0, engine: str = "adaptive",
               level: str | None = None, time_budget_s: float | None = None,
               max_samples: int | None = None, check: bool = True,
               world: World | None = None) -> SolveOutcome:
    """Load, compile and solve ``task_file``; the same seed gives the same plan. A ``world``
    of that task (a bench reuses one over many trials) brings the loaded specs with it."""
    if world is not None:
        loaded = world.loaded
        if Path(loaded.task_file).resolve() != Path(task_file).resolve():
            raise ValueError(f"world is of {loaded.task_file}, not of {task_file}")
    else:
        loaded = load_task(task_file)
    own = world is None
    world = world or World(loaded)
    try:
        problem = compile_task(loaded, world, level)
        params = loaded.task.planner
        budget = Budget(time_budget_s or params.time_budget_s, max_samples or params.max_samples)
        t0 = time.perf_counter()
        plan = make_engine(engine).solve(problem, budget, np.random.default_rng(seed))
        plan.engine = engine  # with its options, if any
        plan.seconds["total"] = time.perf_counter() - t0
        summary = summarise(problem, plan)
        problems = recheck(problem, plan) if check else []
        summary["recheck_problems"] = problems
        return SolveOutcome(plan, summary, plan_record(loaded, problem, plan, summary, seed),
                            problems)
    finally:
        if own:
            world.close()
