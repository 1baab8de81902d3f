"""Following a sequence of poses with IK: the solution nearest the previous configuration.

A solver that sweeps the redundancy on a grid (the analytic Panda IK) must change branch where
the seed's branch meets a joint limit; a single-start damped-least-squares step from the seed
moves every joint continuously instead. Built on :mod:`tooluse.world.ik.base` and
:mod:`tooluse.world.ik.dls` (neither imports this module).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.world.ik.base import IKSolver
from tooluse.world.ik.dls import DLSIK

__all__ = ["local_solver", "nearest_solution"]

Array = NDArray[np.float64]

_LOCAL_SOLVERS: weakref.WeakKeyDictionary[Any, IKSolver] = weakref.WeakKeyDictionary()


def local_solver(ik: IKSolver) -> IKSolver | None:
    """A single-start damped-least-squares solver on ``ik``'s model and link (``ik.model``,
    ``ik.link``), built once per solver; None when ``ik`` does not expose them. Started at a
    seed it converges to a nearby solution, moving every joint (the redundancy included)
    continuously."""
    local = _LOCAL_SOLVERS.get(ik)
    if local is None:
        model, link = getattr(ik, "model", None), getattr(ik, "link", None)
        if model is None or link is None:
            return None
        local = _LOCAL_SOLVERS[ik] = DLSIK(model, link, batch=1, restarts=1)
    return local


def nearest_solution(ik: IKSolver, rng: np.random.Generator, max_step: float | None = None
                     ) -> Callable[[Array, Array], Array | None]:
    """``f(T, seed)``: the IK solution of ``T`` nearest ``seed``, or None (for following a
    sequence of poses with each solution seeded from the last).

    With ``max_step`` (rad), a nearest solution that is more than ``max_step`` (max-norm) from
    the seed (a solver that sweeps the redundancy on a grid, for example, must change branch
    where the seed's branch meets a joint limit) is replaced, when possible, by the local
    solver's (:func:`local_solver`) solution started at the seed."""
    local = local_solver(ik) if max_step is not None else None

    def solve(T: Array, seed: Array) -> Array | None:
        result = ik.solve(T, rng, seed=seed, max_solutions=1)
        q = result.solutions[0] if result.ok else None
        if local is None or max_step is None or (
                q is not None and float(np.max(np.abs(q - seed))) <= max_step):
            return q
        near = local.solve(T, rng, seed=seed, max_solutions=1)
        if near.ok and float(np.max(np.abs(near.solutions[0] - seed))) <= max_step:
            return near.solutions[0]
        return q
    return solve
