"""Compiling a task into a constraint graph, and the plan an engine returns.

The graph's nodes are the plan skeleton's variables (thesis Fig. 3.2) in dependency order,
each with its kind, the constraints that guard it and the contacts its stage allows. Engines
walk this graph; nothing about a particular stage order is hard-coded, so a skeleton without
the place stage, or with another order, compiles the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tooluse.engine.stages import stage_contacts
from tooluse.errors import ToolUseError
from tooluse.spec.resolve import LoadedTask
from tooluse.world.ik import IKSolver, make_ik_solver
from tooluse.world.world import World

__all__ = ["Budget", "Node", "Plan", "Problem", "compile_task"]


@dataclass(frozen=True)
class Node:
    """One decision variable of the skeleton."""

    name: str
    kind: str  # grasp | tool_pose | action | transit | transfer
    depends_on: tuple[str, ...]
    constraints: tuple[str, ...]
    start: str | None  # for paths: the named configuration it starts at
    end: str | None
    allowed: tuple[tuple[str, str], ...]  # contacts its stage allows


@dataclass
class Problem:
    """A task compiled against a World: the graph, the IK solver and the wrench level."""

    loaded: LoadedTask
    world: World
    nodes: list[Node]
    ik: IKSolver
    level: str

    def node(self, kind: str) -> Node | None:
        """The first node of ``kind`` (the grasp, tool-pose and action nodes are unique)."""
        return next((n for n in self.nodes if n.kind == kind), None)

    def paths(self) -> list[Node]:
        """The transit and transfer nodes in dependency order."""
        return [n for n in self.nodes if n.kind in ("transit", "transfer")]


@dataclass(frozen=True)
class Budget:
    """Limits of one solve: wall time (s) and (G, T) samples."""

    seconds: float
    samples: int


@dataclass
class Plan:
    """What an engine returns: every variable's value, the verdicts, and the bookkeeping."""

    status: str  # "solved" | "failed"
    engine: str
    values: dict[str, Any] = field(default_factory=dict)
    verdicts: list[dict[str, Any]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    failed_constraint: str | None = None
    reason: str = ""

    def count(self, key: str, k: int = 1) -> None:
        self.counts[key] = self.counts.get(key, 0) + k

    def spend(self, key: str, dt: float) -> None:
        self.seconds[key] = self.seconds.get(key, 0.0) + dt


def _toposort(loaded: LoadedTask) -> list[str]:
    deps = {v.name: list(v.depends_on) for v in loaded.task.skeleton.variables}
    order: list[str] = []
    seen: set[str] = set()

    def visit(n: str) -> None:
        if n in seen:
            return
        seen.add(n)
        for d in deps[n]:
            visit(d)
        order.append(n)

    for v in loaded.task.skeleton.variables:  # skeleton order among independent variables
        visit(v.name)
    return order


def compile_task(loaded: LoadedTask, world: World, level: str | None = None) -> Problem:
    """The constraint graph of ``loaded`` in ``world`` at wrench ``level`` (default: the
    task's default level)."""
    level = level or loaded.task.wrench.default
    if level not in loaded.task.wrench.levels:
        raise ToolUseError(f"unknown wrench level {level!r}; valid: "
                           f"{', '.join(loaded.task.wrench.levels)}")
    by_name = {v.name: v for v in loaded.task.skeleton.variables}
    nodes = []
    for name in _toposort(loaded):
        v = by_name[name]
        nodes.append(Node(name=name, kind=v.kind, depends_on=tuple(v.depends_on),
                          constraints=tuple(v.constraints), start=v.from_, end=v.to,
                          allowed=tuple(stage_contacts(loaded, name))))  # type: ignore[arg-type]
    ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    return Problem(loaded, world, nodes, ik, level)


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


__all__ += ["as_jsonable"]
