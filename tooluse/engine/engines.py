"""Engines that solve a compiled task, behind one protocol and a registry.

Both built-in engines walk the skeleton's graph with a :class:`~tooluse.engine.search.Search`:
variables in the graph's order, each drawn by the sampler of its kind, each constraint checked
once what it reads is assigned. They differ in what they do on a failure and in what they
reuse:

- ``rejection``, the thesis's baseline (§6.5): sample a grasp; draw its tool poses until one
  passes the checks that read it (C0-C2: "for up to n_tool_poses samples of T", §6.1); plan
  the action; then the checks that plan motions (C3, deferred to here as the thesis does) and
  the paths. Any other failure starts again from a new grasp.
- ``adaptive``: conflict-directed backjumping over the same graph: a failure goes back to the
  latest variable it depends on that has values left (a failed action or path tries the next
  tool pose; a failed C3, a new grasp), keeping what does not depend on the change. At each
  point the checks run in ascending learned work per rejection (mean work / failure rate,
  the order minimising ``E = cost + p E_rest``), from work counted in machine-independent
  units (:class:`~tooluse.world.meter.Meter`), never from the clock; C3 goes before or after
  the action by the same measure. The action is planned with the (G, T) pair's IK table (the
  layers' unseeded half from it, and a waypoint with no solution passing the action's filters
  fails the pair before the layered graph is built); a path is first tried along an earlier
  one that shares an end (xi_p along xi_m reversed) before BiRRT.

Other packages add engines through the ``tooluse.engines`` entry-point group: an entry point
names a class (or factory) taking no arguments whose instances have ``name`` and
``solve(compiled, budget, rng) -> Plan``.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator
from importlib.metadata import entry_points
from typing import Any, Protocol

import numpy as np

from tooluse.engine.action import Drawn
from tooluse.engine.compile import Budget, Compiled, Plan
from tooluse.engine.search import Check, Search
from tooluse.errors import ToolUseError
from tooluse.model.assignment import Assignment
from tooluse.model.graph import VariableNode
from tooluse.model.values import JointPath

__all__ = ["ENTRY_POINT_GROUP", "AdaptiveEngine", "Engine", "RejectionEngine", "engines",
           "make_engine"]

ENTRY_POINT_GROUP = "tooluse.engines"


class Engine(Protocol):
    """Solves a compiled task within a :class:`Budget`, drawing randomness from ``rng``."""

    name: str

    def solve(self, compiled: Compiled, budget: Budget, rng: np.random.Generator) -> Plan: ...


def engines() -> dict[str, Callable[[], Engine]]:
    """Every engine factory by name: the built-ins and the ``tooluse.engines`` entry points."""
    found: dict[str, Callable[[], Engine]] = {"rejection": RejectionEngine,
                                               "adaptive": AdaptiveEngine}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name not in found:
            found[ep.name] = ep.load()
    return found


def make_engine(spec: str) -> Engine:
    """The engine ``spec`` names: ``name`` or ``name:option=value:...`` (options go to the
    engine's constructor as numbers, or as text when they do not parse as one). A
    ToolUseError lists the valid names, or the options the engine takes, otherwise."""
    name, *parts = spec.split(":")
    known = engines()
    if name not in known:
        raise ToolUseError(f"unknown engine {name!r}; valid: {', '.join(sorted(known))}")
    factory = known[name]
    try:
        takes = list(inspect.signature(factory).parameters)
    except (TypeError, ValueError):  # a builtin or C factory: no options to check
        takes = []
    options: dict[str, Any] = {}
    for part in parts:
        key, eq, text = part.partition("=")
        if not eq or key not in takes:
            raise ToolUseError(f"engine {spec!r}: expected name:option=value with option one "
                               f"of ({', '.join(takes) or 'none'}), got {part!r}")
        options[key] = _number(text)
    return factory(**options)


def _number(text: str) -> int | float | str:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _run(search: Search, checks: list[Check], a: Assignment) -> Check | None:
    """Run ``checks`` on ``a`` in turn; the first that fails, or None."""
    for c in checks:
        if not search.check(a, c).ok:
            return c
    return None


class RejectionEngine:
    """The thesis's rejection sampling with backtracking (§6.5)."""

    name = "rejection"

    def solve(self, compiled: Compiled, budget: Budget, rng: np.random.Generator) -> Plan:
        s = Search(self.name, compiled, budget, rng)
        at: dict[int, list[Check]] = {i: [] for i in range(len(s.graph))}
        for c in s.checks:  # skeleton order; motion-planning checks after the action (§6.5)
            at[max(c.point, s.action_index) if c.plans else c.point].append(c)

        def attempt() -> Assignment | None:
            a, seed = s.root()
            return self._walk(s, a, seed, at)

        return s.run(attempt)

    @staticmethod
    def _walk(s: Search, a: Assignment, seed: int,
              at: dict[int, list[Check]]) -> Assignment | None:
        for i, node in enumerate(s.graph.order):
            if node.kind == "grasp":
                if _run(s, at[i], a) is not None:
                    return None
            elif node.kind == "tool_pose":
                for T in s.tool_poses(seed):
                    b = a.assign(node.name, T)
                    if _run(s, at[i], b) is None:
                        a = b
                        break
                else:
                    return None
            else:
                d = s.draw(a, node)
                if d.value is None:
                    return None
                a = a.assign(node.name, d.value)
                if _run(s, at[i], a) is not None:
                    return None
        return a


class _Stats:
    """Work and failures per check or draw, learned during a solve (Laplace prior: one
    failure in two trials at 1 unit)."""

    def __init__(self) -> None:
        self.table: dict[str, list[float]] = {}

    def record(self, key: str, work: float, ok: bool) -> None:
        s = self.table.setdefault(key, [1.0, 1.0, 2.0])
        s[0] += work
        s[1] += 0.0 if ok else 1.0
        s[2] += 1.0

    def ratio(self, key: str) -> float:
        """Expected work per rejection: total work / failures."""
        s = self.table.get(key, [1.0, 1.0, 2.0])
        return s[0] / s[1]


class AdaptiveEngine:
    """Conflict-directed backjumping over the graph, checks ordered by learned work per
    rejection, the IK table shared by C1, C2 and the action, paths along earlier ones.

    ``retries``: how many more values a variable may take after a failure further on came
    back to it (its own checks failing do not count: a tool pose still gets its
    ``n_tool_poses`` candidates for C0-C2). 0 gives the variable up at once; the default
    was chosen by ``tooluse bench solve --engines adaptive,adaptive:retries=2`` (see the
    README)."""

    name = "adaptive"

    def __init__(self, retries: int = 0) -> None:
        if not isinstance(retries, int) or retries < 0:
            raise ToolUseError(f"adaptive: retries: expected an integer >= 0, got {retries!r}")
        self.retries = retries

    def solve(self, compiled: Compiled, budget: Budget, rng: np.random.Generator) -> Plan:
        s = Search(self.name, compiled, budget, rng)
        stats = _Stats()
        s.learn = lambda c, v: stats.record(c.constraint, v.work, v.ok)

        def attempt() -> Assignment | None:
            a, seed = s.root()
            at, early = self._placement(s, stats)
            r = self._dfs(s, stats, at, early, 0, a, seed)
            return r if isinstance(r, Assignment) else None

        return s.run(attempt)

    @staticmethod
    def _placement(s: Search, stats: _Stats) -> tuple[dict[int, list[Check]], list[Check]]:
        """Checks by the point they run at, and those that run within the action's step.

        A check runs at its own point, but one that plans motions (C3) and whose point
        precedes the action runs within the action's step (after the cheap test on the IK
        table, before the layered graph) when it costs less per rejection than drawing the
        action, else right after the action."""
        at: dict[int, list[Check]] = {i: [] for i in range(len(s.graph))}
        early: list[Check] = []
        draw = stats.ratio("draw:action")
        for c in s.checks:
            if c.plans and c.point < s.action_index:
                if stats.ratio(c.constraint) <= draw:
                    early.append(c)
                else:
                    at[s.action_index].append(c)
            else:
                at[c.point].append(c)
        return at, early

    def _values(self, s: Search, stats: _Stats, node: VariableNode, a: Assignment,
                seed: int, early: list[Check]) -> Iterator[Any]:
        """The values ``node`` may take in ``a``: the root's grasp, the grasp's tool poses,
        or one drawn action or path (a :class:`Drawn` that may have failed); for the action,
        the blame of an ``early`` check that failed instead."""
        if node.kind == "grasp":
            yield a[node.name]
        elif node.kind == "tool_pose":
            yield from s.tool_poses(seed)
        elif node.kind == "action":
            blocked = s.blocked(a, node)
            if blocked is not None:
                yield blocked
                return
            failed = _run(s, sorted(early, key=lambda c: (stats.ratio(c.constraint), c.rank)),
                          a)
            if failed is not None:
                yield frozenset(failed.reads | {failed.variable})
                return
            meter = s.problem.world.meter
            work0 = meter.units()
            d = s.draw(a, node, table=True)
            stats.record("draw:action", meter.units() - work0, d.ok)
            yield d
        else:
            yield s.draw(a, node, hint=self._hint(s, node, a))

    @staticmethod
    def _hint(s: Search, node: VariableNode, a: Assignment) -> np.ndarray | None:
        """The free part of an assigned path of ``node``'s kind sharing an end configuration
        with it, oriented from ``node``'s start side to its end side; None when there is
        none."""
        for other in s.graph.paths():
            if other.kind != node.kind or other.name not in a or other.name == node.name:
                continue
            path: JointPath = a[other.name]
            free = next((path.stretch(g) for g in path.segments if g.kind == "free"), None)
            if free is None:
                continue
            if other.start == node.start or other.end == node.end:
                return free
            if other.start == node.end or other.end == node.start:
                return free[::-1]
        return None

    def _dfs(self, s: Search, stats: _Stats, at: dict[int, list[Check]], early: list[Check],
             i: int, a: Assignment, seed: int) -> Assignment | frozenset[str]:
        """Assign the variables from index ``i`` on; a complete assignment, or the conflict
        set (the variables a failure blames) to jump back to."""
        order = s.graph.order
        if i == len(order):
            return a
        node = order[i]
        conflicts: set[str] = set()
        checks = sorted(at[i], key=lambda c: (stats.ratio(c.constraint), c.rank))
        downstream = 0  # failures after this variable that came back to it
        for value in self._values(s, stats, node, a, seed, early):
            if isinstance(value, frozenset):  # an early check failed: what it blames
                if node.name not in value:
                    return value
                conflicts |= value - {node.name}
                continue
            if isinstance(value, Drawn):
                if value.value is None:
                    conflicts |= node.ancestors
                    continue
                value = value.value
            b = a.assign(node.name, value)
            failed = _run(s, checks, b)
            if failed is not None:
                blame = failed.reads | {failed.variable}
                if node.name not in blame:
                    return frozenset(blame)
                conflicts |= blame - {node.name}
                continue
            r = self._dfs(s, stats, at, early, i + 1, b, seed)
            if isinstance(r, Assignment):
                return r
            if node.name not in r:
                return r
            conflicts |= r - {node.name}
            downstream += 1
            if downstream > self.retries:  # give the variable up (a restart beats a deep retry)
                break
        return frozenset(conflicts)
