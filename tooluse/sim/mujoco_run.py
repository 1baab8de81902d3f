"""Executing a plan, or holding a configuration, in MuJoCo (:class:`~tooluse.sim.mujoco_world.
MjWorld`): the same timing law (:mod:`tooluse.model.timing`), steps (:mod:`tooluse.sim.steps`),
load (:mod:`tooluse.sim.loads`) and result (:class:`~tooluse.sim.result.SimResult`) as the
PyBullet execution, in another simulator's dynamics and solver.

With ``contact="fixed"`` the tool is a body of the hand: it cannot move in it, so ``slip`` is
never set and ``max_slip_mm``, ``max_slip_deg`` are 0. With ``contact="friction"`` it rests
still in its holder until the gripper closes, the pads then hold it by MuJoCo's friction
contact (``MjWorld(contact="friction")``) and ``slip`` is the tool moving more than
``SLIP_MM`` or ``SLIP_DEG`` in the hand from where it settled, as in PyBullet; when the gripper
opens, the tool is held still where it is. Each step of PyBullet's 1/240 s is four of
MuJoCo's (as many as PyBullet's friction steps); the trace samples the same instants. The
task wrench is applied to the tool body, which carries it to the arm as the rigid-body statics
do. Units: s, rad, N·m, N; poses 4x4 in the world frame.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import mujoco
import numpy as np
from numpy.typing import NDArray

from tooluse.engine.plan_file import PlanFile, plan_task, planned_action
from tooluse.geometry.se3 import invert
from tooluse.model.timing import RAMP_S, SETTLE_S, SPEED_RAD_S
from tooluse.sim.loads import part_load
from tooluse.sim.mujoco_world import MJ_DT, MjWorld
from tooluse.sim.result import ExecutionLog, SimResult, hand_slip
from tooluse.sim.steps import TimedRunner, run_execution
from tooluse.spec.findings import OptionError
from tooluse.spec.resolve import LoadedTask
from tooluse.world.poses import grip_width

__all__ = ["STEPS_PER_TRACE", "MujocoFrictionHold", "mujoco_holds", "simulate_plan_mujoco"]

Array = NDArray[np.float64]

STEPS_PER_TRACE = 4
"""MuJoCo steps per PyBullet step (1/240 s): ``record_every`` counts PyBullet steps."""
PROGRESS_STEPS = 240 * STEPS_PER_TRACE
"""Steps between two calls of ``progress`` (one simulated second, reported as PyBullet's 240
steps: :func:`~tooluse.sim.execute.simulation_steps` counts the total in those)."""


class _MjRunner(TimedRunner):
    """One execution's state on an :class:`MjWorld` (the :class:`~tooluse.sim.steps.Runner`
    of MuJoCo)."""

    def __init__(self, mj: MjWorld, plan: PlanFile | None, wrench_scale: float, speed: float,
                 record_every: int) -> None:
        self.mj = mj
        super().__init__(mj.loaded, plan, wrench_scale, speed, MJ_DT, mj.limits,
                         max(1, record_every) * STEPS_PER_TRACE)
        self.fingers = self.loaded.finger_values(self.loaded.robot.gripper.max_opening_m)
        self.settled: Array | None = None  # friction: the tool in the hand once it settled
        mj.set_arm(self.q_cmd, self.fingers)

    def step(self) -> None:
        mj = self.mj
        wrench = np.zeros(6)
        point: Array | None = None
        if self.extra is not None:  # a constant wrench at a point of the tool (a hold)
            point_tool, wrench = self.extra
            point = (mj.tool_pose() @ np.append(point_tool, 1.0))[:3]
        elif self.action is not None:
            T_action = mj.tool_pose() @ self.T_tool_action
            wrench, point = part_load(self.plan, self.action, T_action, mj.ee_pose())
            wrench = self.ramp() * self.scale * wrench
        tau = mj.step(mj.pd_torques(self.q_cmd, self.qd_cmd), self.fingers,
                      wrench if point is not None else None, point)
        self.t += MJ_DT
        self.steps += 1
        if mj.diverged:  # MuJoCo reset its state: nothing after this is the execution
            if self.log.unstable_time is None:
                self.log.unstable_time = self.t
            return
        if self.progress is not None and self.steps % PROGRESS_STEPS == 0:
            # in the steps simulation_steps counts: PyBullet's 240 Hz, or 960 Hz in friction
            unit = 1 if mj.contact == "friction" else STEPS_PER_TRACE
            self.progress(self.path_name or "", PROGRESS_STEPS // unit)
        q_ref = self.q_cmd if self.q_ref is None else self.q_ref
        slip = (0.0, 0.0)  # with the fixed grasp the tool is a body of the hand
        if mj.contact == "friction" and self.held is not None:
            ref = self.settled if self.settled is not None else self.held
            slip = hand_slip(ref, mj.ee_pose(), mj.tool_pose())
        self.log.observe(self.steps, self.t, self.path_name, mj.arm_q(), q_ref, tau, wrench,
                         slip)

    def close_gripper(self, grasp: str, opening: float | None) -> None:
        assert self.plan is not None
        g = self.plan.values[grasp]
        self.close_grasp(invert(np.asarray(g.T_tool_ee, dtype=float)), opening)  # type: ignore[union-attr]

    def close_grasp(self, T_ee_tool: Array, opening: float | None) -> None:
        """Take the tool at ``T_ee_tool`` (the grasp the model was built with), the pads at
        the handle's width."""
        T_ee_tool = np.asarray(T_ee_tool, dtype=float)
        if not np.allclose(T_ee_tool, self.mj.T_ee_tool, atol=1e-9):
            raise ValueError("close_grasp: not the grasp this MuJoCo model was built for")
        handle = self.loaded.tool.handle
        width = opening if opening is not None else grip_width(
            handle.pose.matrix(), handle.size_m, T_ee_tool)
        self.held = T_ee_tool
        self.fingers = self.loaded.finger_values(width)
        if self.mj.contact == "friction":  # the pads on the handle, then the grip
            self.mj.set_arm(self.mj.arm_q(), self.fingers)
            self.mj.rest_tool(None)
            self.mj.set_tool_pose(self.mj.ee_pose() @ T_ee_tool)
            self.mj.closing = True
            self.settled = None
            self.hold(SETTLE_S)
            self.settled = np.linalg.solve(self.mj.ee_pose(), self.mj.tool_pose())
            self.log.max_slip = (0.0, 0.0)
            return
        self.mj.hold_tool(True)
        self.hold(SETTLE_S)

    def open_gripper(self) -> None:
        if self.mj.contact == "friction":  # the tool put down where it is
            self.mj.rest_tool(self.mj.tool_pose())
            self.mj.closing = False
            self.settled = None
        else:
            self.mj.hold_tool(False)
        self.held = None
        self.fingers = self.loaded.finger_values(self.loaded.robot.gripper.max_opening_m)
        self.hold(SETTLE_S)


