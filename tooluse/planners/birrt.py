"""Bidirectional RRT with goal sampling and shortcutting (thesis appendix, Algorithms 1-3).

``birrt`` grows one tree from the start and one from the goal set. The goal tree's roots are
the given goal configurations and, with probability ``goal_sample_probability`` (P_sample = 0.1)
per iteration or whenever it is empty, a new configuration from ``goal_sampler`` (IK solutions of
goal poses, for example). Extend (Algorithm 2) steps by at most ``step`` toward its target,
clamping to the joint limits and checking each new edge at the space's resolution. When the
trees meet, the path is extracted and shortened (Algorithm 3) within its own time budget.
A straight start-goal connection is tried first. Timeouts and failures are values.

Exploration and shortcutting use the space's fast checks; what is returned carries the
space's guarantee, checked lazily (as in lazy collision checking: the fast check finds most
obstacles cheaply, the certificate the rest). When the trees meet, the path found is
shortcut and then certified edge by edge (:func:`certify`): a shortcut whose edge does not
certify gives back the stretch of the tree path it replaced, certified edge by edge; a tree
edge that does not certify is cut from its tree with the subtree below it, and the search
goes on.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.planners.space import Space, path_length

__all__ = ["PlanResult", "birrt", "certify", "shortcut", "shorten"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PlanResult:
    """The outcome of a motion-planning query (times in s, lengths in the space's metric)."""

    ok: bool
    reason: str
    path: Array | None  # (m, n), start first, after shortcutting
    raw_path: Array | None  # (k, n) as extracted from the trees
    plan_seconds: float
    shortcut_seconds: float
    length_before: float
    length_after: float
    iterations: int
    nodes: int
    collision_checks: int  # while planning (shortcutting's are in shortcut_checks)
    shortcut_checks: int = 0


class _Tree:
    """Nodes in a growing array with parent indices; roots have parent -1. A node is
    ``dead`` once its edge, or one above it, failed certification (it stays in the arrays,
    never the nearest again)."""

    def __init__(self, n: int) -> None:
        self.nodes = np.empty((64, n))
        self.parent: list[int] = []
        self.dead = np.zeros(64, dtype=bool)

    def __len__(self) -> int:
        return len(self.parent)

    def add(self, q: Array, parent: int) -> int:
        k = len(self.parent)
        if k == len(self.nodes):
            self.nodes = np.vstack([self.nodes, np.empty_like(self.nodes)])
            self.dead = np.concatenate([self.dead, np.zeros_like(self.dead)])
        self.nodes[k] = q
        self.parent.append(parent)
        return k

    def nearest(self, space: Space, q: Array) -> int:
        d = space.distances(self.nodes[: len(self)], q)
        return int(np.argmin(np.where(self.dead[: len(self)], np.inf, d)))

    def cut(self, k: int) -> None:
        """Cut node k's edge to its parent: k and the subtree below it are dead."""
        self.dead[k] = True
        for j in range(k + 1, len(self)):  # children come after their parents
            self.dead[j] = self.dead[j] or bool(self.dead[self.parent[j]])

    def branch(self, k: int) -> list[Array]:
        """Configurations from node k up to its root."""
        out = []
        while k >= 0:
            out.append(self.nodes[k].copy())
            k = self.parent[k]
        return out

    def branch_nodes(self, k: int) -> list[int]:
        """Node indices from node k up to its root."""
        out = []
        while k >= 0:
            out.append(k)
            k = self.parent[k]
        return out


def _extend(space: Space, tree: _Tree, near: int, target: Array, step: float) -> int:
    """Algorithm 2: grow ``tree`` from node ``near`` toward ``target``; the last node reached.

    With the Euclidean metric the nodes lie on the straight segment ``step`` apart, which
    stays inside the joint limits when both ends do, so they are computed at once (and
    clamped); the new edges are checked as one chain by :meth:`Space.free_prefix_fast` (each
    new node first, then coarse to fine, the batched shortcut over all of them at once). A
    custom ``distance_fn`` takes the step-by-step form of the algorithm."""
    if space.distance_fn is not None:
        return _extend_stepwise(space, tree, near, target, step)
    q0 = tree.nodes[near].copy()
    delta = target - q0
    gap = float(np.linalg.norm(delta))
    if gap < 1e-12:
        return near
    n = int(np.ceil(gap / step - 1e-12))
    nodes = space.clamp(q0 + (np.minimum(np.arange(1, n + 1) * step, gap) / gap)[:, None]
                        * delta)  # a no-op unless an end lies outside the limits
    reached = space.free_prefix_fast(np.vstack([q0, nodes[:-1]]), nodes)  # one batch
    k = near
    for q_new in nodes[:reached]:
        k = tree.add(q_new, k)
    return k


def _extend_stepwise(space: Space, tree: _Tree, near: int, target: Array, step: float) -> int:
    """Algorithm 2 as written: step toward ``target``, clamping to the joint limits."""
    q = tree.nodes[near].copy()
    k = near
    while True:
        gap = space.distance(q, target)
        if gap < 1e-12:
            return k
        direction = (target - q) / gap
        q_new = space.clamp(q + min(step, gap) * direction)
        if np.max(np.abs(q_new - q)) < 1e-12 or space.distance(q_new, target) > gap:
            return k  # clamping stalls or turns away from the target
        if space.collides_fast(q_new) or not space.edge_free_fast(q, q_new, check_end=False):
            return k
        k = tree.add(q_new, k)
        q = q_new


def shortcut(path: Array, space: Space, rng: np.random.Generator, budget_s: float,
             patience: int = 100, max_attempts: int = 120) -> Array:
    """Algorithm 3: replace random sub-paths by straight segments while that shortens the path,
    until ``patience`` attempts in a row fail, ``max_attempts`` are made, ``budget_s`` seconds
    pass, or every pair of non-neighbouring configurations of the current path is known not
    to connect. The attempt limits come first so that a seed gives the same path on any
    machine; the time budget is the thesis's cap. A pair that failed is not checked again
    until the path changes (it would fail again: the check is deterministic). Segments are
    checked with the fast checks; :func:`certify` then gives the guarantee."""
    return _shortcut(path, space, rng, budget_s, patience, max_attempts)[0]


def _shortcut(path: Array, space: Space, rng: np.random.Generator, budget_s: float,
              patience: int = 100, max_attempts: int = 120) -> tuple[Array, list[int]]:
    """:func:`shortcut`, and the index in ``path`` of each configuration kept."""
    path = np.asarray(path, dtype=float)
    origin = list(range(len(path)))
    deadline = time.perf_counter() + budget_s
    misses = attempts = 0
    failed: set[tuple[int, int]] = set()
    while (time.perf_counter() < deadline and len(path) > 2 and misses < patience
           and attempts < max_attempts):
        n = len(path)
        if len(failed) >= (n - 1) * (n - 2) // 2:  # every pair (i, j >= i + 2) failed
            break
        attempts += 1
        i, j = sorted(int(x) for x in rng.choice(n, size=2, replace=False))
        if j - i < 2 or (i, j) in failed:
            misses += 1
            continue
        old = path_length(path[i: j + 1], space.distance)
        if space.distance(path[i], path[j]) < old - 1e-12 \
                and space.edge_free_fast(path[i], path[j]):
            path = np.vstack([path[: i + 1], path[j:]])
            origin = origin[: i + 1] + origin[j:]
            misses = 0
            failed.clear()
        else:
            failed.add((i, j))
            misses += 1
    return path, origin


def certify(path: Array, space: Space, original: Array | None = None,
            origin: list[int] | None = None) -> tuple[Array | None, str]:
    """``path`` (k, n) with every edge free by the space's guarantee, or None and why not.

    A path shortened from ``original`` (``origin``: the index in it of each configuration of
    ``path``) gets back the original stretch in place of an edge that does not certify, when
    that stretch does."""
    out, _, why = _certify(path, space, original, origin)
    return out, why


def _certify(path: Array, space: Space, original: Array | None,
             origin: list[int] | None) -> tuple[Array | None, int | None, str]:
    """:func:`certify`, and on failure the index ``e`` of the edge ``original[e] ->
    original[e + 1]`` that does not certify (None when the failing edge is not one of
    ``original``'s)."""
    path = np.asarray(path, dtype=float)
    out = [path[0]]
    hits = space.blocked_edges(path[:-1], path[1:])  # every edge at once where it batches
    for k in range(len(path) - 1):
        a, b = path[k], path[k + 1]
        hit = hits[k]
        if hit is None:
            out.append(b)
            continue
        why = f"{hit[1]} on an edge {np.max(np.abs(b - a)):.3f} rad long"
        if original is None or origin is None:
            return None, None, why
        if origin[k + 1] - origin[k] < 2:
            return None, origin[k], why
        stretch = np.asarray(original[origin[k]: origin[k + 1] + 1], dtype=float)
        for e, again in enumerate(space.blocked_edges(stretch[:-1], stretch[1:])):
            x, y = stretch[e], stretch[e + 1]
            if again is not None:
                return (None, origin[k] + e,
                        f"{again[1]} on an edge {np.max(np.abs(y - x)):.3f} rad long")
        out += list(stretch[1:])
    return np.asarray(out), None, ""


def shorten(path: Array, space: Space, rng: np.random.Generator,
            budget_s: float) -> tuple[Array | None, str]:
    """:func:`shortcut`, then :func:`certify` (an edge that does not certify gives back what
    it replaced): the path, or None and why it does not certify."""
    short, origin = _shortcut(path, space, rng, budget_s)
    return certify(short, space, path, origin)


def birrt(
    start: ArrayLike,
    space: Space,
    rng: np.random.Generator,
    *,
    goals: Sequence[ArrayLike] = (),
    goal_sampler: Callable[[np.random.Generator], Array | None] | None = None,
    step: float = 0.05,
    timeout_s: float = 10.0,
    shortcut_s: float = 1.0,
    goal_sample_probability: float = 0.1,
    max_iterations: int | None = None,
) -> PlanResult:
    """Plan a collision-free path from ``start`` to any goal configuration (Algorithm 1).

    ``goals`` are goal configurations; ``goal_sampler(rng)`` returns another one (or None) and
    is how goal poses enter: it samples their IK solutions. ``step`` is Extend's joint-space
    step (rad); ``timeout_s`` bounds the planning, ``shortcut_s`` the shortcutting, and
    ``max_iterations`` (if given) the iterations of Algorithm 1's loop: a budget in iterations
    ends the same way on any machine, where a time budget ends sooner on a slower one.
    """
    t0 = time.perf_counter()
    checks0 = space.checks
    q_start = np.asarray(start, dtype=float)

    short_time, short_checks = 0.0, 0  # spent shortening and certifying paths found

    def done(ok: bool, reason: str, raw: Array | None, path: Array | None, iterations: int,
             nodes: int) -> PlanResult:
        t_plan = time.perf_counter() - t0 - short_time
        checks = space.checks - checks0 - short_checks
        length = path_length(raw, space.distance) if raw is not None else float("nan")
        return PlanResult(ok, reason, path, raw, t_plan, short_time, length,
                          path_length(path, space.distance) if path is not None else float("nan"),
                          iterations, nodes, checks, short_checks)

    def shortened(raw: Array) -> tuple[Array | None, int | None, str]:
        """Shortcut ``raw`` (fast checks), then certify (a shortcut that does not certify gives
        back its stretch of ``raw``): the path, or None, the index of the edge of ``raw``
        that does not certify, and why."""
        nonlocal short_time, short_checks
        t1, c1 = time.perf_counter(), space.checks
        short, origin = _shortcut(raw, space, rng, shortcut_s)
        out = _certify(short, space, raw, origin)
        short_time += time.perf_counter() - t1
        short_checks += space.checks - c1
        return out

    if space.collides(q_start):
        return done(False, "start configuration is in collision", None, None, 0, 0)
    start_tree, goal_tree = _Tree(space.n), _Tree(space.n)
    start_tree.add(q_start, -1)
    for g in goals:
        g = np.asarray(g, dtype=float)
        if space.collides(g):
            continue
        if space.edge_free_fast(q_start, g) and space.edge_free(q_start, g):  # straight first
            straight = np.vstack([q_start, g])
            return done(True, "", straight, straight, 0, 2)
        goal_tree.add(g, -1)
    if len(goal_tree) == 0 and goal_sampler is None:
        return done(False, "every goal configuration is in collision", None, None, 0, 1)

    trees = [start_tree, goal_tree]  # trees[0] is the one extended toward the sample
    iterations = 0
    while time.perf_counter() - t0 < timeout_s and (max_iterations is None
                                                    or iterations < max_iterations):
        iterations += 1
        if goal_sampler is not None and (len(goal_tree) == 0
                                         or rng.random() < goal_sample_probability):
            g = goal_sampler(rng)
            if g is not None and not space.collides(np.asarray(g, dtype=float)):
                goal_tree.add(np.asarray(g, dtype=float), -1)
            continue
        a, b = trees
        q_rand = space.sample(rng)
        reach_a = _extend(space, a, a.nearest(space, q_rand), q_rand, step)
        q_a = a.nodes[reach_a]
        reach_b = _extend(space, b, b.nearest(space, q_a), q_a, step)
        if space.distance(b.nodes[reach_b], q_a) < 1e-9:
            first, last = (a, b) if a is start_tree else (b, a)
            reach = {id(a): reach_a, id(b): reach_b}
            head = first.branch_nodes(reach[id(first)])[::-1]  # root ... meeting node
            tail = last.branch_nodes(reach[id(last)])  # meeting node ... root
            raw = np.vstack([first.nodes[head], last.nodes[tail[1:]]])
            path, bad, _ = shortened(raw)
            if path is not None:
                return done(True, "", raw, path, iterations, len(start_tree) + len(goal_tree))
            if bad is not None:  # cut the tree edge raw[bad] -> raw[bad + 1] and search on
                if bad < len(head) - 1:
                    first.cut(head[bad + 1])
                else:
                    last.cut(tail[bad + 1 - (len(head) - 1) - 1])
        trees = [b, a]  # swap
    budget = (f"{iterations} iterations (the iteration budget)" if iterations == max_iterations
              else f"timeout after {timeout_s:g} s: {iterations} iterations")
    reason = (f"no path after {budget}, trees of {len(start_tree)} (start) and "
              f"{len(goal_tree)} (goal) nodes")
    return done(False, reason, None, None, iterations, len(start_tree) + len(goal_tree))
