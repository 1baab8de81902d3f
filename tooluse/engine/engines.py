"""Engines that solve a compiled task, behind one protocol and a registry.

Built-in engines:

- ``rejection``: the thesis baseline (§6.5). Sample (G, T); check C0, C1, C2; plan xi_a; then
  check C3 and plan the collision-free paths; on any failure resample both.
- ``adaptive``: C0-C2 in the order of measured cost per rejection, read from one IK table per
  (G, T) that xi_a reuses; a (G, T) whose table has a waypoint without a torque-feasible,
  collision-free solution is dropped before the layered graph is built; C3 and xi_a ordered
  likewise. See :class:`AdaptiveEngine`.

Other packages add engines through the ``tooluse.engines`` entry-point group: an entry point
names a class (or factory) taking no arguments whose instances have ``name`` and
``solve(problem, budget, rng) -> Plan``.
"""

from __future__ import annotations

import inspect
import time
from collections import Counter
from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any, Protocol

import numpy as np

from tooluse.constraints.action import ActionProblem
from tooluse.constraints.feasibility import c1_kinematic, c2_force
from tooluse.constraints.reachability import c3_reachable
from tooluse.constraints.stability import c0_stable
from tooluse.constraints.table import WaypointTable, c1_from_table, c2_from_table
from tooluse.constraints.verdict import Verdict
from tooluse.engine.action import follow_action
from tooluse.engine.connect import plan_path
from tooluse.engine.problem import Budget, Node, Plan, Problem
from tooluse.engine.samplers import Grasp, sample_grasp, sample_tool_start
from tooluse.errors import ToolUseError

__all__ = ["ENTRY_POINT_GROUP", "AdaptiveEngine", "Engine", "RejectionEngine", "engines",
           "make_engine"]

ENTRY_POINT_GROUP = "tooluse.engines"


