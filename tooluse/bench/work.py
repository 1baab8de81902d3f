"""``tooluse bench work``: the cost of the operations the work meter counts.

The adaptive engine orders its checks by work counted in machine-independent units
(:class:`~tooluse.world.meter.Meter`: collision and clearance queries, IK solves, forward
kinematics and torque evaluations per configuration, each weighed by
:data:`~tooluse.world.meter.WORK_MS`). This bench times each operation on configurations drawn
inside the joint limits of a task's robot, in that task's world: a call of one configuration
(clearance: half of them with the hand empty, half holding the tool at a grasp from the
task's grasp set), and for the batched ones (FK,
torques) the cost of each further configuration of a 64-configuration call; it reports the
medians next to the weights, so the weights can be checked against (and were set from) a
measurement.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tooluse.engine.compile import compile_task
from tooluse.model.samplers import sample_grasp
from tooluse.spec.resolve import load_task
from tooluse.world.meter import WORK_MS
from tooluse.world.world import World

__all__ = ["run_work_bench"]


def _times(calls: list[Callable[[], object]]) -> list[float]:
    """Wall time (s) of each call."""
    times = []
    for call in calls:
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return times


def _median_ms(calls: list[Callable[[], object]]) -> float:
    return float(np.median(_times(calls)) * 1e3)


def run_work_bench(task_file: Path, configurations: int, seed: int,
                   progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Median cost (ms) of one call of each counted operation over ``configurations``
    configurations drawn from ``seed``."""
    loaded = load_task(task_file)
    with World(loaded) as world:
        problem = compile_task(loaded, world).problem
        rng = np.random.default_rng(seed)
        Q = rng.uniform(world.lower, world.upper, size=(configurations, world.lower.size))
        targets = world.fk(Q)
        points = targets[:, :3, 3]
        wrench = np.array([5.0, -3.0, 10.0, 0.2, 0.1, -0.3])
        batch = 64
        chunks = [slice(k, k + batch) for k in range(0, len(Q) - batch + 1, batch)]
        single = {
            "collision_queries": [lambda q=q: world.in_collision(q) for q in Q],
            "ik_solves": [lambda T=T: problem.ik.solve(T, rng, max_solutions=8)
                          for T in targets],
            "fk_calls": [lambda q=q: world.fk(q) for q in Q],
            "torque_calls": [lambda q=q, p=p: world.static_torques(q, p, wrench)
                             for q, p in zip(Q, points, strict=True)],
        }
        world.clearance_bound(Q[:1])  # the sphere model built, its kernel compiled
        single["bound_queries"] = [lambda q=q: world.clearance_bound(q[None]) for q in Q]
        batched = {  # a call of `batch` configurations: each one past the first
            "fk_configurations": ("fk_calls", [lambda c=c: world.fk(Q[c]) for c in chunks]),
            "bound_configurations": ("bound_queries", [lambda c=c: world.clearance_bound(Q[c])
                                                       for c in chunks]),
            "torque_configurations": ("torque_calls", [
                lambda c=c: world.static_torques(Q[c], points[c], wrench) for c in chunks]),
        }
        measured = {name: _median_ms(calls) for name, calls in single.items()}
        # clearance: half the configurations with the hand empty (a transit), half holding the
        # tool at a grasp drawn from the task's grasp set (a transfer)
        half = len(Q) // 2
        times_rest = _times([lambda q=q: world.clearance(q) for q in Q[:half]])
        with world.holding(sample_grasp(loaded, rng).T_ee_tool):
            times_held = _times([lambda q=q: world.clearance(q) for q in Q[half:]])
        measured["clearance_queries"] = float(np.median(times_rest + times_held) * 1e3)
        for name, (call, calls) in batched.items():
            measured[name] = max(_median_ms(calls) - measured[call], 0.0) / (batch - 1)
        forces = _force_problem(problem, loaded, rng, batch)
        rows = []
        for name, ms in measured.items():
            rows.append({"operation": name, "median_ms": ms, "weight_ms": WORK_MS[name],
                         "weight_over_measured": WORK_MS[name] / ms if ms > 0 else None})
            if progress:
                progress(name)
    return {"task": loaded.task.name, "configurations": configurations, "seed": seed,
            "operations": rows, "force_problem": forces}


FORCE_TARGET_MS = 0.3
"""Issue 20's target: the force problem at most 0.3 ms per (waypoint, configuration),
batched."""


def _force_problem(problem: Any, loaded: Any, rng: np.random.Generator, batch: int
                   ) -> dict[str, Any]:
    """The cost of the joint force problem (pads, reactions, torques; its critical load
    scale) per (waypoint, configuration): alone, and in a call of ``batch`` of them (the
    IK solutions of a grasp's waypoints, as C2 and the grasps experiment ask), for grasps
    and tool poses drawn from ``rng`` (ms, medians over 10 calls)."""
    from tooluse.constraints.forces import torque_scales
    from tooluse.constraints.table import WaypointTable
    from tooluse.model.action import ActionReference
    from tooluse.model.samplers import sample_tool_start

    single, batched = [], []
    for k in range(10):
        grasp = sample_grasp(loaded, rng)
        action = ActionReference(loaded, grasp.T_ee_tool, sample_tool_start(loaded, rng),
                                 problem.level)
        table = WaypointTable(problem, grasp, action, seed=k)
        with problem.world.holding(grasp.T_ee_tool):
            rows = table.fill()
        Q = np.concatenate([r.solutions for r in rows])
        wp = np.concatenate([np.full(len(r.solutions), i) for i, r in enumerate(rows)])
        if not len(Q):
            continue
        reps = int(np.ceil(batch / len(Q)))
        Qb, wpb = np.tile(Q, (reps, 1))[:batch], np.tile(wp, reps)[:batch]
        t0 = time.perf_counter()
        torque_scales(problem, grasp, action, Qb[:1], wpb[:1], cones=True)
        t1 = time.perf_counter()
        torque_scales(problem, grasp, action, Qb, wpb, cones=True)
        t2 = time.perf_counter()
        single.append((t1 - t0) * 1e3)
        batched.append((t2 - t1) * 1e3 / len(Qb))
    return {"load_model": "statics" if loaded.task.wrench.reaction is not None else "thesis",
            "grasp_model": loaded.robot.gripper.friction_model, "batch": batch,
            "single_median_ms": float(np.median(single)) if single else None,
            "batched_median_ms_per_case": float(np.median(batched)) if batched else None,
            "target_ms": FORCE_TARGET_MS}
