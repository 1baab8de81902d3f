"""The built-in experiments, by name, and the trials of a selection.

Importing this module imports every experiment module of :mod:`tooluse.bench`, each of which
registers its experiment in :data:`tooluse.bench.experiment.EXPERIMENTS`.
"""

from __future__ import annotations

from pathlib import Path

from tooluse.bench import (  # noqa: F401
    birrt,
    follow,
    grasps,
    ik,
    layers,
    slip,
    solve,
    transit,
    validate,
)
from tooluse.bench.experiment import ALIASES, EXPERIMENTS, Selection
from tooluse.bench.record import TrialSpec, trial_id, trial_seed
from tooluse.errors import ToolUseError

__all__ = ["expand", "resolve_names"]


def resolve_names(names: list[str] | None) -> list[str]:
    """Experiment names (aliases resolved, order kept, no repeats); all when ``names`` is
    empty. Raises ToolUseError for an unknown name."""
    if not names:
        return list(EXPERIMENTS)
    out: list[str] = []
    for n in names:
        real = ALIASES.get(n, n)
        if real not in EXPERIMENTS:
            valid = ", ".join([*EXPERIMENTS, *ALIASES])
            raise ToolUseError(f"--experiment: unknown experiment {n!r}; valid: {valid}")
        if real not in out:
            out.append(real)
    return out


def expand(names: list[str], sel: Selection) -> list[TrialSpec]:
    """Every trial of the named experiments for ``sel``, with ids and seeds."""
    specs: list[TrialSpec] = []
    for name in names:
        exp = EXPERIMENTS[name]
        limit = sel.time_limit_s or exp.time_limit_s
        for d in exp.drafts(sel):
            task = Path(d.task_file).stem if d.task_file else ""
            specs.append(TrialSpec(
                id=trial_id(sel.master_seed, name, task, d.variant, d.index), experiment=name,
                task=task, task_file=d.task_file, variant=d.variant, index=d.index,
                master_seed=sel.master_seed,
                seed=trial_seed(sel.master_seed, name, task, d.variant, d.index),
                params=d.params, time_limit_s=limit))
    ids = [s.id for s in specs]
    if len(set(ids)) != len(ids):  # pragma: no cover - a bug in an experiment's drafts
        raise RuntimeError("two trials share an id")
    return specs
