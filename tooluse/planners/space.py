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

Why one module over 400 lines: the Space is one object, the checks a planner may ask of a
configuration space; the batched certificate (a lower bound first, the exact clearance where
it leaves no room) is the same statement as the bisection it falls back to, and the two share
the clearance caches, so they stay together.
"""

from __future__ import annotations

import collections
import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["CERTIFIED_LENGTH_M", "FAST_CHUNK", "LEVELS", "MAX_SPLIT", "MIN_ROOM_M", "Space",
           "coarse_to_fine", "path_length"]

Array = NDArray[np.float64]

CERTIFIED_LENGTH_M = 1e-7
"""An edge whose bound is shorter than this (m) and whose ends are free counts as certified
(bisection ends there: every point of it is within half of this of an end)."""


FAST_CHUNK = 8
"""With ``free_fn``, the fast checks of an edge take its points coarse to fine in batches of
this many, then four times as many, and so on: an edge that collides stops early, a free one
costs a few calls."""
MAX_SPLIT = 16
"""With a batched lower bound, an uncertified piece of an edge is split into as many pieces
as its motion bound is times the room its ends' bounds leave (and a quarter more), at most
this many."""
MIN_ROOM_M = 0.004
"""With a batched lower bound, a piece whose ends' bounds leave less room than this (m) for
the class that needs it most gets the exact clearances of its ends instead of a split."""
LEVELS = 4
"""With a batched lower bound, pieces are split this many times before the bisection on the
exact clearance takes over what is left."""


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
    lower_clearance_fn: Callable[[Array], Array] | None = None
    bounds_fn: Callable[[Array, Array], Array] | None = None
    free_fn: Callable[[Array], NDArray[np.bool_]] | None = None
    checks: int = field(default=0, init=False)
    bound_checks: int = field(default=0, init=False)
    _clearances: dict[bytes, Array] = field(default_factory=dict, init=False, repr=False)
    _lower: dict[bytes, Array] = field(default_factory=dict, init=False, repr=False)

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

    def lower_clearances(self, Q: Array) -> Array:
        """``lower_clearance_fn`` at the configurations ``Q`` (k, n) in one call, each
        configuration once (cached): (k, C) m, counted in ``bound_checks``."""
        assert self.lower_clearance_fn is not None
        Q = np.asarray(Q, dtype=float)
        keys = [q.tobytes() for q in Q]
        todo = [i for i, key in enumerate(keys) if key not in self._lower]
        if todo:
            if len(self._lower) > 16384:
                self._lower.clear()
            self.bound_checks += len(todo)
            found = np.atleast_2d(np.asarray(self.lower_clearance_fn(Q[todo]), dtype=float))
            for i, row in zip(todo, found, strict=True):
                self._lower[keys[i]] = row
        return np.array([self._lower[key] for key in keys])

    def prefetch(self, Q: Array | list[Array]) -> None:
        """Bound the configurations ``Q`` (k, n) in one call (with a batched lower bound; a
        no-op without), so that :meth:`collides` of each asks nothing more where the bound
        settles it."""
        if self.lower_clearance_fn is not None and self.certified and len(Q):
            self.lower_clearances(np.asarray(Q, dtype=float).reshape(len(Q), self.n))

    def collides_fast(self, q: Array) -> bool:
        """``collision_fn(q)``, counted: the exploration test."""
        self.checks += 1
        return bool(self.collision_fn(q))

    def free_fast(self, Q: Array) -> NDArray[np.bool_]:
        """Which configurations of ``Q`` (k, n) ``free_fn`` (a batched, conservative test)
        finds free, so that ``collision_fn`` need not run there (all False without it)."""
        if self.free_fn is None or not len(Q):
            return np.zeros(len(Q), dtype=bool)
        self.bound_checks += len(Q)
        return np.asarray(self.free_fn(np.asarray(Q, dtype=float)), dtype=bool)

    def collisions_fast(self, Q: Array) -> NDArray[np.bool_]:
        """Which configurations of ``Q`` (k, n) collide by the fast test: :meth:`free_fast`
        over all at once, then :meth:`collides_fast` where it does not clear them."""
        Q = np.asarray(Q, dtype=float).reshape(-1, self.n)
        free = self.free_fast(Q)
        return np.array([not ok and self.collides_fast(q) for q, ok in zip(Q, free, strict=True)],
                        dtype=bool)

    def collides(self, q: Array) -> bool:
        """Whether ``q`` is not free by the guarantee: clearance below ``min_clearance`` when
        certified (a lower bound that clears it settles it without the exact clearance), else
        ``collision_fn(q)``."""
        if self.certified:
            if self.lower_clearance_fn is not None and np.min(
                    self.lower_clearances(np.asarray(q, dtype=float)[None])[0]) \
                    >= self.min_clearance:
                return False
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
        if self.free_fn is None:
            return not any(self.collides_fast(point(i)) for i in coarse_to_fine(last))
        order = coarse_to_fine(last)
        start, size = 0, FAST_CHUNK
        while start < len(order):  # coarse to fine in growing batches: an edge that fails
            chunk = np.array([point(i) for i in order[start:start + size]])  # stops early
            for q, ok in zip(chunk, self.free_fast(chunk), strict=True):
                if not ok and self.collides_fast(q):
                    return False
            start, size = start + size, size * 4
        return True

    def free_prefix_fast(self, A: Array, B: Array) -> int:
        """How many of the edges ``A[i] -> B[i]`` ((k, n) each, a chain walked in order) pass
        :meth:`edge_free_fast` before the first that does not (k when all do). With
        ``free_fn`` the points of every edge are prefiltered in one call; ``collision_fn``
        then runs where that does not clear them, edge by edge, coarse to fine."""
        A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
        if self.free_fn is None:
            for i, (a, b) in enumerate(zip(A, B, strict=True)):
                if not self.edge_free_fast(a, b):
                    return i
            return len(A)
        points, owner = [], []
        for i, (a, b) in enumerate(zip(A, B, strict=True)):
            steps, point = self._edge(a, b)
            for j in coarse_to_fine(steps):
                points.append(point(j))
                owner.append(i)
        start, size = 0, FAST_CHUNK
        while start < len(points):  # the edges in order, in growing batches
            P = np.array(points[start:start + size])
            for q, ok, i in zip(P, self.free_fast(P), owner[start:start + size], strict=True):
                if not ok and self.collides_fast(q):
                    return i
            start, size = start + size, size * 4
        return len(A)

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
        if self.lower_clearance_fn is not None and self.bounds_fn is not None:
            return self._blocked_batched(a[None], b[None])[0]
        c = self.min_clearance
        for end in (a, b):
            if np.min(self.clearance(end)) < c:
                return end, "collision"
        return self._bisect(a, b)

    def _exact_known(self, q: Array) -> Array:
        """The exact clearance of ``q``, raised to its lower bound where that was computed
        (the bisection runs where the bound leaves no room: it is not asked again there)."""
        exact = self.clearance(q)
        low = self._lower.get(np.asarray(q, dtype=float).tobytes())
        return exact if low is None else np.maximum(exact, low)

    def _bisect(self, a: Array, b: Array) -> tuple[Array, str] | None:
        """The certificate of one edge by bisection on the clearance (both ends free)."""
        assert self.bound_fn is not None
        c = self.min_clearance
        queue = collections.deque([(a, b, self._exact_known(a), self._exact_known(b))])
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
            dm = self._exact_known(m)
            if np.min(dm) < c:
                return m, "collision"
            checks += 1
            if checks >= self.max_checks:
                return m, "uncertified"
            queue.append((x, m, dx, dm))
            queue.append((m, y, dm, dy))
        return None

    def _known(self, Q: Array) -> Array:
        """The best known clearance (k, C) of each configuration of ``Q`` (k, n): the lower
        bound, raised to the exact clearance where that was computed."""
        D = self.lower_clearances(Q)
        for i, q in enumerate(Q):
            exact = self._clearances.get(q.tobytes())
            if exact is not None:
                D[i] = np.maximum(D[i], exact)
        return D

    def blocked_edges(self, A: Array, B: Array) -> list[tuple[Array, str] | None]:
        """:meth:`blocked_at` of the edges ``A[i] -> B[i]`` ((k, n) each), every edge judged:
        with a batched lower bound all of them at once (:meth:`_blocked_batched`), else one
        by one."""
        A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
        if self.certified and self.lower_clearance_fn is not None and self.bounds_fn is not None:
            return self._blocked_batched(A, B)
        return [self.blocked_at(a, b) for a, b in zip(A, B, strict=True)]

    def _blocked_batched(self, A: Array, B: Array) -> list[tuple[Array, str] | None]:
        """The certificate of the edges ``A[i] -> B[i]`` with the batched lower bound: their
        pieces are bounded and certified all at once, each uncertified piece split (in as
        many as its bound asks, up to :data:`MAX_SPLIT`) and the new points bounded in one
        call, :data:`LEVELS` times; what is left goes to the bisection on the exact clearance
        (:meth:`_bisect`). A point whose
        bound does not clear ``min_clearance`` gets its exact clearance: a collision is only
        ever found by it. Split points are computed from the lexicographically smaller end
        of their piece, so an edge walked either way visits the same configurations."""
        assert self.bounds_fn is not None
        c = self.min_clearance
        hits: list[tuple[Array, str] | None] = [None] * len(A)

        def collides_at(P: Array, owner: list[int]) -> None:
            for q, low, e in zip(P, self.lower_clearances(P), owner, strict=True):
                if hits[e] is None and np.min(low) < c and np.min(self.clearance(q)) < c:
                    hits[e] = (q, "collision")

        collides_at(np.vstack([A, B]), [*range(len(A)), *range(len(A))])
        pieces = [(e, a, b) for e, (a, b) in enumerate(zip(A, B, strict=True))
                  if hits[e] is None]
        for level in range(LEVELS + 1):
            if not pieces:
                break
            X = np.array([x for _, x, _ in pieces])
            Y = np.array([y for _, _, y in pieces])
            DX, DY = self._known(X), self._known(Y)
            bound = np.asarray(self.bounds_fn(X, Y), dtype=float)
            room = (DX - c) + (DY - c)
            done = np.all(room > bound, axis=1) | (np.max(bound, axis=1) <= CERTIFIED_LENGTH_M)
            # how many pieces would certify with the bounds as they are (ratio of the motion
            # bound to the room the ends' clearances leave, worst class)
            tight = bound / np.maximum(room, 1e-12)
            ratio = np.max(tight, axis=1)
            worst_room = room[np.arange(len(room)), np.argmax(tight, axis=1)]
            keep = [k for k, p in enumerate(pieces) if not done[k] and hits[p[0]] is None]
            if not keep or level == LEVELS:
                pieces = [pieces[k] for k in keep]
                break
            children, points, owner = [], [], []
            for k in keep:
                e, x, y = pieces[k]
                if worst_room[k] < MIN_ROOM_M:  # the bounds leave no room: the exact clearances
                    for q in (x, y):  # of the ends, then the bisection, take it
                        if hits[e] is None and np.min(self.clearance(q)) < c:
                            hits[e] = (q, "collision")
                    children.append((e, x, y))
                    continue
                parts = min(MAX_SPLIT, max(2, int(np.ceil(ratio[k] * 1.25))))
                flip = tuple(y) < tuple(x)
                lo, hi = (y, x) if flip else (x, y)
                inner = lo + (hi - lo) * (np.arange(1, parts)[:, None] / parts)
                if flip:
                    inner = inner[::-1]
                children += [(e, p, q) for p, q in itertools.pairwise([x, *inner, y])]
                points.append(inner)
                owner += [e] * len(inner)
            if points:
                collides_at(np.vstack(points), owner)
            pieces = [p for p in children if hits[p[0]] is None]
        for e, x, y in pieces:
            if hits[e] is None:
                hits[e] = self._bisect(x, y)
        return hits

    def interpolate(self, path: Array) -> Array:
        """``path`` (m, n) with points inserted so no step exceeds ``resolution`` (max-norm)."""
        out = [path[0]]
        for a, b in itertools.pairwise(path):
            steps = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / self.resolution)))
            out += [a + (b - a) * (i / steps) for i in range(1, steps + 1)]
        return np.asarray(out)
