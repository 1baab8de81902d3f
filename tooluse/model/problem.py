"""A task compiled against a World: the graph, the IK solver, the wrench level, the torques.

:class:`Problem` is what constraints check against and engines solve: the loaded specs, the
World (the one PyBullet client), the constraint graph of the skeleton, an IK solver for the
end effector that counts its solves into the World's meter, and the wrench level planned for.
Its :meth:`Problem.torque_ratios` is the one place that turns joint torques into the ratios
the torque checks compare with 1, with the task's ``include_arm_gravity``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.model.graph import Graph
from tooluse.model.values import Grasp
from tooluse.spec.resolve import LoadedTask
from tooluse.spec.task import PlannerParams
from tooluse.world.ik import IKResult, IKSolver
from tooluse.world.meter import Meter
from tooluse.world.world import World

__all__ = ["CountingIK", "Problem"]

Array = NDArray[np.float64]


class CountingIK:
    """An IK solver that counts its solves into a :class:`~tooluse.world.meter.Meter`; the
    inner solver's ``name``, ``model`` and ``link`` show through."""

    def __init__(self, inner: IKSolver, meter: Meter) -> None:
        self.inner = inner
        self.meter = meter
        self.name = inner.name
        self.model = getattr(inner, "model", None)
        self.link = getattr(inner, "link", None)

    def solve(self, T_target: np.ndarray, rng: np.random.Generator,
              seed: np.ndarray | None = None, max_solutions: int = 1) -> IKResult:
        self.meter.tick()
        self.meter.ik_solves += 1
        return self.inner.solve(T_target, rng, seed=seed, max_solutions=max_solutions)


@dataclass
class Problem:
    """A task compiled against ``world``: its ``graph``, IK solver and wrench ``level``."""

    loaded: LoadedTask
    world: World
    graph: Graph
    ik: IKSolver
    level: str

    @property
    def params(self) -> PlannerParams:
        """The task's ``planner:`` block."""
        return self.loaded.task.planner

    def torque_ratios(self, grasp: Grasp, Q: ArrayLike, point_world: ArrayLike,
                      wrench_world: ArrayLike) -> Array:
        """``|tau_i| / tau_lim_i`` per joint for configurations ``Q`` ((n,) or (k, n)) holding
        the tool at ``grasp`` under ``wrench_world`` (6,) at ``point_world`` (3,) (world frame,
        N, N·m, m): :meth:`World.static_torques` with the arm's weight when the task's
        ``include_arm_gravity`` holds. Shape (n,) or (k, n); a configuration is within the
        torque limits when every ratio is <= 1."""
        w = self.world
        with w.holding(grasp.T_ee_tool):
            tau = w.static_torques(Q, point_world, wrench_world,
                                   arm_gravity=self.params.include_arm_gravity)
        return np.abs(tau) / np.asarray(w.torque_limits, dtype=float)