def simulate_plan_mujoco(plan: PlanFile, *, wrench_scale: float = 1.0,
                         speed_rad_s: float = SPEED_RAD_S, record_every: int = 4,
                         contact: str = "fixed", loaded: LoadedTask | None = None,
                         progress: Callable[[str, int], None] | None = None) -> SimResult:
    """Execute ``plan`` in MuJoCo (module doc), as :func:`~tooluse.sim.execute.simulate_plan`
    does in PyBullet, the same arguments and result."""
    if contact not in ("fixed", "friction"):
        raise OptionError("contact", contact, "expected fixed (the tool a body of the hand) "
                          "or friction (the pads hold it by friction)")
    if not (math.isfinite(wrench_scale) and wrench_scale >= 0):
        raise OptionError("wrench_scale", wrench_scale, "expected a finite number >= 0")
    if not (math.isfinite(speed_rad_s) and 0 < speed_rad_s <= 5):
        raise OptionError("speed_rad_s", speed_rad_s, "expected a number in (0, 5] rad/s")
    loaded = loaded or plan_task(plan)
    t0 = time.perf_counter()
    T_ee_tool = planned_action(plan, loaded).T_ee_tool
    r = _MjRunner(MjWorld(loaded, T_ee_tool, contact), plan, wrench_scale, speed_rad_s,
                  record_every)
    r.progress = progress
    completed = run_execution(plan, r)
    return r.log.result(completed, r.t, time.perf_counter() - t0, wrench_scale, contact,
                        "mujoco")


