"""Experiments: named sets of trials, each trial runnable alone.

An :class:`Experiment` lists its trials for a :class:`Selection` (tasks, engines, sizes, master
seed) and runs one :class:`~tooluse.bench.record.TrialSpec` in a :class:`Context` (the worlds
of one process, reused by the trials it runs) to an :class:`Outcome`. Trials draw their
randomness only from ``spec.seed`` (numpy ``SeedSequence`` of the master seed, experiment,
task, variant and index), and never from what an earlier trial of the same process left, so a
trial's record (times aside) is the same run alone (``bench replay``), in any order and on any
number of workers. The registry :data:`EXPERIMENTS` is keyed by name (each experiment module
registers itself; :mod:`tooluse.bench.registry` imports them all); ``timing`` (Table 6.6) and
``binding`` are read from the ``grasps`` trials (the thesis times the same 500 grasps it
counts), so they select that experiment.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from tooluse.bench.record import TrialSpec
from tooluse.engine.compile import Compiled, compile_task
from tooluse.spec.resolve import LoadedTask, load_task
from tooluse.world.world import World

__all__ = ["ALIASES", "EXPERIMENTS", "Context", "Draft", "Experiment", "Outcome", "Selection",
           "Sized", "TrialFailed", "register"]


class TrialFailed(Exception):  # noqa: N818 - a trial outcome, raised to leave early
    """What a trial measures did not succeed (status ``failed``): ``reason`` and, when one
    constraint is to blame, ``constraint``."""

    def __init__(self, reason: str, constraint: str | None = None,
                 result: dict[str, Any] | None = None) -> None:
        super().__init__(reason)
        self.reason, self.constraint, self.result = reason, constraint, result or {}


@dataclass
class Outcome:
    """A trial's result: ``status`` ok or failed (errors and timeouts are the runner's)."""

    result: dict[str, Any]
    status: str = "ok"
    reason: str = ""
    failed_constraint: str | None = None


@dataclass(frozen=True)
class Selection:
    """What ``bench all`` runs: task files, engines (for ``solve``), master seed, ``quick``
    sizes, and ``trials`` (trials per task and variant, overriding the experiment's size)."""

    tasks: tuple[Path, ...]
    engines: tuple[str, ...] = ("rejection", "adaptive")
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
    """What one process keeps between trials: a World per task file (worlds are only reused,
    never carry a trial's state into the next: every query sets the configuration and the
    held tool it needs) and a cache for values that are functions of their key alone."""

    def __init__(self) -> None:
        self.worlds: dict[str, World] = {}
        self.cache: dict[tuple[Any, ...], Any] = {}

    def loaded(self, task_file: str) -> LoadedTask:
        return self.world(task_file).loaded

    def world(self, task_file: str) -> World:
        key = str(Path(task_file).resolve())
        w = self.worlds.get(key)
        if w is None:
            w = self.worlds[key] = World(load_task(Path(task_file)))
        return w

    def compiled(self, task_file: str, level: str | None = None) -> Compiled:
        """The task compiled at ``level`` (default: the task's), reused."""
        world = self.world(task_file)
        return self.memo(("compiled", world.loaded.task_file, level),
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


class Experiment(Protocol):
    """A named experiment (one module of :mod:`tooluse.bench` each)."""

    name: str
    description: str
    time_limit_s: float  # default per-trial limit

    def drafts(self, sel: Selection) -> list[Draft]: ...

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome: ...


EXPERIMENTS: dict[str, Experiment] = {}
ALIASES = {"timing": "grasps", "binding": "grasps"}


def register(exp: Experiment) -> Experiment:
    """Add ``exp`` to the registry (by its name)."""
    EXPERIMENTS[exp.name] = exp
    return exp


@dataclass
class Sized:
    """Helper for drafts: ``n`` trials per task, ``sel.trials`` overriding it."""

    full: int
    quick: int

    def count(self, sel: Selection) -> int:
        return sel.trials if sel.trials is not None else (self.quick if sel.quick else self.full)
