"""Planner-facing functions built from a :class:`~tooluse.world.world.World`."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from tooluse.planners.space import Space
from tooluse.world.world import World

__all__ = ["CLEARANCE_CAP_M", "FREE_CAP_M", "configuration_space"]

CLEARANCE_CAP_M = 0.05
"""Clearances are computed up to this (m): farther counts as this far. Larger caps certify
longer edges with one check but make each check dearer."""


FREE_CAP_M = 1e-3
"""The cap of the bound asked by the fast check's shortcut (m): it only asks whether every
class's bound is positive, and a small cap prunes the search for the least sphere distance."""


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
    distance there (:meth:`World.local_motion_radii_batch`) plus how far the joints after k
    can move it along the edge. The sphere model's batched bound
    (:meth:`World.clearance_bound`) is the first phase of both: the certificate asks the
    exact clearance only where the bound leaves no room, and the fast check skips
    :meth:`World.in_collision` where every class's bound is positive (unless
    :meth:`World.constant_contacts` finds two bodies touching that no class covers).
    """
    pairs = tuple(allowed)
    R = world.motion_bounds().copy()
    local: dict[bytes, np.ndarray] = {}

    def clearance(q: np.ndarray) -> np.ndarray:
        return world.clearance(q, pairs, CLEARANCE_CAP_M)

    def bound(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return bounds(a[None], b[None])[0]

    def loose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return R @ np.abs(b - a)

    def lower(Q: np.ndarray) -> np.ndarray:
        return world.clearance_bound(Q, pairs)

    def radii_of(Q: np.ndarray) -> np.ndarray:  # radii() of many configurations, cached
        keys = [q.tobytes() for q in Q]
        todo = [i for i, key in enumerate(keys) if key not in local]
        if todo:
            if len(local) > 4096:
                local.clear()
            for i, r in zip(todo, world.local_motion_radii_batch(Q[todo]), strict=True):
                local[keys[i]] = r
        return np.array([local[key] for key in keys])

    def bounds(A: np.ndarray, B: np.ndarray) -> np.ndarray:  # bound() for k edges at once
        dq = np.abs(B - A)  # (k, n)
        w = R[None] * dq[:, None, :]  # (k, C, n)
        tail = np.cumsum(w[..., ::-1], axis=2)[..., ::-1] - w  # the joints after each one
        ra, rb = radii_of(A), radii_of(B)
        return np.minimum(np.einsum("kcn,kn->kc", np.minimum(R, ra + tail), dq),
                          np.einsum("kcn,kn->kc", np.minimum(R, rb + tail), dq))

    # the fast check's shortcut: where every class's bound is positive nothing touches,
    # unless two bodies that never move relative to each other touch now (no class has them)
    constant = bool(world.constant_contacts(pairs))

    def free(Q: np.ndarray) -> np.ndarray:  # a small cap: only whether it is positive counts
        return world.clearance_bound(Q, pairs, FREE_CAP_M).min(axis=1) > 0.0

    return Space(world.lower.copy(), world.upper.copy(),
                 lambda q: world.in_collision(q, pairs), resolution=resolution,
                 clearance_fn=clearance, bound_fn=bound, loose_bound_fn=loose,
                 min_clearance=min_clearance, lower_clearance_fn=lower, bounds_fn=bounds,
                 free_fn=None if constant else free)
