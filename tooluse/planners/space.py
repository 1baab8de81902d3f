"""What a sampling-based planner needs of a configuration space, as plain functions.

A :class:`Space` bundles the joint limits with ``collision_fn(q) -> bool`` (True when ``q``
collides) and optional ``sample_fn``, ``distance_fn``; ``extend`` and ``edge_free`` are built
from them. Nothing here knows about PyBullet: the World builds a Space from its collision check
(:func:`tooluse.world.spaces.configuration_space`).

Two levels of checks:

- *fast* (:meth:`Space.collides_fast`, :meth:`Space.edge_free_fast`): ``collision_fn`` at
  configurations ``resolution`` apart (max-norm); what exploration (BiRRT's Extend,
  shortcutting) uses;
- *the guarantee* (:meth:`Space.collides`, :meth:`Space.edge_free`): *certified* when
  ``clearance_fn(q)`` (m, for each class of pairs of bodies a lower bound of how far they are
  from touching; a float or an array) and ``bound_fn(a, b)`` (m, for each class a bound on how
  far its bodies move relative to each other along the straight edge a -> b; an optional
  ``loose_bound_fn``, a larger bound that is cheaper to compute, is tried first) are given: a
  configuration is free when every clearance is at least ``min_clearance``, and an edge when
  both ends are and, for every class, the ends' clearances beyond that add up to more than
  its bound; otherwise its midpoint is checked and both halves in turn (breadth first, so an
  obstacle in the middle of a long edge is found early). Nothing can then pass between two
  checks: every configuration of a certified edge keeps at least ``min_clearance`` minus
  :data:`CERTIFIED_LENGTH_M` / 2. An edge still uncertified after ``max_checks`` checks counts
  as blocked. Without them the guarantee is the fast check.

A planner that explores with the fast checks certifies what it returns
(:func:`~tooluse.planners.birrt.birrt` does), so its paths carry the guarantee.
"""

from __future__ import annotations

import collections
import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["CERTIFIED_LENGTH_M", "Space", "coarse_to_fine", "path_length"]

Array = NDArray[np.float64]

CERTIFIED_LENGTH_M = 1e-7
"""An edge whose bound is shorter than this (m) and whose ends are free counts as certified
(bisection ends there: every point of it is within half of this of an end)."""


def _euclidean(a: Array, b: Array) -> float:
    return float(np.linalg.norm(b - a))


@functools.lru_cache(maxsize=512)
def coarse_to_fine(n: int) -> tuple[int, ...]:
    """``1..n`` in the order of a breadth-first bisection (the end, the middle, the quarters,
    ...): an edge check that stops at the first collision finds an obstacle in the middle of a
    long edge after a few checks instead of half of them; a free edge costs the same."""
    if n < 1:
        return ()
    order, queue = [n], collections.deque([(1, n - 1)])
    while queue:
        lo, hi = queue.popleft()
        if lo > hi:
            continue
        mid = (lo + hi) // 2
        order.append(mid)
        queue.extend(((lo, mid - 1), (mid + 1, hi)))
    return tuple(order)


def path_length(path: Array, distance_fn: Callable[[Array, Array], float] = _euclidean) -> float:
    """Sum of ``distance_fn`` over consecutive configurations of ``path`` (m, n)."""
    return float(sum(distance_fn(path[i], path[i + 1]) for i in range(len(path) - 1)))


