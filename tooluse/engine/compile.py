"""Compiling a task into its constraint graph, and the plan an engine returns.

``compile_task`` turns a loaded task and its World into a :class:`~tooluse.model.problem.Problem`
(the skeleton's graph, an IK solver that counts into the World's meter, the wrench level) and
the registry of the constraints its skeleton names. Engines walk the graph; nothing about a
particular skeleton is hard-coded, so renamed variables, a skeleton without the place stage or
with a stage more compile the same way.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tooluse.constraints.base import Constraint
from tooluse.constraints.registry import constraint_registry
from tooluse.constraints.verdict import Verdict
from tooluse.errors import ToolUseError
from tooluse.model.assignment import Assignment
from tooluse.model.graph import compile_graph
from tooluse.model.problem import CountingIK, Problem
from tooluse.spec.resolve import LoadedTask
from tooluse.world.ik import make_ik_solver
from tooluse.world.world import World

__all__ = ["Budget", "Compiled", "Plan", "as_jsonable", "compile_task"]


@dataclass
class Compiled:
    """A problem and the constraints its skeleton may name (built-in and registered)."""

    problem: Problem
    constraints: dict[str, Constraint]


@dataclass(frozen=True)
class Budget:
    """Limits of one solve: wall time (s) and (G, T) samples."""

    seconds: float
    samples: int


@dataclass
class Plan:
    """What an engine returns: the assignment, the verdicts of the final values, bookkeeping.

    ``verdicts`` are ``(variable, verdict)`` for every constraint every variable lists, in the
    graph's order (solved plans); ``counts`` are deterministic counts of what the engine did,
    ``seconds`` wall times by category (the only figures that depend on the machine)."""

    status: str  # "solved" | "failed"
    engine: str
    assignment: Assignment | None = None
    verdicts: list[tuple[str, Verdict]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    failures: Counter[str] = field(default_factory=Counter)
    failed_constraint: str | None = None
    reason: str = ""

    def count(self, key: str, k: int = 1) -> None:
        self.counts[key] = self.counts.get(key, 0) + k

    def spend(self, key: str, dt: float) -> None:
        self.seconds[key] = self.seconds.get(key, 0.0) + dt


def compile_task(loaded: LoadedTask, world: World, level: str | None = None) -> Compiled:
    """The constraint graph of ``loaded`` in ``world`` at wrench ``level`` (default: the
    task's default level), with the constraint registry."""
    level = loaded.task.wrench.default if level is None else level  # '' is no level
    if level not in loaded.task.wrench.levels:
        raise ToolUseError(f"--level {level!r}: unknown wrench level; valid: "
                           f"{', '.join(loaded.task.wrench.levels)}")
    constraints = constraint_registry()
    graph = compile_graph(loaded.task)
    for node in graph:
        for name in node.constraints:
            if name not in constraints:  # validation refuses it; a plugin may have gone
                raise ToolUseError(f"variable {node.name!r}: unknown constraint {name!r}; "
                                   f"valid: {', '.join(constraints)}")
    ik = CountingIK(make_ik_solver("fast", model=world.kinematics, link=world.ee_link),
                    world.meter)
    return Compiled(Problem(loaded, world, graph, ik, level), constraints)


def as_jsonable(value: Any) -> Any:
    """numpy arrays and scalars to lists and floats, recursively."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: as_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [as_jsonable(v) for v in value]
    return value
