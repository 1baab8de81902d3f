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

from dataclasses import dataclass, fields

__all__ = ["WORK_MS", "Meter"]

WORK_MS: dict[str, float] = {
    "collision_queries": 0.018,
    "clearance_queries": 0.18,
    "ik_solves": 0.2,
    "fk_calls": 0.06,
    "fk_configurations": 0.001,
    "torque_calls": 0.15,
    "torque_configurations": 0.005,
}
"""Relative cost of one operation (ms on the project machine; see the module docstring)."""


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

    def units(self) -> float:
        """The counts weighted by :data:`WORK_MS` (estimated ms on the reference machine)."""
        return sum(getattr(self, f.name) * WORK_MS[f.name] for f in fields(self))

    def counts(self) -> dict[str, int]:
        """The counts by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
