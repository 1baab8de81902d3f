"""``tooluse bench ik``: IK solvers on random reachable targets, timed in one run.

Targets are the end-effector poses of configurations drawn uniformly inside the joint limits
(so each has at least one solution), from ``numpy.random.default_rng(seed)``. Every solution a
solver returns is re-checked here, independently of the solver: inside the joint limits, FK
position error <= 1e-4 m and orientation error <= 1e-3 rad. A target counts as solved when at
least one returned solution passes.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from tooluse.bench.experiment import Context, Draft, Outcome, Selection, Sized, register
from tooluse.bench.record import TrialSpec, trial_seed
from tooluse.world.ik import make_ik_solver
from tooluse.world.ik.base import ORIENTATION_TOL_RAD, POSITION_TOL_M, pose_error
from tooluse.world.world import World

__all__ = ["IKExperiment", "SolverStats", "ik_targets", "run_ik_bench", "time_solver"]


@dataclass(frozen=True)
class SolverStats:
    """Figures of one solver over the targets (times in seconds)."""

    name: str
    targets: int
    solved: int
    success_rate: float
    median_seconds_per_solved: float  # median solve time over the solved targets
    p95_seconds_per_solved: float
    seconds_per_solved: float  # all solve time (failures included) / solved targets
    mean_distinct_solutions: float  # with max_solutions = the bench's --solutions
    max_position_error_m: float
    max_orientation_error_rad: float


def ik_targets(world: World, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(configurations (n, 7), end-effector poses (n, 4, 4)) drawn inside the joint limits."""
    q = rng.uniform(world.lower, world.upper, size=(n, world.lower.size))
    return q, world.fk(q)


def _valid(world: World, q: np.ndarray, T: np.ndarray) -> tuple[bool, float, float]:
    inside = bool(world.kinematics.within_limits(q, tol=1e-9))
    pos, rot = pose_error(world.fk(q), T)
    return inside and pos <= POSITION_TOL_M and rot <= ORIENTATION_TOL_RAD, pos, rot


def time_solver(world: World, name: str, targets: np.ndarray, rng: np.random.Generator,
                max_solutions: int = 8, distinct_targets: int = 100,
                progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Solve each target (k, 4, 4) once with solver ``name``, timed: ``seconds`` per target,
    ``solved_seconds`` of the solved ones (a solution passing the independent check), the
    worst errors of any returned solution, and ``distinct`` valid solutions for the first
    ``distinct_targets`` targets with ``max_solutions`` asked for. ``progress(i)`` after each
    target."""
    solver = make_ik_solver(name, model=world.kinematics, link=world.ee_link, world=world)
    times, solved_times = [], []
    worst_pos = worst_rot = 0.0
    for i, T in enumerate(targets):
        t0 = time.perf_counter()
        result = solver.solve(T, rng)
        dt = time.perf_counter() - t0
        times.append(dt)
        checks = [_valid(world, q, T) for q in result.solutions]
        if any(ok for ok, _, _ in checks):
            solved_times.append(dt)
        for _, pos, rot in checks:
            worst_pos, worst_rot = max(worst_pos, pos), max(worst_rot, rot)
        if progress:
            progress(i + 1)
    distinct = []
    for T in targets[:distinct_targets]:
        result = solver.solve(T, rng, max_solutions=max_solutions)
        distinct.append(int(sum(_valid(world, q, T)[0] for q in result.solutions)))
    return {"solver": solver.name, "seconds": times, "solved_seconds": solved_times,
            "distinct": distinct, "max_position_error_m": worst_pos,
            "max_orientation_error_rad": worst_rot}


class IKExperiment:
    """The IK bench as trials: one chunk of targets per (solver, index); every solver gets the
    same targets (drawn from the seed of the chunk, not of the solver)."""

    name = "ik"
    description = "IK solvers on random reachable targets: success, time per solved target"
    time_limit_s = 300.0
    size = Sized(full=10, quick=1)
    chunk = 100
    solvers = ("fast", "dls", "pybullet")

    def drafts(self, sel: Selection) -> list[Draft]:
        n, k = self.size.count(sel), (10 if sel.quick else self.chunk)
        task = str(sel.tasks[0])
        return [Draft(task, s, i, {"solver": s, "targets": k}) for s in self.solvers
                for i in range(n)]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        world = ctx.world(spec.task_file)
        k = int(spec.params["targets"])
        target_seed = trial_seed(spec.master_seed, self.name, spec.task, "targets", spec.index)
        _, targets = ik_targets(world, k, np.random.default_rng(target_seed))
        timed = time_solver(world, spec.variant, targets, np.random.default_rng(spec.seed),
                            distinct_targets=min(k, 10))
        return Outcome({"solver": spec.variant, "targets": k,
                        "solved": len(timed["solved_seconds"]),
                        "seconds": timed["solved_seconds"],
                        "total_seconds": float(np.sum(timed["seconds"])),
                        "distinct": timed["distinct"],
                        "max_position_error_m": timed["max_position_error_m"],
                        "max_orientation_error_rad": timed["max_orientation_error_rad"]})


register(IKExperiment())


def run_ik_bench(
    world: World,
    solvers: Sequence[str],
    n_targets: int,
    seed: int,
    max_solutions: int = 8,
    distinct_targets: int = 100,
    progress: Callable[[str, int], None] | None = None,
) -> dict[str, Any]:
    """Time each solver on the same targets; return figures per solver and the speed ratio.

    ``progress(solver, done)`` is called after each target. Distinct solutions are counted on
    the first ``distinct_targets`` targets with ``max_solutions`` asked for.
    """
    rng = np.random.default_rng(seed)
    _, targets = ik_targets(world, n_targets, rng)
    stats = []
    for name in solvers:
        solver_rng = np.random.default_rng([seed, len(stats)])
        timed = time_solver(world, name, targets, solver_rng, max_solutions, distinct_targets,
                            progress=(lambda i, n=name: progress(n, i)) if progress else None)
        times, solved_times = timed["seconds"], timed["solved_seconds"]
        distinct = timed["distinct"]
        worst_pos, worst_rot = timed["max_position_error_m"], timed["max_orientation_error_rad"]
        solver_name = timed["solver"]
        n_solved = len(solved_times)
        stats.append(SolverStats(
            name=solver_name, targets=n_targets, solved=n_solved,
            success_rate=n_solved / n_targets,
            median_seconds_per_solved=float(np.median(solved_times)) if n_solved else np.nan,
            p95_seconds_per_solved=float(np.percentile(solved_times, 95)) if n_solved else np.nan,
            seconds_per_solved=float(np.sum(times) / n_solved) if n_solved else np.inf,
            mean_distinct_solutions=float(np.mean(distinct)) if distinct else 0.0,
            max_position_error_m=worst_pos, max_orientation_error_rad=worst_rot,
        ))
    out: dict[str, Any] = {"targets": n_targets, "seed": seed, "max_solutions": max_solutions,
                           "solvers": [asdict(s) for s in stats]}
    if len(stats) >= 2 and np.isfinite(stats[0].seconds_per_solved):
        base = stats[-1]
        out["ratio"] = {
            "baseline": base.name,
            "fast": stats[0].name,
            "seconds_per_solved": base.seconds_per_solved / stats[0].seconds_per_solved,
            "median_seconds_per_solved": base.median_seconds_per_solved
            / stats[0].median_seconds_per_solved,
        }
    return out
