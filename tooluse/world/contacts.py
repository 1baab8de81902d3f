"""Names of collision bodies, contacts between them, and which pairs are allowed.

Bodies are named ``robot.<link>``, ``tool`` and the fixture names; ``robot`` in an allowed
pair matches every robot link.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["ROBOT", "TOOL", "Contact", "pair_allowed"]

ROBOT = "robot"
TOOL = "tool"


@dataclass(frozen=True)
class Contact:
    """A pair of bodies closer than allowed: names, signed distance (m, < 0 is penetration)
    and the point on body A (world frame, m)."""

    a: str
    b: str
    distance: float
    point: tuple[float, float, float]

    def __str__(self) -> str:
        return f"{self.a} x {self.b} ({self.distance * 1000:.2f} mm)"


def _matches(name: str, pattern: str) -> bool:
    """``robot`` matches every robot link; anything else matches itself."""
    return name == pattern or (pattern == ROBOT and name.startswith(ROBOT + "."))


def pair_allowed(a: str, b: str, allowed: Iterable[tuple[str, str]]) -> bool:
    """Whether the contact a-b is in ``allowed`` (pairs of names or ``robot``, either order)."""
    return any((_matches(a, x) and _matches(b, y)) or (_matches(a, y) and _matches(b, x))
               for x, y in allowed)
