"""The PyBullet baseline: ``calculateInverseKinematics`` on the World's robot, iterated.

PyBullet's IK (damped least squares with a null space pulling towards ``restPoses`` inside
``lowerLimits``/``upperLimits``/``jointRanges``) works from the robot's current joint state and
returns one value per movable joint: here the 7 arm joints and the 2 fingers (9 entries, in
PyBullet joint-index order). One attempt puts the robot at a start configuration, then calls
the IK, writes the result back into the joint state and calls again (with the null space's rest
pose moved to the current configuration), up to ``refinements`` times, until the numpy FK of
the arm part is within tolerance and inside the limits. The first attempt starts from the seed
(or the world's current configuration), the others from random configurations inside the
limits, up to ``attempts``. The world's configuration is restored afterwards
(``world.set_configuration(world.q)``), so ``world.q`` and the PyBullet state are what they
were.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from tooluse.errors import ToolUseError
from tooluse.geometry.se3 import matrix_to_quat_xyzw
from tooluse.world.ik.base import (
    IKResult,
    check_query,
    order_and_select,
    random_configurations,
    within_tolerance,
)
from tooluse.world.kinematics import KinematicModel

if TYPE_CHECKING:
    from tooluse.world.world import World

__all__ = ["PyBulletIK"]

Array = NDArray[np.float64]


class PyBulletIK:
    """PyBullet's null-space IK with iteration and random restarts (the baseline).

    Options: ``attempts`` (start configurations, default 20), ``refinements`` (IK calls per
    attempt, each from the previous result, default 5), and PyBullet's own per-call settings
    ``max_iterations`` (default 100) and ``residual_threshold`` (m, on the position only;
    default 1e-5, below the 1e-4 m acceptance tolerance).
    """

    name = "pybullet"

    def __init__(self, world: World, model: KinematicModel, link: str, *, attempts: int = 20,
                 refinements: int = 5, max_iterations: int = 100,
                 residual_threshold: float = 1e-5) -> None:
        if link not in world.link_index or world.link_index[link] < 0:
            raise ToolUseError(f"pybullet IK: unknown end-effector link {link!r}")
        if attempts < 1 or refinements < 1:
            raise ToolUseError(f"pybullet IK: attempts and refinements must be >= 1, got "
                               f"{attempts}, {refinements}")
        self.world, self.model, self.link = world, model, link
        self.attempts, self.refinements = int(attempts), int(refinements)
        self.max_iterations, self.residual_threshold = int(max_iterations), \
            float(residual_threshold)
        c = world.client
        self._ee = world.link_index[link]
        # PyBullet's IK vectors have one entry per movable (non-fixed) joint, in index order
        import pybullet

        movable = [j for j in range(c.getNumJoints(world.robot_id))
                   if c.getJointInfo(world.robot_id, j)[2] != pybullet.JOINT_FIXED]
        arm = [world.joint_index[name] for name in model.arm_joints]
        missing = [j for j in arm if j not in movable]
        if missing:
            raise ToolUseError(f"pybullet IK: arm joints {missing} are not movable in PyBullet")
        self._movable = movable
        self._arm_pos = np.array([movable.index(j) for j in arm])  # arm entries in IK vectors
        self._arm_joints = arm
        lower, upper, rest = [], [], []
        for j in movable:
            info = c.getJointInfo(world.robot_id, j)
            lo, hi = float(info[8]), float(info[9])
            if hi < lo:  # PyBullet marks unlimited joints with lower > upper
                lo, hi = -np.pi, np.pi
            lower.append(lo)
            upper.append(hi)
            rest.append(0.5 * (lo + hi))
        self._lower = np.array(lower)
        self._upper = np.array(upper)
        self._rest = np.array(rest)
        # the other movable joints (the fingers) are held at the world's finger positions
        self._finger_joints = [world.joint_index[name]
                               for name in world.loaded.robot.gripper.finger_joints]
        self._others = [j for j in movable if j not in arm]

    def _set_arm(self, q: Array) -> None:
        c, body = self.world.client, self.world.robot_id
        for j, v in zip(self._arm_joints, q, strict=True):
            c.resetJointState(body, j, float(v))

    def _set_others(self) -> None:
        """Hold the non-arm movable joints (fingers) at the world's values."""
        c, body = self.world.client, self.world.robot_id
        fingers = dict(zip(self._finger_joints, self.world.finger_positions, strict=True))
        for j in self._others:
            c.resetJointState(body, j, float(fingers.get(j, 0.0)))

    def solve(self, T_target: np.ndarray, rng: np.random.Generator,
              seed: np.ndarray | None = None, max_solutions: int = 1) -> IKResult:
        """Solutions (k, 7) for the end-effector world pose ``T_target`` (4x4); see the
        module doc. ``seed`` (7,) rad is the first start; the world's configuration is left as
        it was."""
        n = self.model.n
        T, seed, bad = check_query(T_target, seed, n)
        if bad is not None:
            return bad
        pos = T[:3, 3].tolist()
        orn = matrix_to_quat_xyzw(T[:3, :3]).tolist()
        lower, upper = self._lower.tolist(), self._upper.tolist()
        ranges = (self._upper - self._lower).tolist()
        c, body = self.world.client, self.world.robot_id
        lo, hi = self.model.lower, self.model.upper
        found: list[Array] = []
        evaluations = 0
        try:
            self._set_others()
            starts = random_configurations(self.model, rng, self.attempts)
            starts[0] = np.clip(seed if seed is not None else self.world.q, lo, hi)
            for start in starts:
                self._set_arm(start)
                q = start
                rest = self._rest.copy()
                for _ in range(self.refinements):
                    # the null space pulls towards the current configuration: towards a fixed
                    # rest pose PyBullet's solutions stay centimetres off the target
                    rest[self._arm_pos] = q
                    sol = c.calculateInverseKinematics(
                        body, self._ee, pos, orn, lowerLimits=lower, upperLimits=upper,
                        jointRanges=ranges, restPoses=rest.tolist(),
                        maxNumIterations=self.max_iterations,
                        residualThreshold=self.residual_threshold)
                    q = np.asarray(sol, dtype=float)[self._arm_pos]
                    evaluations += 1
                    inside = bool(np.all((q >= lo) & (q <= hi)))
                    if inside and bool(within_tolerance(self.model.fk(q, self.link), T)):
                        found.append(q)
                        break
                    self._set_arm(q)
                if len(order_and_select(np.array(found).reshape(-1, n), None, max_solutions)) \
                        >= max_solutions:
                    break
        finally:
            self.world.set_configuration(self.world.q)
        sols = order_and_select(np.array(found).reshape(-1, n), seed, max_solutions, rng)
        if len(sols):
            return IKResult(sols, "", evaluations)
        return IKResult(np.empty((0, n)),
                        f"no solution within joint limits and tolerance after {self.attempts} "
                        f"attempts of {self.refinements} PyBullet IK calls; the target may be "
                        f"out of reach", evaluations)
