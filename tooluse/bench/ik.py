"""Experiment ``ik``: IK solvers on random reachable targets (``tooluse bench ik``).

One trial is one chunk of targets solved by one solver (its variant); every solver gets the
same targets (drawn from the seed of the chunk, not of the solver). Targets are the
end-effector poses of configurations drawn uniformly inside the joint limits
(so each has at least one solution), from ``numpy.random.default_rng(seed)``. Every solution a
solver returns is re-checked here, independently of the solver: inside the joint limits, FK
position error <= 1e-4 m and orientation error <= 1e-3 rad. A target counts as solved when at
least one returned solution passes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from pydantic import Field, NonNegativeFloat, NonNegativeInt, model_validator

from tooluse.bench.experiment import Context, Draft, Experiment, Outcome, Selection, Sized
from tooluse.bench.record import Params, Result, TrialSpec, trial_seed
from tooluse.world.ik import make_ik_solver
from tooluse.world.ik.base import ORIENTATION_TOL_RAD, POSITION_TOL_M, pose_error
from tooluse.world.world import World

__all__ = ["CHUNK", "EXPERIMENT", "SOLVERS", "IKExperiment", "IKResult", "ik_targets",
           "time_solver"]

CHUNK = 100
"""Targets per trial (10 with ``--quick``)."""
SOLVERS = ("fast", "dls", "pybullet")
"""The solvers timed by default (``fast``: the analytic Panda solver where it applies)."""
MAX_SOLUTIONS = 8
"""Solutions asked for when counting distinct solutions (the analytic Panda IK has up to 8)."""


class IKParams(Params):
    """An ik trial's parameters: the solver and the targets of its chunk."""

    solver: str = Field(min_length=1)
    targets: int = Field(ge=1)


class IKResult(Result):
    """One chunk of targets by one solver: targets solved (a returned solution inside the
    limits and within tolerance by FK, checked here), the solve time of each solved target
    (s), all solve time (failures included), the distinct valid solutions of the first ten
    targets with up to 8 asked for, and the worst errors of any returned solution."""

    solver: str = Field(description="the solver as asked for (the trial's variant)")
    targets: int = Field(ge=1)
    solved: int = Field(ge=0)
    seconds: list[NonNegativeFloat] = Field(description="solve time of each solved target")
    total_seconds: float = Field(ge=0)
    distinct: list[NonNegativeInt]
    max_position_error_m: float = Field(ge=0)
    max_orientation_error_rad: float = Field(ge=0)

    @model_validator(mode="after")
    def _counts(self) -> IKResult:
        """At most the targets solved; one time per solved target."""
        if self.solved > self.targets or len(self.seconds) != self.solved:
            raise ValueError(f"solved {self.solved} of {self.targets} targets with "
                             f"{len(self.seconds)} times: expected solved <= targets and a "
                             "time per solved target")
        return self


def ik_targets(world: World, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(configurations (n, 7), end-effector poses (n, 4, 4)) drawn inside the joint limits."""
    q = rng.uniform(world.lower, world.upper, size=(n, world.lower.size))
    return q, world.fk(q)


def _valid(world: World, q: np.ndarray, T: np.ndarray) -> tuple[bool, float, float]:
    inside = bool(world.kinematics.within_limits(q, tol=1e-9))
    pos, rot = pose_error(world.fk(q), T)
    return inside and pos <= POSITION_TOL_M and rot <= ORIENTATION_TOL_RAD, pos, rot


def time_solver(world: World, name: str, targets: np.ndarray, rng: np.random.Generator,
                max_solutions: int = MAX_SOLUTIONS, distinct_targets: int = 100,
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


class IKExperiment(Experiment):
    """The IK bench as trials: one chunk of targets per (solver, index) on the first task's
    robot."""

    name = "ik"
    description = "IK solvers on random reachable targets: success, time per solved target"
    Result = IKResult
    Params = IKParams
    time_limit_s = 300.0
    size = Sized(full=10, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        n, k = self.size.count(sel), (10 if sel.quick else CHUNK)
        task = str(sel.tasks[0])
        return [Draft(task, s, i, {"solver": s, "targets": k}) for s in sel.solvers or SOLVERS
                for i in range(n)]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        world = ctx.world(spec.task_file, spec.robot)
        k = int(spec.params["targets"])
        target_seed = trial_seed(spec.master_seed, self.name, spec.task, "targets", spec.index)
        _, targets = ik_targets(world, k, np.random.default_rng(target_seed))
        timed = time_solver(world, spec.variant, targets, np.random.default_rng(spec.seed),
                            distinct_targets=min(k, 10))
        return Outcome(IKResult(
            solver=spec.variant, targets=k, solved=len(timed["solved_seconds"]),
            seconds=timed["solved_seconds"], total_seconds=float(np.sum(timed["seconds"])),
            distinct=timed["distinct"], max_position_error_m=timed["max_position_error_m"],
            max_orientation_error_rad=timed["max_orientation_error_rad"]))


EXPERIMENT = IKExperiment()
