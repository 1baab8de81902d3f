"""``tooluse bench follow``: force-aware path following on the built-in tasks.

For each task, a grasp G and tool start pose T are drawn from the task's seed until every
waypoint of the end-effector path xi_T(T) G has a collision-free IK solution with the tool held;
then the layered-graph planner runs ``runs`` times (each with its own seed) with the torque
filter at the task's default wrench level and the act stage's allowed contacts.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tooluse.constraints.action import ActionProblem
from tooluse.engine.action import action_problem, follow_action
from tooluse.spec.resolve import load_task
from tooluse.world.world import World

__all__ = ["ActionProblem", "action_problem", "follow_action", "run_follow_bench"]


def run_follow_bench(tasks: Sequence[Path], runs: int, seed: int,
                     progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Path following ``runs`` times per task on one feasible (G, T) each."""
    rows = []
    for t_index, task_file in enumerate(tasks):
        loaded = load_task(task_file)
        with World(loaded) as world:
            problem = action_problem(loaded, world, np.random.default_rng([seed, t_index]))
            results = []
            for r in range(runs):
                t0 = time.perf_counter()
                res = follow_action(world, problem, np.random.default_rng([seed, t_index, r]))
                results.append((res, time.perf_counter() - t0))
                if progress:
                    progress(loaded.task.name)
            world.place_tool(world.T_world_tool_rest)
        ok = [(res, dt) for res, dt in results if res.ok]
        kept = np.array([[lay.kept for lay in res.layers] for res, _ in results], dtype=float)
        rows.append({
            "name": loaded.task.name, "planner": "layered", "runs": runs,
            "success_rate": len(ok) / runs,
            "median_seconds": float(np.median([dt for _, dt in results])),
            "median_frechet_m": float(np.median([res.frechet_m for res, _ in ok]))
            if ok else float("nan"),
            "max_frechet_m": float(max(res.frechet_m for res, _ in ok)) if ok else float("nan"),
            "tolerance_m": loaded.task.planner.frechet_tolerance_m,
            "wrench_level": problem.level, "waypoints": len(problem.reference),
            "mean_kept_per_layer": kept.mean(axis=0).round(2).tolist(),
            "failures": sorted({res.reason for res, _ in results if not res.ok}),
        })
    return {"runs": runs, "seed": seed, "problems": rows}
