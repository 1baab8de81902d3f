"""Planner-facing functions built from a :class:`~tooluse.world.world.World`."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from tooluse.planners.space import Space
from tooluse.world.world import World

__all__ = ["CLEARANCE_CAP_M", "configuration_space"]

CLEARANCE_CAP_M = 0.05
"""Clearances are computed up to this (m): farther counts as this far. Larger caps certify
longer edges with one check but make each check dearer."""


def configuration_space(world: World, allowed: Iterable[tuple[str, str]] = (),
                        min_clearance: float = 1e-4, resolution: float = 0.02) -> Space:
    """The arm's joint space with the world's clearance, edges certified.

    ``allowed`` adds contact pairs (a stage's allowed contacts); whatever the world holds now
    (the tool attached or resting) is part of the check and of the motion bounds, so build
    the space inside the ``World.holding`` block it is used in. The fast check is
    :meth:`World.in_collision` every ``resolution`` rad (for exploring); by the guarantee, a
    configuration is free when every class of pairs keeps at least ``min_clearance`` (m), and
    an edge when certified
    (:class:`~tooluse.planners.space.Space`) with the bounds of :meth:`World.motion_bounds`,
    tightened at the edge's ends: a body's distance from joint k's axis is at most its
    distance there (:meth:`World.local_motion_radii`) plus how far the joints after k can move
    it along the edge.
    """
    pairs = tuple(allowed)
    R = world.motion_bounds().copy()
    local: dict[bytes, np.ndarray] = {}

    def clearance(q: np.ndarray) -> np.ndarray:
        return world.clearance(q, pairs, CLEARANCE_CAP_M)

    def radii(q: np.ndarray) -> np.ndarray:
        key = q.tobytes()
        found = local.get(key)
        if found is None:
            if len(local) > 4096:
                local.clear()
            found = local[key] = world.local_motion_radii(q)
        return found

    def bound(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        dq = np.abs(b - a)
        w = R * dq
        tail = np.cumsum(w[:, ::-1], axis=1)[:, ::-1] - w  # joints after each one
        return np.minimum(np.minimum(R, radii(a) + tail) @ dq,
                          np.minimum(R, radii(b) + tail) @ dq)

    def loose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return R @ np.abs(b - a)

    return Space(world.lower.copy(), world.upper.copy(),
                 lambda q: world.in_collision(q, pairs), resolution=resolution,
                 clearance_fn=clearance, bound_fn=bound, loose_bound_fn=loose,
                 min_clearance=min_clearance)
