"""A store's records read and aggregated once, for the report, a comparison and the commands
that print an experiment's tables (``tooluse bench <name>``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tooluse.bench.record import TrialRecord
from tooluse.bench.store import TRIALS_FILE, Store
from tooluse.errors import ToolUseError
from tooluse.report.trials import StatusRow, status
from tooluse.report.view import View, views

__all__ = ["Analysis", "analyse", "load_records"]


@dataclass(frozen=True)
class Analysis:
    """The records of a store (or a selection of them), each experiment that has records with
    its view and aggregate (catalogue order), and the trials by status."""

    records: list[TrialRecord]
    runs: list[dict[str, Any]]
    parts: list[tuple[View, Any]]
    status: list[StatusRow]

    def part(self, experiment: str) -> tuple[View, Any] | None:
        """The view and aggregate of ``experiment``, or None when it has no records."""
        return next(((v, a) for v, a in self.parts if v.experiment == experiment), None)


def analyse(records: Sequence[TrialRecord], runs: Sequence[dict[str, Any]] = ()) -> Analysis:
    """Aggregate ``records``: each experiment's view over its own records."""
    by_exp: dict[str, list[TrialRecord]] = {}
    for r in records:
        by_exp.setdefault(r.experiment, []).append(r)
    mine = [(v, by_exp[v.experiment]) for v in views() if v.experiment in by_exp]
    return Analysis(list(records), list(runs), [(v, v.aggregate(recs)) for v, recs in mine],
                    status(mine))


def load_records(store_root: Path, notes: list[str] | None = None
                 ) -> tuple[list[TrialRecord], list[dict[str, Any]]]:
    """The records and runs of the store at ``store_root``; raises ``ToolUseError`` when there
    is no store there or it holds no trial. What reading passed over (a torn last line, a
    repeated record: ``Store.notes``) is appended to ``notes``."""
    root = Path(store_root)
    if not root.exists():
        raise ToolUseError(f"{root}: no results store here (the directory does not exist); "
                           "`tooluse bench all` writes one")
    store = Store(root)
    if not (root / TRIALS_FILE).exists():
        raise ToolUseError(f"{root}: not a results store (no {TRIALS_FILE}); "
                           "`tooluse bench all` writes one")
    records, runs = store.records(), store.runs()
    if notes is not None:
        notes += store.notes
    if not records:
        raise ToolUseError(f"{root / TRIALS_FILE}: the results store holds no trial")
    return records, runs
