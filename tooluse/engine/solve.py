"""Solving a task end to end: compile, run an engine, re-check, summarise, serialise.

``solve_task`` is what ``tooluse plan`` and ``tooluse bench solve`` call. A plan is solved only
when the engine found one and the re-check (:mod:`tooluse.engine.recheck`) finds nothing
wrong with it; otherwise it is a failed plan that names the constraint that failed.

plan.json (:func:`~tooluse.engine.plan_file.plan_record`, format in
:mod:`tooluse.engine.plan_file`) holds every variable's value under the skeleton's own name,
the segments with the gripper and allowed contacts, the execution, every verdict, the
re-check, every input file's SHA-256 and the provenance. The same spec, seed and engine give
the same file except for the fields that are times: every key that contains ``seconds``, and
the provenance's ``utc``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tooluse.constraints.forces import LOAD_MODELS, force_plan, load_model, without_reaction
from tooluse.engine.compile import Budget, Compiled, Plan, compile_task
from tooluse.engine.engines import make_engine
from tooluse.engine.plan_file import plan_record
from tooluse.engine.recheck import Recheck, recheck
from tooluse.errors import ToolUseError
from tooluse.geometry.se3 import matrix_to_rpy
from tooluse.model.action import action_reference
from tooluse.model.values import Grasp, JointPath, ToolPose
from tooluse.spec.findings import OptionError, SpecError
from tooluse.spec.resolve import load_task, without_constraints
from tooluse.world.start import start_problems
from tooluse.world.world import World

__all__ = ["SolveOutcome", "solve_task", "summarise"]


@dataclass
class SolveOutcome:
    """A plan with what is needed to report it."""

    plan: Plan
    summary: dict[str, Any]
    record: dict[str, Any]
    recheck: Recheck

    @property
    def problems(self) -> list[str]:
        """What the re-check found (empty when solved and sound)."""
        return self.recheck.problems


def summarise(compiled: Compiled, plan: Plan, forces: dict[str, Any] | None = None
              ) -> dict[str, Any]:
    """The figures a person reads first (all JSON-serialisable); ``forces``: the plan's force
    plan (:func:`~tooluse.constraints.forces.force_plan`), whose joint torques give the peak
    torque ratios."""
    out: dict[str, Any] = {"status": plan.status, "engine": plan.engine,
                           "wrench_level": compiled.problem.level,
                           "load_model": load_model(compiled.problem.loaded),
                           "wall_seconds": plan.seconds.get("total", 0.0),
                           "seconds": dict(plan.seconds), "counts": dict(plan.counts)}
    if plan.status != "solved" or plan.assignment is None:
        out.update(failed_constraint=plan.failed_constraint, reason=plan.reason)
        return out
    problem, a = compiled.problem, plan.assignment
    graph = problem.graph
    G, T, act = graph.the("grasp"), graph.the("tool_pose"), graph.the("action")
    grasp: Grasp = a[G.name]
    pose: ToolPose = a[T.name]
    path: JointPath = a[act.name]
    if forces is None:
        forces = force_plan(problem, grasp, action_reference(problem, a), path.q)
    lim = np.asarray(forces["torque_limits"])
    ratios = np.array([np.abs(w["joint_torques"]) / lim if w["joint_torques"] is not None
                       else np.full(len(lim), np.inf) for w in forces["waypoints"]])
    verdicts = {(v, x.constraint): x for v, x in plan.verdicts}
    stability = next((x for (_, c), x in verdicts.items() if c == "C0"), None) or next(
        (x for (_, c), x in verdicts.items() if c == "stable"), None)
    out.update(
        grasp={"variable": G.name, "family": grasp.family,
               "offset_along_handle_m": float(grasp.T_tool_ee[2, 3])},
        tool_start={"variable": T.name, "candidate": pose.candidate,
                    "xyz": pose.T_world_tool[:3, 3].tolist(),
                    "rpy": matrix_to_rpy(pose.T_world_tool[:3, :3]).tolist()},
        paths={name: {"kind": graph[name].kind, "waypoints": len(a[name]),
                      "length_rad": a[name].length(),
                      "segments": [s.label for s in a[name].segments]}
               for name in graph.execution},
        action=act.name,
        frechet_m_at_action_frame=path.frechet_m,
        peak_torque_ratio=np.atleast_2d(ratios).max(axis=0).tolist(),
        stability_margin=stability.detail.get("margin") if stability else None,
        critical_scale=stability.detail.get("critical_scale") if stability else None,
    )
    return out


def _force_plan(compiled: Compiled, plan: Plan) -> dict[str, Any] | None:
    """:func:`~tooluse.constraints.forces.force_plan` of a solved plan's action."""
    if plan.assignment is None or plan.status != "solved":
        return None
    problem, a = compiled.problem, plan.assignment
    path = a[problem.graph.the("action").name]
    return force_plan(problem, a.grasp, action_reference(problem, a), path.q)


