"""Planner-facing functions built from a :class:`~tooluse.world.world.World`."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from tooluse.planners.space import Space
from tooluse.world.world import World

__all__ = ["configuration_space"]


def configuration_space(world: World, allowed: Iterable[tuple[str, str]] = (),
                        resolution: float = 0.02, tolerance: float = 0.0) -> Space:
    """The arm's joint space with the world's collision check.

    ``allowed`` adds contact pairs (a stage's allowed contacts); whatever the world holds (the
    tool attached or resting) is part of the check. ``resolution`` (rad) spaces the checks
    along edges.
    """
    pairs = list(allowed)

    def collides(q: np.ndarray) -> bool:
        return world.in_collision(q, pairs, tolerance)

    return Space(world.lower.copy(), world.upper.copy(), collides, resolution=resolution)
