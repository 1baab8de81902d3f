"""The outcome of one grasp / tool-pose constraint check (C0-C3 of thesis Table 6.1)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

__all__ = ["Verdict", "with_detail"]


@dataclass(frozen=True)
class Verdict:
    """Whether a constraint holds, why not, and by how much.

    ``constraint`` is ``"C0"`` (stable), ``"C1"`` (kinematic), ``"C2"`` (force) or ``"C3"``
    (reachable); ``reason`` is ``""`` when ``ok``, else plain words with numbers; ``detail``
    holds JSON-serialisable numbers (margins, indices, ...); ``seconds`` is the wall time of
    the check.
    """

    constraint: str
    ok: bool
    reason: str
    detail: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0


def with_detail(verdict: Verdict, seconds: float | None = None, **extra: Any) -> Verdict:
    """A copy of ``verdict`` with ``extra`` merged into its detail (and a new time)."""
    return replace(verdict, detail={**verdict.detail, **extra},
                   seconds=verdict.seconds if seconds is None else seconds)