def solve_task(task_file: Path, *, seed: int = 0, engine: str = "adaptive",
               level: str | None = None, time_budget_s: float | None = None,
               max_samples: int | None = None, world: World | None = None,
               without: Sequence[str] = (), robot: str | Path | None = None,
               loads: str | None = None) -> SolveOutcome:
    """Load, compile, solve and re-check ``task_file``; the same seed gives the same plan. A
    ``world`` of that task (a bench reuses one over many trials) brings the loaded specs with
    it. ``without``: constraints taken out of the skeleton (an ablation; recorded in the
    plan), not with ``world`` (whose loaded task says what it checks). ``robot``: another
    robot for the task (a name or a spec file: :func:`~tooluse.spec.resolve.robot_override`;
    recorded in the plan), not with ``world`` either. ``loads``: ``thesis`` plans with
    ``reaction: none`` (:func:`~tooluse.constraints.forces.without_reaction`), ``statics``
    (or None) with the task's reaction; recorded in the plan."""
    if loads not in (None, *LOAD_MODELS):
        raise OptionError("loads", loads, f"expected one of {', '.join(LOAD_MODELS)}")
    if world is not None:
        loaded = world.loaded
        if Path(loaded.task_file).resolve() != Path(task_file).resolve():
            raise ValueError(f"world is of {loaded.task_file}, not of {task_file}")
        if without or robot is not None or loads == "thesis":
            raise ValueError("without, robot, loads: give the world the task as it is to be "
                             "planned")
    else:
        loaded = load_task(task_file, robot=robot)
        if without:
            loaded = without_constraints(loaded, without)
        if loads == "thesis":
            loaded = without_reaction(loaded)
    own = world is None
    world = world or World(loaded)
    try:
        start = start_problems(world)
        if start:
            raise SpecError(start)
        compiled = compile_task(loaded, world, level)
        params = loaded.task.planner
        seconds = params.time_budget_s if time_budget_s is None else time_budget_s
        samples = params.max_samples if max_samples is None else max_samples
        if not (math.isfinite(seconds) and seconds > 0) or samples < 1:
            raise ToolUseError(f"budget: expected a time budget > 0 s and at least one sample, "
                               f"got {seconds} s and {samples} samples")
        budget = Budget(seconds, samples)
        solver = make_engine(engine)
        t0 = time.perf_counter()
        plan = solver.solve(compiled, budget, np.random.default_rng(seed))
        plan.engine = engine  # with its options, if any
        plan.seconds["total"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        checked = recheck(compiled, plan)
        recheck_seconds = time.perf_counter() - t1
        if not checked.ok:
            plan.status = "failed"
            plan.failed_constraint = checked.failed_constraint or "recheck"
            plan.reason = "the re-check found: " + "; ".join(checked.problems)
        forces = _force_plan(compiled, plan)
        summary = summarise(compiled, plan, forces)
        summary["constraints_removed"] = list(loaded.removed_constraints)
        summary["recheck_problems"] = checked.problems
        summary["recheck_seconds"] = recheck_seconds
        return SolveOutcome(plan, summary, plan_record(compiled, plan, summary, checked, seed,
                                                       forces), checked)
    finally:
        if own:
            world.close()
