"""Experiments: named sets of trials, each trial runnable alone.

An :class:`Experiment` lists its trials for a :class:`Selection` (tasks, robot, engines,
planners, solvers, sizes, master seed) as :class:`Draft` s and runs one
:class:`~tooluse.bench.record.TrialSpec` in a :class:`Context` (the worlds of one process,
reused by the trials it runs) to an :class:`Outcome` whose ``result`` is an instance of the
experiment's ``Result`` model (a :class:`~tooluse.bench.record.Result`). Trials draw their
randomness only from ``spec.seed`` (numpy ``SeedSequence`` of the master seed, experiment,
task, variant and index), and never from what an earlier trial of the same process left, so a
trial's record (times aside) is the same run alone (``bench replay``), in any order and on any
number of workers.

Each experiment is one module of :mod:`tooluse.bench` defining ``EXPERIMENT``, paired with one
report module defining ``VIEW``; :mod:`tooluse.bench.catalogue` lists the pairs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from tooluse.bench.record import AnyParams, Params, Result, TrialSpec
from tooluse.engine.compile import Compiled, compile_task
from tooluse.spec import builtin
from tooluse.spec.resolve import LoadedTask, load_task
from tooluse.world.world import World

__all__ = ["Context", "Draft", "Experiment", "Outcome", "Selection", "Sized", "TrialFailed"]


class TrialFailed(Exception):  # noqa: N818 - a trial outcome, raised to leave early
    """What a trial measures did not succeed (status ``failed``): ``reason`` and, when one
    constraint is to blame, ``constraint``; ``result`` what it measured, if anything."""

    def __init__(self, reason: str, constraint: str | None = None,
                 result: Result | None = None) -> None:
        super().__init__(reason)
        self.reason, self.constraint, self.result = reason, constraint, result


@dataclass
class Outcome:
    """A trial's result: ``status`` ok or failed (errors and timeouts are the runner's)."""

    result: Result | None
    status: str = "ok"
    reason: str = ""
    failed_constraint: str | None = None


@dataclass(frozen=True)
class Selection:
    """What a run selects: task files, the robot they run on (None: each task's own), engines
    (``solve``), planners (``birrt``; None: those installed), IK solvers (``ik``; None: the
    experiment's), master seed, ``quick`` sizes, ``trials`` (trials per task and variant,
    overriding the experiment's size) and the per-trial limit (s; None: the experiment's)."""

    tasks: tuple[Path, ...]
    robot: str | None = None
    engines: tuple[str, ...] = ("rejection", "adaptive")
    planners: tuple[str, ...] | None = None
    solvers: tuple[str, ...] | None = None
    master_seed: int = 0
    quick: bool = False
    trials: int | None = None
    time_limit_s: float | None = None


@dataclass(frozen=True)
class Draft:
    """A trial before its id and seed: task file ('' for none), variant, index, params."""

    task_file: str
    variant: str
    index: int
    params: dict[str, Any]


class Context:
    """What one process keeps between trials: a World per task file and robot (worlds are only
    reused, never carry a trial's state into the next: every query sets the configuration and
    the held tool it needs) and a cache for values that are functions of their key alone."""

    def __init__(self) -> None:
        self.worlds: dict[tuple[str, str], World] = {}
        self.cache: dict[tuple[Any, ...], Any] = {}

    def loaded(self, task_file: str, robot: str = "") -> LoadedTask:
        return self.world(task_file, robot).loaded

    def world(self, task_file: str, robot: str = "") -> World:
        """The World of ``task_file`` (a path, or a built-in task's name) on ``robot`` ('' for
        the task's own)."""
        key = (task_file, robot)
        w = self.worlds.get(key)
        if w is None:
            w = self.worlds[key] = World(load_task(builtin.task_file(task_file),
                                                   robot=robot or None))
        return w

    def compiled(self, task_file: str, level: str | None = None, robot: str = "") -> Compiled:
        """The task compiled at ``level`` (default: the task's), reused."""
        world = self.world(task_file, robot)
        return self.memo(("compiled", world.loaded.task_file, robot, level),
                         lambda: compile_task(world.loaded, world, level))

    def memo(self, key: tuple[Any, ...], make: Callable[[], Any]) -> Any:
        if key not in self.cache:
            self.cache[key] = make()
        return self.cache[key]

    def close(self) -> None:
        for w in self.worlds.values():
            w.close()
        self.worlds.clear()
        self.cache.clear()


@dataclass(frozen=True)
class Sized:
    """``n`` trials per task (and variant) at full size or ``quick``, ``sel.trials``
    overriding it."""

    full: int
    quick: int

    def count(self, sel: Selection) -> int:
        return sel.trials if sel.trials is not None else (self.quick if sel.quick else self.full)


class Experiment:
    """A named experiment; subclasses set the class attributes and define :meth:`drafts` and
    :meth:`run`. ``Result`` is the pydantic model of a trial's result (documented field by
    field there); ``time_limit_s`` the default per-trial limit; ``size`` the trials per task
    and variant; ``aliases`` other names that select it."""

    name: ClassVar[str]
    description: ClassVar[str]
    Result: ClassVar[type[Result]]
    Params: ClassVar[type[Params]] = AnyParams
    """The model of a trial's ``params`` (by default any keys, unchecked)."""
    time_limit_s: ClassVar[float] = 120.0
    size: ClassVar[Sized] = Sized(full=10, quick=1)
    aliases: ClassVar[tuple[str, ...]] = ()

    def drafts(self, sel: Selection) -> list[Draft]:  # pragma: no cover - abstract
        raise NotImplementedError

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:  # pragma: no cover - abstract
        raise NotImplementedError
