"""The shape of a constraint, and how one is evaluated on an assignment.

A constraint is an object with ``name``, ``guards`` (the variable kinds whose skeleton entry
may list it), ``reads`` (the kinds of the variables whose values it needs; ``"self"`` is the
variable it guards), ``plans`` (it plans a motion: the thesis's engine defers it, §6.5),
``planned`` (the planner of the variable it guards keeps only what it accepts, through the
filters below, so the engine records it as holding when the value is drawn and only the
re-check runs it; an optional ``enforced_by_planner(problem) -> bool`` says where those
filters are only a necessary condition, so the engine checks the drawn value after all:
:func:`enforced_by_planner`), ``description`` and

    ``check(problem, assignment, variable, rng) -> Verdict``

for the variable named ``variable`` of the assignment. It is checked once every variable it
reads is assigned. Built-in constraints take every attribute but ``check`` from the spec
vocabulary (:mod:`tooluse.spec.vocabulary`); the constraints of other packages come in
through the ``tooluse.constraints`` entry-point group (:mod:`tooluse.constraints.registry`,
which gives one that does not set ``plans``, ``planned`` or ``description`` False, False
and "").

:func:`evaluate` is the one way engines and the re-check run a constraint: it draws the
check's randomness from a stream seeded by the values it reads (so the verdict is a function
of those values, whatever the order of evaluation), memoises the verdict by them, and records
the wall time and the machine-independent work of the check.

Constraints on the action can also shape its planning: ``vertex_filter`` returns a function
``(q, i) -> reason`` ("" when configuration ``q`` is acceptable at waypoint ``i``) and
``edge_filter`` a function ``(q_a, q_b, i) -> reason`` for the motion from waypoint ``i`` to
``i + 1``; the path follower keeps only what they accept, so the check afterwards holds.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from tooluse.constraints.verdict import Verdict
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.seeds import content_key, content_rng
from tooluse.model.values import Grasp, JointPath, ToolPose
from tooluse.spec.vocabulary import BUILTIN_CONSTRAINTS

__all__ = ["Builtin", "Constraint", "EdgeFilter", "VertexFilter", "enforced", "evaluate",
           "read_names", "ready", "value_key"]

VertexFilter = Callable[[np.ndarray, int], str]
EdgeFilter = Callable[[np.ndarray, np.ndarray, int], str]


@runtime_checkable
class Constraint(Protocol):
    """What the registry holds, built-in or from another package."""

    name: str
    guards: tuple[str, ...]
    reads: tuple[str, ...]
    plans: bool
    planned: bool
    description: str

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict: ...


class Builtin:
    """Base of the built-in constraints: ``name`` picks the attributes from the vocabulary."""

    name: ClassVar[str]
    guards: ClassVar[tuple[str, ...]]
    reads: ClassVar[tuple[str, ...]]
    plans: ClassVar[bool]
    planned: ClassVar[bool]
    description: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        info = BUILTIN_CONSTRAINTS[cls.name]
        cls.guards, cls.reads, cls.plans = info.guards, info.reads, info.plans
        cls.planned, cls.description = info.planned, info.description

    def check(self, problem: Problem, assignment: Assignment, variable: str,
              rng: np.random.Generator) -> Verdict:  # pragma: no cover - abstract
        raise NotImplementedError


def enforced_by_planner(constraint: Constraint, problem: Problem) -> bool:
    """Whether the planner of the variable ``constraint`` guards enforces it whole in
    ``problem`` (its ``planned``, unless the constraint's ``enforced_by_planner(problem)``
    says that in this problem the planner's filters are only a necessary condition, so the
    engine must check the value it draws)."""
    own = getattr(constraint, "enforced_by_planner", None)
    return bool(constraint.planned) and (own is None or bool(own(problem) if callable(own)
                                                             else own))


def read_names(constraint: Constraint, problem: Problem, variable: str) -> tuple[str, ...]:
    """The variables ``constraint`` reads when it guards ``variable``, by name."""
    graph = problem.graph
    return tuple(variable if k == "self" else graph.the(k).name for k in constraint.reads)


def ready(constraint: Constraint, problem: Problem, assignment: Assignment,
          variable: str) -> bool:
    """Whether every variable ``constraint`` reads is assigned."""
    return all(n in assignment for n in read_names(constraint, problem, variable))


def value_key(value: Any) -> bytes:
    """The content key of a variable's value (grasp, tool pose, joint path, or anything with
    a ``key``)."""
    if isinstance(value, Grasp | ToolPose):
        return value.key
    if isinstance(value, JointPath):
        return content_key("path", value.q, tuple(
            (s.kind, s.start, s.end, s.held, s.allowed, s.label) for s in value.segments))
    key = getattr(value, "key", None)
    if isinstance(key, bytes):
        return key
    raise TypeError(f"cannot key a value of type {type(value).__name__}")


def _memo_key(problem: Problem, c: Constraint, assignment: Assignment, variable: str,
              name: str) -> tuple[object, ...]:
    keys = tuple(value_key(assignment[n]) for n in read_names(c, problem, variable))
    return ("verdict", name, keys, problem.level)


def enforced(problem: Problem, constraints: dict[str, Constraint], assignment: Assignment,
             variable: str, name: str, detail: dict[str, Any]) -> None:
    """Record that the planner of ``variable`` enforced constraint ``name`` on its value (one
    with ``planned = True``, whose filters or spaces the planner used, so its check holds by
    construction): :func:`evaluate` then returns this verdict without checking. The
    re-check, with a memo of its own, checks it."""
    c = constraints[name]
    assignment.memo[_memo_key(problem, c, assignment, variable, name)] = Verdict(
        name, True, "", {"enforced_while_planning": True, **detail})


def evaluate(problem: Problem, constraints: dict[str, Constraint], assignment: Assignment,
             variable: str, name: str) -> tuple[Verdict, bool]:
    """Check constraint ``name`` on the variable ``variable`` of ``assignment``: the verdict,
    and whether it was computed now (False: memoised).

    The check draws from a stream seeded by the constraint's name and the values it reads,
    and its verdict is memoised by them (a constraint listed on two variables that reads the
    same values is checked once). ``seconds`` and ``work`` are set here."""
    c = constraints[name]
    memo_key = _memo_key(problem, c, assignment, variable, name)
    found = assignment.memo.get(memo_key)
    if found is not None:
        return found, False
    meter = problem.world.meter
    work0, t0 = meter.units(), time.perf_counter()
    verdict = c.check(problem, assignment, variable, content_rng(*memo_key))
    seconds, work = time.perf_counter() - t0, meter.units() - work0
    verdict = Verdict(name, verdict.ok, verdict.reason, verdict.detail, seconds, work)
    assignment.memo[memo_key] = verdict
    return verdict, True