@dataclass
class Space:
    """A bounded configuration space with a collision check.

    ``resolution`` is the largest joint-space distance (rad) between consecutive collision
    checks along an edge. ``checks`` counts calls of ``collision_fn``.
    """

    lower: Array
    upper: Array
    collision_fn: Callable[[Array], bool]
    resolution: float = 0.02
    sample_fn: Callable[[np.random.Generator], Array] | None = None
    distance_fn: Callable[[Array, Array], float] | None = None
    clearance_fn: Callable[[Array], float | Array] | None = None
    bound_fn: Callable[[Array, Array], float | Array] | None = None
    loose_bound_fn: Callable[[Array, Array], float | Array] | None = None
    min_clearance: float = 0.0
    max_checks: int = 2000
    checks: int = field(default=0, init=False)
    _clearances: dict[bytes, Array] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        self.lower = np.asarray(self.lower, dtype=float)
        self.upper = np.asarray(self.upper, dtype=float)
        if self.lower.shape != self.upper.shape or np.any(self.lower > self.upper):
            raise ValueError("lower/upper: expected equal shapes and lower <= upper")
        if self.resolution <= 0:
            raise ValueError(f"resolution: expected > 0, got {self.resolution}")

    @property
    def n(self) -> int:
        return self.lower.size

    def sample(self, rng: np.random.Generator) -> Array:
        """A configuration drawn by ``sample_fn`` (default: uniform inside the limits)."""
        if self.sample_fn is not None:
            return np.asarray(self.sample_fn(rng), dtype=float)
        return rng.uniform(self.lower, self.upper)

    def distance(self, a: Array, b: Array) -> float:
        """``distance_fn(a, b)`` (default: Euclidean in joint space)."""
        return self.distance_fn(a, b) if self.distance_fn is not None else _euclidean(a, b)

    def distances(self, nodes: Array, q: Array) -> Array:
        """Distances from each row of ``nodes`` (k, n) to ``q``; vectorised when Euclidean."""
        if self.distance_fn is None:
            return np.linalg.norm(nodes - q, axis=1)
        return np.array([self.distance_fn(x, q) for x in nodes])

    def clamp(self, q: Array) -> Array:
        """``q`` clipped into the joint limits."""
        return np.clip(q, self.lower, self.upper)

    @property
    def certified(self) -> bool:
        """Whether edges are certified (a clearance and a motion bound are given)."""
        return self.clearance_fn is not None and self.bound_fn is not None

    def clearance(self, q: Array) -> Array:
        """``clearance_fn(q)`` (m, per class), computed once per configuration and counted."""
        key = np.asarray(q, dtype=float).tobytes()
        found = self._clearances.get(key)
        if found is None:
            assert self.clearance_fn is not None
            self.checks += 1
            if len(self._clearances) > 4096:
                self._clearances.clear()
            found = self._clearances[key] = np.atleast_1d(np.asarray(self.clearance_fn(q),
                                                                     dtype=float))
        return found

    def collides_fast(self, q: Array) -> bool:
        """``collision_fn(q)``, counted: the exploration test."""
        self.checks += 1
        return bool(self.collision_fn(q))

    def collides(self, q: Array) -> bool:
        """Whether ``q`` is not free by the guarantee: clearance below ``min_clearance`` when
        certified, else ``collision_fn(q)``."""
        if self.certified:
            return bool(np.min(self.clearance(q)) < self.min_clearance)
        return self.collides_fast(q)

    def _edge(self, a: Array, b: Array) -> tuple[int, Callable[[int], Array]]:
        """The number of steps of the edge a -> b and its point ``i`` (1..steps, ``steps`` is
        ``b`` itself). Interior points are computed from the lexicographically smaller end, so
        the edge walked either way visits bit-identical configurations (a re-check walking a
        path finds what the planner found)."""
        d = float(np.max(np.abs(b - a))) if a.size else 0.0
        steps = max(1, int(np.ceil(d / self.resolution)))
        flip = tuple(b) < tuple(a)
        lo, hi = (b, a) if flip else (a, b)

        def point(i: int) -> Array:
            if i >= steps:
                return b
            return lo + (hi - lo) * ((steps - i if flip else i) / steps)

        return steps, point

    def edge_free_fast(self, a: Array, b: Array, check_end: bool = True) -> bool:
        """Whether the straight joint-space segment a -> b passes the fast checks every
        ``resolution``, coarse to fine (:func:`coarse_to_fine`), stopping at the first
        collision (``a`` is taken as already checked; ``b`` too unless ``check_end``)."""
        steps, point = self._edge(a, b)
        last = steps if check_end else steps - 1
        return not any(self.collides_fast(point(i)) for i in coarse_to_fine(last))

    def edge_free(self, a: Array, b: Array, check_end: bool = True) -> bool:
        """Whether the straight joint-space segment a -> b is free by the guarantee
        (certified; or the fast checks, ``a`` taken as checked and ``b`` too unless
        ``check_end``)."""
        return self.blocked_at(a, b, check_end) is None

    def blocked_at(self, a: Array, b: Array, check_end: bool = True) -> tuple[Array, str] | None:
        """Where the edge a -> b is not free by the guarantee and why (``"collision"``, or
        ``"uncertified"`` when ``max_checks`` checks did not certify it), or None. A certified
        edge checks both its ends (``check_end`` concerns the fast checks)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if not self.certified:
            steps, point = self._edge(a, b)
            last = steps if check_end else steps - 1
            for i in coarse_to_fine(last):
                q = point(i)
                if self.collides_fast(q):
                    return q, "collision"
            return None
        assert self.bound_fn is not None
        c = self.min_clearance
        for end in (a, b):
            if np.min(self.clearance(end)) < c:
                return end, "collision"
        queue = collections.deque([(a, b, self.clearance(a), self.clearance(b))])
        checks = 0
        while queue:
            x, y, dx, dy = queue.popleft()
            if self.loose_bound_fn is not None and np.all(
                    (dx - c) + (dy - c) > np.asarray(self.loose_bound_fn(x, y), dtype=float)):
                continue
            bound = np.asarray(self.bound_fn(x, y), dtype=float)
            if np.all((dx - c) + (dy - c) > bound) or np.max(bound) <= CERTIFIED_LENGTH_M:
                continue
            m = (x + y) * 0.5  # the same point whichever way the edge is walked
            dm = self.clearance(m)
            if np.min(dm) < c:
                return m, "collision"
            checks += 1
            if checks >= self.max_checks:
                return m, "uncertified"
            queue.append((x, m, dx, dm))
            queue.append((m, y, dm, dy))
        return None

    def interpolate(self, path: Array) -> Array:
        """``path`` (m, n) with points inserted so no step exceeds ``resolution`` (max-norm)."""
        out = [path[0]]
        for a, b in itertools.pairwise(path):
            steps = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / self.resolution)))
            out += [a + (b - a) * (i / steps) for i in range(1, steps + 1)]
        return np.asarray(out)
