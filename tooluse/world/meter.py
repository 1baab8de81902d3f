"""Counting work in units that do not depend on the machine.

An engine that orders its checks by how much they cost must not read the clock: wall times
differ between machines and between runs on a loaded one, and the order decides which check
fails first, what a failed plan reports and how many checks it counts. A :class:`Meter` counts
the operations that dominate a planning query instead (collision queries, IK solves, forward
kinematics and torque evaluations per configuration) and weighs them by fixed relative costs.

The weights are the median cost of one operation on the project's 2-core machine, in
milliseconds, from ``tooluse bench work`` (results/bench_work.json); they only order checks
(a plan is valid whatever they are), and the same counts give the same units anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

__all__ = ["WORK_MS", "Meter"]

WORK_MS: dict[str, float] = {
    "collision_queries": 0.035,
    "ik_solves": 0.25,
    "fk_configurations": 0.004,
    "torque_configurations": 0.01,
}
"""Relative cost of one operation (ms on the project machine; see the module docstring)."""


@dataclass
class Meter:
    """Operation counts of one World (and of the IK solver counting into it)."""

    collision_queries: int = 0
    ik_solves: int = 0
    fk_configurations: int = 0
    torque_configurations: int = 0

    def units(self) -> float:
        """The counts weighted by :data:`WORK_MS` (estimated ms on the reference machine)."""
        return sum(getattr(self, f.name) * WORK_MS[f.name] for f in fields(self))

    def counts(self) -> dict[str, int]:
        """The counts by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
