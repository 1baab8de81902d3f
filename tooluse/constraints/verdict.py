"""The outcome of one constraint check."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

__all__ = ["Verdict", "with_detail"]


@dataclass(frozen=True)
class Verdict:
    """Whether a constraint holds, why not, and by how much.

    ``constraint`` is the constraint's name (``"C0"`` .. ``"C3"``, ``"collision_free"``, ...);
    ``reason`` is ``""`` when ``ok``, else plain words with numbers; ``detail`` holds
    JSON-serialisable numbers (margins, indices, ...); ``seconds`` is the wall time of the
    check and ``work`` its cost in the machine-independent units of
    :class:`~tooluse.world.meter.Meter` (what an engine may learn from).
    """

    constraint: str
    ok: bool
    reason: str
    detail: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    work: float = 0.0

    def record(self, variable: str) -> dict[str, Any]:
        """The verdict as JSON-ready data, for the variable whose list named it."""
        return {"variable": variable, "constraint": self.constraint, "ok": self.ok,
                "reason": self.reason, "detail": self.detail, "seconds": self.seconds}


def with_detail(verdict: Verdict, **extra: Any) -> Verdict:
    """A copy of ``verdict`` with ``extra`` merged into its detail."""
    return replace(verdict, detail={**verdict.detail, **extra})