def mujoco_holds(loaded: LoadedTask, Q: Array, T_ee_tool: Array, points_tool: Array,
                 wrenches_world: Array, seconds: float = 0.5) -> Array:
    """The arm's motor torques (k, n) N·m after ``seconds`` of holding each configuration of
    ``Q`` (k, n) still in MuJoCo, the tool welded at ``T_ee_tool``, under constant
    ``wrenches_world`` (k, 6) ([f, m], world axes) at ``points_tool`` ((k, 3) or (3,), tool
    frame, m): MuJoCo's answer to the rigid-body statics (as
    :func:`~tooluse.sim.execute.simulated_holds` is PyBullet's)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    W = np.atleast_2d(np.asarray(wrenches_world, dtype=float))
    P = np.broadcast_to(np.asarray(points_tool, dtype=float), (len(Q), 3))
    T_ee_tool = np.asarray(T_ee_tool, dtype=float)
    mj = MjWorld(loaded, T_ee_tool)
    r = _MjRunner(mj, None, 1.0, 0.5, 1)
    mj.hold_tool(True)
    out = np.zeros_like(Q)
    for i, (q, w, p) in enumerate(zip(Q, W, P, strict=True)):
        r.q_cmd = q.copy()
        mj.set_arm(q, r.fingers)
        r.extra = (np.asarray(p, dtype=float), np.asarray(w, dtype=float))
        r.hold(seconds)
        out[i] = mj.data.actuator_force[mj.arm_act]
    return out


class MujocoFrictionHold:
    """:class:`~tooluse.sim.execute.FrictionHold` in MuJoCo: one grasp held by friction
    (``MjWorld(contact="friction")``: the pads' meshes on the tool's convex parts, the grip
    force on the fingers) at configuration ``q`` (rad), settled for ``SETTLE_S`` and that
    state saved; each :meth:`slip` starts from it."""

    engine = "mujoco"
    _STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # everything the next step reads

    def __init__(self, loaded: LoadedTask, q: Array, T_ee_tool: Array) -> None:
        T_ee_tool = np.asarray(T_ee_tool, dtype=float)
        self.mj = mj = MjWorld(loaded, T_ee_tool, contact="friction")
        r = _MjRunner(mj, None, 1.0, 0.5, 1)
        r.q_cmd = np.asarray(q, dtype=float).copy()
        mj.set_arm(r.q_cmd, r.fingers)
        r.close_grasp(T_ee_tool, None)
        self.state = self._save()
        self.runner, self.t0 = r, r.t

    def _save(self) -> Array:
        m, d = self.mj.model, self.mj.data
        out = np.empty(mujoco.mj_stateSize(m, self._STATE))
        mujoco.mj_getState(m, d, out, self._STATE)
        return out

    def slip(self, point_tool: Array, wrench_world: Array, seconds: float,
             stop: float = math.inf) -> tuple[float, float]:
        """:meth:`~tooluse.sim.execute.FrictionHold.slip` in MuJoCo (mm, degrees)."""
        r, m, d = self.runner, self.mj.model, self.mj.data
        mujoco.mj_setState(m, d, self.state, self._STATE)
        mujoco.mj_forward(m, d)
        r.t, r.log = self.t0, ExecutionLog(r.log.limits, 1 << 62)  # no trace
        w, p = np.asarray(wrench_world, dtype=float), np.asarray(point_tool, dtype=float)
        r.qd_cmd = np.zeros(len(r.q_cmd))
        for k in range(round(seconds / MJ_DT)):
            r.extra = (p, w * min(1.0, (k + 1) * MJ_DT / RAMP_S))
            r.step()
            if max(r.log.max_slip) > stop:  # slipped past any threshold: no need to go on
                break
        return r.log.max_slip

    def close(self) -> None:
        pass

    def __enter__(self) -> MujocoFrictionHold:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
