"""Counting work in units that do not depend on the machine.

An engine that orders its checks by how much they cost must not read the clock: wall times
differ between machines and between runs on a loaded one, and the order decides which check
fails first, what a failed plan reports and how many checks it counts. A :class:`Meter` counts
the operations that dominate a planning query instead (collision and clearance queries, IK
solves, and the calls and configurations of forward kinematics and torque evaluations, which
are batched) and weighs them by fixed relative costs.

The weights are median costs on the project's 2-core machine, in milliseconds, from
``tooluse bench work`` (results/bench_work.json: a call of one configuration, and each further
configuration of a batch); they only order checks (a plan is valid whatever they are), and
the same counts give the same units anywhere.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields

__all__ = ["WORK_MS", "Meter", "OutOfTime"]

WORK_MS: dict[str, float] = {
    "collision_queries": 0.018,
    "clearance_queries": 0.18,
    "ik_solves": 0.2,
    "fk_calls": 0.06,
    "fk_configurations": 0.001,
    "torque_calls": 0.15,
    "torque_configurations": 0.005,
    "bound_queries": 0.06,
    "bound_configurations": 0.08,
}
"""Relative cost of one operation (ms on the project machine; see the module docstring)."""


class OutOfTime(Exception):  # noqa: N818 - a budget, not an error
    """A solve's time budget ran out inside a query (raised by :meth:`Meter.tick`)."""


@dataclass
class Meter:
    """Operation counts of one World (and of the IK solver counting into it)."""

    collision_queries: int = 0
    clearance_queries: int = 0
    ik_solves: int = 0
    fk_calls: int = 0
    fk_configurations: int = 0  # beyond the first of each call
    torque_calls: int = 0
    torque_configurations: int = 0  # beyond the first of each call
    bound_queries: int = 0  # calls of the sphere model's clearance bound
    bound_configurations: int = 0  # configurations it bounded

    def __post_init__(self) -> None:
        self.deadline: float | None = None
        """``time.perf_counter()`` past which :meth:`tick` raises :class:`OutOfTime` (a plan's
        time budget, set by the engine for the length of a solve; None: no deadline)."""

    def tick(self) -> None:
        """Raise :class:`OutOfTime` when past the deadline: called by every collision,
        clearance and IK query, so a budget reaches the innermost loops (a C1 check over a
        thousand waypoints, a BiRRT run) instead of waiting for them to end."""
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise OutOfTime("the plan's time budget ran out")

    def units(self) -> float:
        """The counts weighted by :data:`WORK_MS` (estimated ms on the reference machine)."""
        return sum(getattr(self, f.name) * WORK_MS[f.name] for f in fields(self))

    def counts(self) -> dict[str, int]:
        """The counts by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
