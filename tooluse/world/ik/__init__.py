"""Inverse kinematics: solvers for the end-effector pose, and a registry to build them by name.

Solvers (all implement :class:`~tooluse.world.ik.base.IKSolver`):

- ``analytic``: closed-form Panda IK with q7 as the free parameter (He & Liu 2021), vectorised
  over a q7 grid; refuses robots that do not have the Panda's kinematic structure.
- ``dls``: batched damped least squares with adaptive damping and restarts; any robot.
- ``pybullet``: PyBullet's ``calculateInverseKinematics`` with restarts; needs a World. The
  baseline.
- ``fast``: ``analytic`` when the robot has the Panda structure, else ``dls``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from tooluse.errors import ToolUseError
from tooluse.world.ik.analytic_panda import AnalyticPandaIK, PandaGeometry, derive_panda_geometry
from tooluse.world.ik.base import (
    DISTINCT_TOL_RAD,
    ORIENTATION_TOL_RAD,
    POSITION_TOL_M,
    IKResult,
    IKSolver,
    pose_error,
)
from tooluse.world.ik.dls import DLSIK
from tooluse.world.ik.pybullet_ik import PyBulletIK
from tooluse.world.kinematics import KinematicModel

if TYPE_CHECKING:
    from tooluse.world.world import World

__all__ = [
    "DISTINCT_TOL_RAD",
    "DLSIK",
    "IK_SOLVERS",
    "ORIENTATION_TOL_RAD",
    "POSITION_TOL_M",
    "AnalyticPandaIK",
    "IKResult",
    "IKSolver",
    "PandaGeometry",
    "PyBulletIK",
    "derive_panda_geometry",
    "make_ik_solver",
    "pose_error",
]

Factory = Callable[..., IKSolver]


def _analytic(*, model: KinematicModel, link: str, world: World | None = None,
              **options: Any) -> IKSolver:
    return AnalyticPandaIK(model, link, **options)


def _dls(*, model: KinematicModel, link: str, world: World | None = None,
         **options: Any) -> IKSolver:
    return DLSIK(model, link, **options)


def _pybullet(*, model: KinematicModel, link: str, world: World | None = None,
              **options: Any) -> IKSolver:
    if world is None:
        raise ToolUseError("IK solver 'pybullet' needs a World (its PyBullet client and robot); "
                           "pass world=...")
    return PyBulletIK(world, model, link, **options)


def _fast(*, model: KinematicModel, link: str, world: World | None = None,
          **options: Any) -> IKSolver:
    try:
        return AnalyticPandaIK(model, link, **options)
    except ToolUseError:
        try:
            model.link_index(link)
        except ValueError as exc:
            raise ToolUseError(str(exc)) from None
        return DLSIK(model, link)


IK_SOLVERS: dict[str, Factory] = {
    "analytic": _analytic,
    "dls": _dls,
    "fast": _fast,
    "pybullet": _pybullet,
}


def make_ik_solver(name: str, *, model: KinematicModel, link: str, world: World | None = None,
                   **options: Any) -> IKSolver:
    """Build the IK solver ``name`` for end-effector ``link`` of ``model``.

    ``options`` go to the solver's constructor (e.g. ``grids`` for analytic, ``batch`` for dls,
    ``attempts`` for pybullet). ToolUseError for an unknown name (listing the valid ones), for
    ``pybullet`` without a ``world``, and for ``analytic`` on a robot without the Panda
    structure (saying why).
    """
    factory = IK_SOLVERS.get(name)
    if factory is None:
        raise ToolUseError(f"unknown IK solver {name!r}; valid: {', '.join(sorted(IK_SOLVERS))}")
    return factory(model=model, link=link, world=world, **options)
