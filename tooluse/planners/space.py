"""What a sampling-based planner needs of a configuration space, as plain functions.

A :class:`Space` bundles the joint limits with ``collision_fn(q) -> bool`` (True when ``q``
collides) and optional ``sample_fn``, ``distance_fn``; ``extend`` and ``edge_free`` are built
from them. Nothing here knows about PyBullet: the World builds a Space from its collision check
(:func:`tooluse.world.spaces.configuration_space`).
"""

from __future__ import annotations

import collections
import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["Space", "coarse_to_fine", "path_length"]

Array = NDArray[np.float64]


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
    checks: int = field(default=0, init=False)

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

    def collides(self, q: Array) -> bool:
        """``collision_fn(q)``, counted."""
        self.checks += 1
        return bool(self.collision_fn(q))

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

    def edge_free(self, a: Array, b: Array, check_end: bool = True) -> bool:
        """Whether the straight joint-space segment a -> b is free, checked every
        ``resolution`` (``a`` is taken as already checked; ``b`` too unless ``check_end``),
        coarse to fine (:func:`coarse_to_fine`), stopping at the first collision."""
        steps, point = self._edge(a, b)
        last = steps if check_end else steps - 1
        return all(not self.collides(point(i)) for i in coarse_to_fine(last))

    def edge_points(self, a: Array, b: Array) -> list[Array]:
        """The configurations :meth:`edge_free` checks on a -> b (``b`` last), in path
        order."""
        steps, point = self._edge(a, b)
        return [point(i) for i in range(1, steps + 1)]

    def interpolate(self, path: Array) -> Array:
        """``path`` (m, n) with points inserted so no step exceeds ``resolution`` (max-norm)."""
        out = [path[0]]
        for a, b in itertools.pairwise(path):
            steps = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / self.resolution)))
            out += [a + (b - a) * (i / steps) for i in range(1, steps + 1)]
        return np.asarray(out)