class Engine(Protocol):
    """Solves a :class:`Problem` within a :class:`Budget`, drawing randomness from ``rng``."""

    name: str

    def solve(self, problem: Problem, budget: Budget, rng: np.random.Generator) -> Plan: ...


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
    engine's constructor as numbers, or as text when they do not parse as one; e.g.
    ``adaptive:t_retries=4``). A ToolUseError lists the valid names, or the options the engine
    takes, otherwise."""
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


class _Run:
    """Shared bookkeeping of one solve: the plan under construction, the budget, failures."""

    def __init__(self, name: str, problem: Problem, budget: Budget) -> None:
        self.problem = problem
        self.budget = budget
        self.plan = Plan(status="failed", engine=name)
        self.t0 = time.perf_counter()
        self.failures: Counter[str] = Counter()

    def time_left(self) -> bool:
        return (time.perf_counter() - self.t0 < self.budget.seconds
                and self.plan.counts.get("samples", 0) < self.budget.samples)

    def verdict(self, v: Verdict, category: str) -> bool:
        self.plan.spend(category, v.seconds)
        self.plan.count(f"{v.constraint}_checks")
        if not v.ok:
            self.failures[v.constraint] += 1
        return v.ok

    def fail(self) -> Plan:
        plan = self.plan
        plan.spend("total", time.perf_counter() - self.t0)
        worst, n = (self.failures.most_common(1)[0] if self.failures else ("budget", 0))
        plan.failed_constraint = worst
        tried = plan.counts.get("samples", 0)
        summary = ", ".join(f"{k}: {v}" for k, v in self.failures.most_common())
        plan.reason = (f"no plan within {self.budget.seconds:g} s / {self.budget.samples} "
                       f"samples: {tried} (G, T) samples; failures {summary or 'none'}; "
                       f"{worst} failed most ({n})")
        return plan

    def succeed(self, values: dict[str, Any], verdicts: list[Verdict]) -> Plan:
        plan = self.plan
        plan.status = "solved"
        plan.values = values
        plan.verdicts = [{"constraint": v.constraint, "ok": v.ok, "reason": v.reason,
                          "detail": v.detail, "seconds": v.seconds} for v in verdicts]
        plan.spend("total", time.perf_counter() - self.t0)
        return plan


def _action(run: _Run, action: ActionProblem, rng: np.random.Generator,
            table: WaypointTable | None = None) -> dict[str, Any] | None:
    """Plan xi_a for the (G, T) of ``action`` (with that pair's IK ``table`` when given); the
    values it adds, or None."""
    p = run.problem
    t = time.perf_counter()
    result = follow_action(p.world, action, rng, table=table, ik=p.ik)
    p.world.place_tool(p.world.T_world_tool_rest)
    dt = time.perf_counter() - t
    run.plan.spend("xi_a", dt)
    run.plan.count("xi_a_attempts")
    if not result.ok:
        run.failures["xi_a"] += 1
        return None
    return {"action": action, "xi_a": result.path, "xi_a_seconds": dt,
            "xi_a_frechet_m": result.frechet_m,
            "xi_a_layers": [layer.kept for layer in result.layers]}


def _paths(run: _Run, values: dict[str, Any], rng: np.random.Generator,
           transit_cache: dict[str, Any] | None = None, reuse: bool = False) -> bool:
    """Plan every transit/transfer node in dependency order into ``values``.

    With ``reuse``, a node is first tried along the free part of an earlier path of the same
    kind that shares one of its end configurations (xi_p along xi_m reversed, say), BiRRT
    only when that chain collides."""
    p = run.problem
    planned: list[tuple[Node, np.ndarray]] = []
    for node in p.paths():
        if (transit_cache is not None and node.kind == "transit" and node.start == "start"
                and node.end == "grasp" and transit_cache.get("transit_path") is not None):
            values[node.name] = np.vstack([transit_cache["transit_path"],
                                           transit_cache["approach_path"][1:]])
            values[f"{node.name}_seconds"] = transit_cache.get("seconds", 0.0)  # planned by C3
            continue
        hint = _hint(node, planned) if reuse else None
        r = plan_path(p, node, values, rng, hint=hint)
        run.plan.spend("paths", r.seconds)
        run.plan.count("path_attempts")
        if r.reused:
            run.plan.count("paths_reused")
        if not r.ok:
            run.failures[node.name] += 1
            return False
        values[node.name] = r.path
        values[f"{node.name}_seconds"] = r.seconds
        if r.free is not None:
            planned.append((node, r.free))
    return True


def _hint(node: Node, planned: list[tuple[Node, np.ndarray]]) -> np.ndarray | None:
    """The free part of a planned path of ``node``'s kind sharing an end configuration with
    it, oriented from ``node``'s start side to its end side; None when there is none."""
    for other, free in planned:
        if other.kind != node.kind:
            continue
        if other.start == node.start or other.end == node.end:
            return free
        if other.start == node.end or other.end == node.start:
            return free[::-1]
    return None


def _checks_for(problem: Problem) -> list[str]:
    grasp = problem.node("grasp")
    tool = problem.node("tool_pose")
    names = [*(grasp.constraints if grasp else ()), *(tool.constraints if tool else ())]
    return [c for c in ("C0", "C1", "C2") if c in names]


_CHECK_STREAM = {"C0": 0, "C1": 1, "C2": 2}


def _check(name: str, problem: Problem, action: ActionProblem, sample_seed: int) -> Verdict:
    """Run check ``name`` with its own stream of the sample's seed, so the order in which an
    engine runs the checks changes no result."""
    rng = np.random.default_rng([sample_seed, _CHECK_STREAM[name]])
    w = problem.world
    if name == "C0":
        return c0_stable(problem.loaded, action)
    if name == "C1":
        return c1_kinematic(w, action, problem.ik, rng)
    return c2_force(w, action, problem.ik, rng,
                    include_gravity=problem.loaded.task.planner.include_arm_gravity)


class RejectionEngine:
    """The thesis's rejection sampling with backtracking (§6.5)."""

    name = "rejection"

    def solve(self, problem: Problem, budget: Budget, rng: np.random.Generator) -> Plan:
        run = _Run(self.name, problem, budget)
        loaded = problem.loaded
        checks = _checks_for(problem)
        q_start = np.asarray(loaded.robot.start_configuration, dtype=float)
        while run.time_left():
            t = time.perf_counter()
            grasp, T = sample_grasp(loaded, rng), sample_tool_start(loaded, rng)
            run.plan.count("samples")
            action = ActionProblem(loaded, grasp.T_ee_tool, T, problem.level)
            run.plan.spend("sampling", time.perf_counter() - t)
            verdicts = _run_checks(run, checks, problem, action, int(rng.integers(2**63)))
            if verdicts is None:
                continue
            values = _action(run, action, rng)
            if values is None:
                continue
            c3, info = c3_reachable(problem.world, loaded, grasp, problem.ik, rng)
            if not run.verdict(c3, "paths"):
                continue
            info = {**info, "seconds": c3.seconds}
            values.update({"G": grasp, "T": T, "q_start": q_start, "q_grasp": info["q_grasp"]})
            if _paths(run, values, rng, info):
                return run.succeed(values, [*verdicts, c3])
        return run.fail()


def _run_checks(run: _Run, order: list[str], problem: Problem, action: ActionProblem,
                sample_seed: int) -> list[Verdict] | None:
    """Check ``order`` in turn, stopping at the first failure (None)."""
    out = []
    for c in order:
        v = _check(c, problem, action, sample_seed)
        out.append(v)
        if not run.verdict(v, "sampling"):
            return None
    return out


def _ratio(s: list[float]) -> float:
    """Expected cost per rejection of a check: mean cost / failure probability."""
    return (s[0] / s[2]) / (s[1] / s[2])


def _record(s: list[float], seconds: float, ok: bool) -> None:
    s[0] += seconds
    s[1] += 0 if ok else 1
    s[2] += 1


class AdaptiveEngine:
    """Fail-fast check order from measured costs; one IK table per (G, T) shared by C1, C2
    and xi_a; a cheap necessary condition of xi_a before the planner runs.

    Per (G, T) sample:

    1. C0-C2 in ascending measured cost per rejection (mean cost / failure rate, the order
       that minimises ``E = cost + p E_rest``). C1 and C2 read one
       :class:`~tooluse.constraints.table.WaypointTable`: each waypoint's IK is solved once,
       with the torque ratio of every solution.
    2. Every waypoint must keep a torque-feasible, collision-free solution in the table
       (tool held, the action stage's contacts allowed); a waypoint without one fails the
       sample before the layered graph is built (an ``xi_a`` failure, counted in
       ``xi_a_blocked``).
    3. C3 and xi_a, the cheaper per rejection first; xi_a's layers take the table's free
       solutions as their unseeded half, already filtered.
    4. The collision-free paths, C3's transit path reused for xi_g, and a path tried first
       along an earlier path that shares an end (xi_p along xi_m reversed) before BiRRT.

    ``t_retries`` > 0 keeps a grasp that failed C1, C2 or the xi_a condition for up to that
    many new tool poses (the thesis's "for any of n tool poses"). On the built-in tasks
    (``tooluse bench solve --engines adaptive,adaptive:t_retries=4``, results/
    bench_solve_retries.json) 4 retries drew more samples on every task and had the higher
    median on three of the four (screw_driving the exception), so the default is 0.
    """

    name = "adaptive"

    def __init__(self, t_retries: int = 0) -> None:
        self.t_retries = t_retries

    def solve(self, problem: Problem, budget: Budget, rng: np.random.Generator) -> Plan:
        run = _Run(self.name, problem, budget)
        loaded = problem.loaded
        checks = _checks_for(problem)
        # per check: [total seconds, failures + 1, trials + 2] (a Laplace prior)
        stats = {c: [1e-3, 1.0, 2.0] for c in [*checks, "C3", "xi_a"]}
        q_start = np.asarray(loaded.robot.start_configuration, dtype=float)
        act = problem.node("action")
        allowed = act.allowed if act is not None else ()
        gravity = loaded.task.planner.include_arm_gravity
        while run.time_left():
            grasp = sample_grasp(loaded, rng)
            reach: tuple[Verdict, dict[str, Any] | None] | None = None
            for _ in range(1 + self.t_retries):
                if not run.time_left():
                    break
                t = time.perf_counter()
                T = sample_tool_start(loaded, rng)
                run.plan.count("samples")
                action = ActionProblem(loaded, grasp.T_ee_tool, T, problem.level)
                sample_seed = int(rng.integers(2**63))
                table = WaypointTable(problem.world, action, problem.ik, sample_seed,
                                      include_gravity=gravity, allowed=allowed)
                run.plan.spend("sampling", time.perf_counter() - t)
                verdicts, failed = [], None
                for c in sorted(checks, key=lambda c: _ratio(stats[c])):
                    v = self._check(c, problem, action, table)
                    _record(stats[c], v.seconds, v.ok)
                    verdicts.append(v)
                    if not run.verdict(v, "sampling"):
                        failed = c
                        break
                if failed == "C0":
                    break  # the task wrench is fixed to the part: a new grasp, not a new T
                if failed:
                    continue
                t = time.perf_counter()
                blocked = table.first_blocked()
                run.plan.spend("xi_a", time.perf_counter() - t)
                if blocked is not None:
                    run.failures["xi_a"] += 1
                    run.plan.count("xi_a_blocked")
                    continue
                # C3 (once per grasp) and xi_a: the cheaper per rejection goes first. Each
                # draws from its own stream of the sample's seed, so the order (which follows
                # measured times) changes no result.
                streams = {k: np.random.default_rng([sample_seed, i])
                           for i, k in enumerate(("C3", "xi_a", "paths"), start=len(_CHECK_STREAM))}
                if reach is None and _ratio(stats["C3"]) < _ratio(stats["xi_a"]):
                    reach = self._reach(run, problem, grasp, streams["C3"], stats)
                    if not reach[0].ok:
                        break
                t = time.perf_counter()
                values = _action(run, action, streams["xi_a"], table)
                _record(stats["xi_a"], time.perf_counter() - t, values is not None)
                if values is None:
                    continue
                if reach is None:
                    reach = self._reach(run, problem, grasp, streams["C3"], stats)
                    if not reach[0].ok:
                        break
                info = {**reach[1], "seconds": reach[0].seconds}
                values.update({"G": grasp, "T": T, "q_start": q_start,
                               "q_grasp": info["q_grasp"]})
                if _paths(run, values, streams["paths"], info, reuse=True):
                    return run.succeed(values, [*verdicts, reach[0]])
        return run.fail()

    @staticmethod
    def _check(name: str, problem: Problem, action: ActionProblem,
               table: WaypointTable) -> Verdict:
        if name == "C0":
            return c0_stable(problem.loaded, action)
        return c1_from_table(table) if name == "C1" else c2_from_table(table)

    @staticmethod
    def _reach(run: _Run, problem: Problem, grasp: Grasp, rng: np.random.Generator,
               stats: dict[str, list[float]]) -> tuple[Verdict, dict[str, Any] | None]:
        reach = c3_reachable(problem.world, problem.loaded, grasp, problem.ik, rng)
        _record(stats["C3"], reach[0].seconds, reach[0].ok)
        run.verdict(reach[0], "paths")
        return reach
