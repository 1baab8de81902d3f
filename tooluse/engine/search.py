"""What both engines share: walking the graph, drawing variables, checking constraints.

A :class:`Search` is one solve. It draws each variable by the sampler of its kind:

- the grasp G from the grasp set, one per *root sample* (its seed from the engine's rng);
- the tool pose T: up to ``n_tool_poses`` candidates per grasp, from the root's seed (thesis
  §6.1: a constraint that reads T holds for the grasp when it holds for one of them);
- the action: force-aware path following (:mod:`tooluse.engine.action`);
- transit and transfer paths: straight motions and BiRRT (:mod:`tooluse.engine.connect`);

and checks every constraint the skeleton lists as soon as every variable it reads is assigned
(:class:`Check`; its *point* is the latest of those in the graph's order). Everything drawn
after the root's seed is seeded by content (:mod:`tooluse.model.seeds`), so no result depends
on the order in which an engine runs its steps. Counts are of what was computed: a verdict or
a plan found in the memo costs nothing and is not counted again.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from tooluse.constraints.base import enforced, enforced_by_planner, evaluate, read_names
from tooluse.constraints.table import ik_table
from tooluse.constraints.verdict import Verdict
from tooluse.engine.action import Drawn, blocked_waypoint, follow_action
from tooluse.engine.compile import Budget, Compiled, Plan
from tooluse.engine.connect import plan_path
from tooluse.model.assignment import Assignment
from tooluse.model.graph import VariableNode
from tooluse.model.samplers import sample_grasp, sample_tool_start
from tooluse.model.seeds import content_rng
from tooluse.model.values import ToolPose
from tooluse.world.meter import OutOfTime

__all__ = ["CATEGORY", "Check", "Search"]

CATEGORY = {"grasp": "sampling", "tool_pose": "sampling", "action": "action",
            "transit": "paths", "transfer": "paths"}
"""Where time goes, by the kind of the variable drawn or checked (thesis Fig. 6.7: (G, T)
rejection sampling, xi_a, the collision-free paths); checks that plan motions (C3) count as
paths."""

_GRASP_STREAM, _TOOL_POSE_STREAM = 0, 1


@dataclass(frozen=True)
class Check:
    """Constraint ``constraint`` as the entry of variable ``variable`` lists it: the variables
    it reads and its point (index in the graph's order where they are all assigned)."""

    variable: str
    constraint: str
    reads: frozenset[str]
    plans: bool
    planned: bool  # the planner of ``variable`` enforces it: recorded as holding when drawn
    point: int
    rank: int  # position among all checks, in skeleton order (a tie-breaker that is no name)


class Search:
    """One solve of ``compiled`` within ``budget``: the bookkeeping and the steps engines use."""

    def __init__(self, engine: str, compiled: Compiled, budget: Budget,
                 rng: np.random.Generator) -> None:
        self.problem, self.constraints = compiled.problem, compiled.constraints
        self.graph = self.problem.graph
        self.budget = budget
        self.rng = rng
        self.plan = Plan(status="failed", engine=engine)
        self.memo: dict[object, object] = {}
        self.t0 = time.perf_counter()
        self.checks: list[Check] = []
        for node in self.graph:
            for name in node.constraints:
                c = self.constraints[name]
                reads = frozenset(read_names(c, self.problem, node.name))
                point = max(self.graph.position(n) for n in reads | {node.name})
                self.checks.append(Check(node.name, name, reads, bool(c.plans),
                                         enforced_by_planner(c, self.problem), point,
                                         len(self.checks)))
        self.action_index = self.graph.position(self.graph.the("action").name)
        self.learn: Callable[[Check, Verdict], None] | None = None
        """Called with every verdict computed (not those found in the memo)."""
        self.frontier: Counter[tuple[int, str]] = Counter()
        """Failures by (how far the assignment had got: the graph position of its last
        assigned variable or of the variable being drawn, constraint or variable name)."""
        self.why: dict[str, str] = {}
        """The reason of the latest failed draw of each variable."""

    # -- budget ---------------------------------------------------------------------------

    def time_left(self) -> bool:
        """Whether the budget allows another (G, T) sample."""
        return (time.perf_counter() - self.t0 < self.budget.seconds
                and self.plan.counts.get("samples", 0) < self.budget.samples)

    # -- drawing --------------------------------------------------------------------------

    def root(self) -> tuple[Assignment, int]:
        """A new root sample: its seed and an assignment holding its grasp."""
        t = time.perf_counter()
        seed = int(self.rng.integers(2**63))
        grasp = sample_grasp(self.problem.loaded, np.random.default_rng([seed, _GRASP_STREAM]))
        self.plan.count("grasps")
        self.plan.spend("sampling", time.perf_counter() - t)
        a = Assignment(self.graph, memo=self.memo)
        return a.assign(self.graph.the("grasp").name, grasp), seed

    def tool_poses(self, seed: int) -> Iterator[ToolPose]:
        """Up to ``n_tool_poses`` tool poses for the root ``seed``, while the budget lasts;
        each counts as one (G, T) sample."""
        loaded = self.problem.loaded
        for i in range(self.problem.params.n_tool_poses):
            if not self.time_left():
                return
            t = time.perf_counter()
            T = sample_tool_start(loaded, np.random.default_rng([seed, _TOOL_POSE_STREAM, i]))
            self.plan.count("samples")
            self.plan.spend("sampling", time.perf_counter() - t)
            yield ToolPose(T, i)

    def blocked(self, a: Assignment, node: VariableNode) -> Drawn | None:
        """The failed draw of the action ``node`` when a waypoint has no IK solution in the
        pair's table that passes its filters (counted under the variable's name, with
        ``<name>_blocked``), else None."""
        t = time.perf_counter()
        why = blocked_waypoint(self.problem, self.constraints, a, node.name,
                               ik_table(self.problem, a))
        self.plan.spend(CATEGORY[node.kind], time.perf_counter() - t)
        if not why:
            return None
        self.plan.count(f"{node.name}_draws")
        self.plan.count(f"{node.name}_blocked")
        self._failed(a, node.name, node.name, f"no path can exist: {why}")
        return Drawn(None, why, blocked=True)

    def draw(self, a: Assignment, node: VariableNode, *, table: bool = False,
             hint: np.ndarray | None = None) -> Drawn:
        """Draw the action or path ``node`` for ``a`` (the action with the pair's IK
        ``table`` when asked; a path along ``hint`` when it can). A failure is counted under
        the variable's name."""
        p = self.problem
        t = time.perf_counter()
        if node.kind == "action":
            rng = content_rng("action", a.grasp.key, a.tool_pose.key)
            d = follow_action(p, self.constraints, a, node.name, rng,
                              ik_table(p, a) if table else None)
        else:
            d = plan_path(p, a, node.name, hint=hint)
        self.plan.spend(CATEGORY[node.kind], time.perf_counter() - t)
        self.plan.count(f"{node.name}_draws")
        if d.reused:
            self.plan.count("paths_reused")
        if not d.ok:
            what = "path following" if node.kind == "action" else "path planning"
            self._failed(a, node.name, node.name, f"{what} found no path: {d.reason}")
        else:
            b = a.assign(node.name, d.value)
            for c in self.checks:
                if c.planned and c.variable == node.name:
                    enforced(p, self.constraints, b, node.name, c.constraint, {})
        return d

    # -- checking -------------------------------------------------------------------------

    def check(self, a: Assignment, check: Check) -> Verdict:
        """The verdict of ``check`` on ``a`` (counted and timed when computed now)."""
        v, fresh = evaluate(self.problem, self.constraints, a, check.variable,
                            check.constraint)
        if fresh:
            kind = "paths" if check.plans else CATEGORY[self.graph.order[check.point].kind]
            self.plan.spend(kind, v.seconds)
            self.plan.count(f"{check.constraint}_checks")
            if not v.ok:
                self._failed(a, check.variable, check.constraint)
            if self.learn is not None:
                self.learn(check, v)
        return v

    def _failed(self, a: Assignment, variable: str, name: str, why: str = "") -> None:
        """Count a failure of ``name`` (a constraint, or the variable ``variable`` whose draw
        failed, for the reason ``why``), at the furthest point the assignment had reached."""
        self.plan.failures[name] += 1
        reached = max((self.graph.position(n) for n in [*a, variable]), default=0)
        self.frontier[(reached, name)] += 1
        if name in self.graph:
            self.why[name] = why

    def _blocked(self) -> tuple[str, str]:
        """What stopped the samples that got furthest, and a line saying it: the constraint
        that failed most there (and the variable it guards), or the variable whose draw
        failed and why."""
        far = max(p for p, _ in self.frontier)
        there = Counter({k: v for (p, k), v in self.frontier.items() if p == far})
        (worst, k), *others = there.most_common()
        times = f"{k} time{'s' * (k != 1)}"
        also = "; also " + ", ".join(f"{c} {m}" for c, m in others) if others else ""
        var = self.graph.order[far].name
        if worst in self.graph:
            at = worst + (f" (the furthest any sample got: {var})" if var != worst else
                          ", the furthest any sample got")
            why = self.why.get(worst, "")
            return worst, (f"blocked at {at}: drawing it failed {times}"
                           + (f" (the last: {why})" if why else "") + also)
        on = ", ".join(sorted({c.variable for c in self.checks if c.constraint == worst}))
        return worst, (f"blocked by {worst} (on {on}) at {var}, the furthest any sample got: "
                       f"it failed there {times}{also}")

    # -- ending ---------------------------------------------------------------------------

    def run(self, attempt: Callable[[], Assignment | None]) -> Plan:
        """Call ``attempt`` (one root sample and the search below it; a complete assignment
        or None) while the budget lasts; the solved or failed plan. The time budget is also a
        deadline inside the queries (:meth:`~tooluse.world.meter.Meter.tick`): a check or a
        path that runs past it ends the search at once, as a failed plan."""
        meter = self.problem.world.meter
        meter.deadline = self.t0 + self.budget.seconds
        try:
            while self.time_left():
                done = attempt()
                if done is not None:
                    meter.deadline = None  # the final verdicts are not cut short
                    return self.succeed(done)
        except OutOfTime:
            self.plan.count("deadline_stops")
        finally:
            meter.deadline = None
        return self.fail()

    def succeed(self, a: Assignment) -> Plan:
        """The solved plan of the complete assignment ``a``."""
        plan = self.plan
        plan.status = "solved"
        plan.assignment = a
        plan.verdicts = [(c.variable, self.check(a, c)) for c in self.checks]
        plan.spend("total", time.perf_counter() - self.t0)
        return plan

    def fail(self) -> Plan:
        """The failed plan: the constraint (or variable) that failed most, and the counts."""
        plan = self.plan
        plan.spend("total", time.perf_counter() - self.t0)
        tried = plan.counts.get("samples", 0)
        budget = "sample" if tried >= self.budget.samples and not plan.counts.get(
            "deadline_stops") else "time"
        summary = ", ".join(f"{k}: {v}" for k, v in plan.failures.most_common())
        worst, blocked = "budget", ""
        if self.frontier:
            worst, line = self._blocked()
            blocked = line + "; "
        plan.failed_constraint = worst
        most, n = plan.failures.most_common(1)[0] if plan.failures else ("budget", 0)
        grasps = plan.counts.get("grasps", 0)
        plan.reason = (f"no plan within {self.budget.seconds:g} s / {self.budget.samples} "
                       f"samples ({budget} budget reached): {tried} (G, T) samples of "
                       f"{grasps} grasp{'' if grasps == 1 else 's'}; {blocked}failures "
                       f"{summary or 'none'}; {most} failed most ({n})")
        return plan
