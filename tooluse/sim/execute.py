"""Executing a plan in PyBullet's dynamics: stepping, not kinematic resets.

The plan's World (its own PyBullet client, loaded from the plan's task) runs with gravity at
``DT`` = 1/240 s per step. The arm's joints are driven by PyBullet's position motors (the
joint's commanded position and velocity along the path, each motor's force capped at the
joint's torque limit, from the URDF effort unless the robot spec overrides), so a joint that
needs more than its limit saturates: a **torque fault** is a step where some joint's applied
torque reaches ``FAULT_RATIO`` of its limit. Each path of the plan's execution order is timed
by a trapezoidal profile of its arc length between the points where it turns (where it
stops), the fastest joint at most ``speed_rad_s`` and ``ACCEL_RAD_S2`` (so the motion is
close to quasi-static, where C2's model applies). PyBullet's position motor takes the target
position for the start of the step and the target velocity for the step, so it is sent the
profile at the step's start; the **tracking error** is the largest joint deviation, after a
step, from where the profile is at that instant. During the action the task wrench ramps up
over its first ``RAMP_S`` (the tool meets the part), holds at the level planned for, times
``wrench_scale``, and after the action's last waypoint ramps off over ``RAMP_S``, the arm
still.

The tool is a second body built here with the spec's mass, centre of mass and principal
inertia (the World's own tool body carries its collision parts with the COM at the tool
frame; PyBullet's base frame is the inertial frame). Held with ``contact="fixed"`` (the
default): a fixed constraint from the hand at the plan's grasp, so the grasp cannot slip and
``slip`` is never set (the constraint's compliance is reported). With ``contact="friction"``
the tool carries its convex parts and only the two pads touch it: the fingers, geared to move
as one, are put on the handle and driven ``SQUEEZE_M`` further closed at the gripper's grip
force, friction ``mu`` (the tool's, else the gripper's) with torsional friction ``k mu``,
``k = 0.6 r`` as in eq. 4.1 (:data:`~tooluse.constraints.stability.TORSION_PER_RADIUS`);
steps of DT / 4 and 200 solver iterations keep the patch contacts from chattering; ``slip``
is the tool moving more than ``SLIP_MM`` or ``SLIP_DEG`` in the hand from the pose it settled
at after closing. Resting: a fixed constraint to the world. The plan was
certified collision-free kinematically and its contacts with the part stand for the task
wrench, so contacts are switched off here and the task wrench of the plan's level (times
``wrench_scale``) is applied at the tool's action frame on every step of the action, as the
part would (thesis §4.3: ``w_ext`` at the end effector through the grasp); with the fixed grasp
it is applied to the hand's link, which holds the tool rigidly (see ``_Runner._apply``).
Units: s, rad, N·m, N; poses 4x4 in the world frame.

Why one module over 400 lines: a plan's execution, a hold and a friction hold are one
stepping loop (:class:`_Runner`) on one World's client, sharing its motors, the tool body,
the applied wrench and the slip measurement; the timing law and the tool body are the parts
it steps.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.constraints.stability import TORSION_PER_RADIUS
from tooluse.engine.plan_file import PlanFile, plan_task
from tooluse.geometry.se3 import invert, matrix_to_quat_xyzw, quat_xyzw_to_matrix
from tooluse.model.timing import RAMP_S, SETTLE_S, SPEED_RAD_S, timed
from tooluse.sim.loads import part_load
from tooluse.sim.result import ExecutionLog, SimResult, hand_slip
from tooluse.sim.steps import TimedRunner, run_execution
from tooluse.spec.findings import OptionError
from tooluse.spec.resolve import LoadedTask
from tooluse.world.world import World

__all__ = [
    "DT",
    "FrictionHold",
    "SimTool",
    "friction_hold_slip",
    "simulate_plan",
    "simulated_hold",
    "simulated_holds",
    "simulation_steps",
]

Array = NDArray[np.float64]

DT = 1.0 / 240.0
"""Simulation step, s (PyBullet's default)."""
POSITION_GAIN, VELOCITY_GAIN = 0.3, 1.0
"""PyBullet position-motor gains (its ``positionGain``, ``velocityGain``): stiff enough that
the tracking error of a quasi-static path stays under a milliradian on the built-in tasks."""
FRICTION_STEPS_PER_DT, FRICTION_SOLVER_ITERATIONS = 4, 200
"""Friction contact: steps of DT / 4 (960 Hz) and 200 solver iterations, with which the
tool held by the pads stays within 0.01 mm and 0.06 degrees over 10 s with no load."""
SQUEEZE_M = 0.01
"""Friction contact: how much further than the handle's width the pads are driven closed
(their position motors then push with the gripper's grip force), m."""
COUPLE_ARM_M = 0.05
"""Half the distance between the two forces that apply a moment as a couple, m."""
PROGRESS_STEPS = 240
"""Steps between two calls of :func:`simulate_plan`'s ``progress``."""


def _pose(T: Array) -> tuple[list[float], list[float]]:
    return T[:3, 3].tolist(), matrix_to_quat_xyzw(T[:3, :3]).tolist()


def _matrix(pos: Any, orn: Any) -> Array:
    T = np.eye(4)
    T[:3, :3] = quat_xyzw_to_matrix(orn)
    T[:3, 3] = pos
    return T


class SimTool:
    """The tool as a dynamic body of ``world``'s client: the spec's mass, COM and principal
    inertia; held by fixed constraints (to the hand or to the world), or, with ``collide``,
    carrying its convex parts so that the pads can hold it by friction."""

    def __init__(self, world: World, T_world_tool: Array, collide: bool = False) -> None:
        c, mass = world.client, world.loaded.tool.mass
        self.world = world
        I = np.asarray(mass.inertia_kg_m2, dtype=float)  # noqa: E741 - about the COM
        eig, axes = np.linalg.eigh(I)
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        self.T_tool_com = np.eye(4)
        self.T_tool_com[:3, :3] = axes
        self.T_tool_com[:3, 3] = mass.com_m
        pos, orn = _pose(T_world_tool @ self.T_tool_com)
        col = -1
        if collide:  # the tool's convex parts, placed in the body (= inertial) frame
            from tooluse.world.shapes import convex_decomposition

            inv_pos, inv_orn = _pose(invert(self.T_tool_com))
            col = c.createCollisionShape(
                c.GEOM_MESH, fileName=str(convex_decomposition(world.loaded.tool_mesh_file)),
                meshScale=[world.loaded.tool.mesh_scale] * 3, collisionFramePosition=inv_pos,
                collisionFrameOrientation=inv_orn)
        self.id = c.createMultiBody(baseMass=mass.mass_kg, baseCollisionShapeIndex=col,
                                    baseVisualShapeIndex=-1, basePosition=pos,
                                    baseOrientation=orn)
        c.changeDynamics(self.id, -1, localInertiaDiagonal=np.maximum(eig, 1e-9).tolist(),
                         linearDamping=0.0, angularDamping=0.0)
        self.constraint: int | None = None
        self.fix_to_world(T_world_tool)

    def pose(self) -> Array:
        """The tool frame in the world (4x4)."""
        pos, orn = self.world.client.getBasePositionAndOrientation(self.id)
        return _matrix(pos, orn) @ invert(self.T_tool_com)

    def release(self) -> None:
        if self.constraint is not None:
            self.world.client.removeConstraint(self.constraint)
            self.constraint = None

    def fix_to_world(self, T_world_tool: Array) -> None:
        """Hold the tool still at ``T_world_tool`` (resting)."""
        c = self.world.client
        self.release()
        pos, orn = _pose(T_world_tool @ self.T_tool_com)
        c.resetBasePositionAndOrientation(self.id, pos, orn)
        c.resetBaseVelocity(self.id, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        self.constraint = c.createConstraint(self.id, -1, -1, -1, c.JOINT_FIXED, [0, 0, 0],
                                             [0, 0, 0], pos, [0, 0, 0, 1], orn)
        c.changeConstraint(self.constraint, maxForce=1e5)

    def grasp(self, T_ee_tool: Array) -> None:
        """Hold the tool in the hand at ``T_ee_tool`` (a fixed constraint from the hand link's
        inertial frame, ``World.T_ee_com``)."""
        w, c = self.world, self.world.client
        self.release()
        ppos, porn = _pose(invert(w.T_ee_com) @ T_ee_tool @ self.T_tool_com)
        self.constraint = c.createConstraint(w.robot_id, w.ee_index, self.id, -1, c.JOINT_FIXED,
                                             [0, 0, 0], ppos, [0, 0, 0], porn, [0, 0, 0, 1])
        c.changeConstraint(self.constraint, maxForce=1e5)


class _Runner(TimedRunner):
    def __init__(self, world: World, plan: PlanFile | None, wrench_scale: float, speed: float,
                 record_every: int, contact: str = "fixed") -> None:
        self.w, self.c = world, world.client
        robot = world.loaded.robot
        if contact == "friction" and robot.gripper.opening.kind != "prismatic":
            raise OptionError(
                "contact", contact, f"robot {robot.name!r}: friction contact needs "
                f"prismatic fingers (its gripper's opening is a "
                f"{robot.gripper.opening.kind} of linked joints, which PyBullet "
                "does not couple, so no joint force is the grip force); it executes with "
                "the fixed grasp only (fixed)")
        self.arm = list(world.arm_indices)
        self.fingers = list(world.finger_indices)
        self.limits = np.asarray(world.torque_limits, dtype=float)
        dt = DT / FRICTION_STEPS_PER_DT if contact == "friction" else DT
        super().__init__(world.loaded, plan, wrench_scale, speed, dt, self.limits,
                         record_every * round(DT / dt))  # the same trace rate at either step
        self.finger_targets = list(world.finger_positions)
        self.contact = contact
        self.tool = SimTool(world, world.T_world_tool_rest, collide=contact == "friction")
        self.settled: Array | None = None  # friction: the tool in the hand once it settled
        self.grip_force = float(self.loaded.robot.gripper.max_grip_force_n)

    def setup(self) -> None:
        c, w = self.c, self.w
        bodies = [w.robot_id, w.tool_id, self.tool.id, *w.fixture_ids.values()]
        for b in bodies:  # the plan's contacts stand for the task wrench: no contacts here
            for link in range(-1, c.getNumJoints(b)):
                c.setCollisionFilterGroupMask(b, link, 0, 0)
        if self.contact == "friction":  # the pads' patch contacts chatter at 240 Hz and 50
            # solver iterations (the tool rocks by degrees with no load); not sub-steps,
            # which divide the motor torques PyBullet reports
            c.setPhysicsEngineParameter(numSolverIterations=FRICTION_SOLVER_ITERATIONS)
        if self.contact == "friction" and len(self.fingers) == 2:  # the pads move as one
            gear = c.createConstraint(w.robot_id, self.fingers[0], w.robot_id, self.fingers[1],
                                      c.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0])
            c.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=1000)
        if self.contact == "friction":  # only the pads touch the tool, with the grip's mu
            mu = float(self.loaded.friction_coefficient())
            spin = TORSION_PER_RADIUS * float(self.loaded.robot.gripper.pad_radius_m) * mu
            for j in self.fingers:
                c.setCollisionFilterPair(w.robot_id, self.tool.id, j, -1, 1)
                c.changeDynamics(w.robot_id, j, lateralFriction=mu, spinningFriction=spin)
            c.changeDynamics(self.tool.id, -1, lateralFriction=mu, spinningFriction=spin)
        c.changeDynamics(w.tool_id, -1, mass=0.0)  # the World's own tool body: static
        c.setGravity(0.0, 0.0, -9.81)
        c.setTimeStep(self.dt)
        for j, v in zip(self.arm, self.q_cmd, strict=True):
            c.resetJointState(w.robot_id, j, float(v), 0.0)
        for j, v in zip(self.fingers, self.finger_targets, strict=True):
            c.resetJointState(w.robot_id, j, float(v), 0.0)

    def ee_pose(self) -> Array:
        s = self.c.getLinkState(self.w.robot_id, self.w.ee_index, computeForwardKinematics=1)
        return _matrix(s[4], s[5])

    def step(self) -> None:
        c, w = self.c, self.w
        c.setJointMotorControlArray(w.robot_id, self.arm, c.POSITION_CONTROL,
                                    targetPositions=self.q_cmd.tolist(),
                                    targetVelocities=self.qd_cmd.tolist(),
                                    forces=self.limits.tolist(),
                                    positionGains=[POSITION_GAIN] * len(self.arm),
                                    velocityGains=[VELOCITY_GAIN] * len(self.arm))
        c.setJointMotorControlArray(w.robot_id, self.fingers, c.POSITION_CONTROL,
                                    targetPositions=self.finger_targets,
                                    forces=[self.grip_force] * len(self.fingers))
        wrench = np.zeros(6)
        if self.extra is not None:  # a constant wrench at a point of the tool (a hold)
            point_tool, wrench = self.extra
            point = (self.tool.pose() @ np.append(point_tool, 1.0))[:3]
            self._apply(wrench, point)
        elif self.action is not None:
            T_action = self.tool.pose() @ self.T_tool_action
            wrench, point = self._load(T_action)
            wrench = self.ramp() * self.scale * wrench
            self._apply(wrench, point)
        c.stepSimulation()
        self.t += self.dt
        self.steps += 1
        if self.progress is not None and self.steps % PROGRESS_STEPS == 0:
            self.progress(self.path_name or "", PROGRESS_STEPS)
        states = c.getJointStates(w.robot_id, self.arm)
        q = np.array([s[0] for s in states])
        tau = np.array([s[3] for s in states])
        q_ref = self.q_cmd if self.q_ref is None else self.q_ref
        slip = (0.0, 0.0)
        if self.held is not None:
            ref = self.settled if self.settled is not None else self.held
            slip = hand_slip(ref, self.ee_pose(), self.tool.pose())
        self.log.observe(self.steps, self.t, self.path_name, q, q_ref, tau, wrench, slip)

    def _load(self, T_action: Array) -> tuple[Array, Array]:
        assert self.action is not None
        return part_load(self.plan, self.action, T_action, self.w.fk(self.q_cmd))

    def _apply(self, wrench: Array, point: Array) -> None:
        """Apply ``wrench`` ([f, m], world axes) at ``point`` (world) to the hand, which holds
        the tool rigidly (the same statics as on the tool): the force at the point, the moment
        as a couple of forces at ``point +- a`` (a perpendicular to m). Not on the tool body:
        through PyBullet's fixed constraint a moment on the tool reaches the arm wrong (in a
        test it loaded joint 7 with 0.65 N·m where J^T m gives 0.04 N·m), while a moment on
        the hand's link gives J^T m exactly (and ``applyExternalTorque`` swaps its frames on
        a body's base in some releases: bullet3 issues 1949, 3950)."""
        c, body, link = self.c, self.w.robot_id, self.w.ee_index
        if self.contact == "friction":  # the pads must carry it: on the tool itself
            body, link = self.tool.id, -1
        c.applyExternalForce(body, link, wrench[:3].tolist(), point.tolist(), c.WORLD_FRAME)
        m = wrench[3:]
        norm = float(np.linalg.norm(m))
        if norm == 0.0:
            return
        e = np.cross(m, [1.0, 0.0, 0.0] if abs(m[0]) < 0.9 * norm else [0.0, 1.0, 0.0])
        a = COUPLE_ARM_M * e / np.linalg.norm(e)
        f = np.cross(m, a) / (2.0 * COUPLE_ARM_M**2)  # 2 a x f = m
        c.applyExternalForce(body, link, f.tolist(), (point + a).tolist(), c.WORLD_FRAME)
        c.applyExternalForce(body, link, (-f).tolist(), (point - a).tolist(), c.WORLD_FRAME)

    def close_gripper(self, grasp: str, opening: float | None) -> None:
        assert self.plan is not None
        g = self.plan.values[grasp]
        self.close_grasp(invert(np.asarray(g.T_tool_ee, dtype=float)),  # type: ignore[union-attr]
                         opening)

    def close_grasp(self, T_ee_tool: Array, opening: float | None) -> None:
        """Close the pads on the handle and hold the tool at ``T_ee_tool``: by a fixed
        constraint, or (friction) by the pads squeezing with the gripper's grip force, the
        pads put on the handle and driven ``SQUEEZE_M`` further closed; slip is then measured
        from the pose the tool settles at in ``SETTLE_S``."""
        T_ee_tool = np.asarray(T_ee_tool, dtype=float)
        self.tool.fix_to_world(self.ee_pose() @ T_ee_tool)
        width = opening if opening is not None else self.w.grip_width(T_ee_tool)
        self.held = T_ee_tool
        if self.contact == "friction":
            c = self.c
            for j, v in zip(self.fingers, self.w.finger_values(width), strict=True):
                c.resetJointState(self.w.robot_id, j, float(v), 0.0)
            self.finger_targets = self.w.finger_values(max(width - SQUEEZE_M, 0.0))
            self.grip_force = float(self.loaded.robot.gripper.grip_force_n)
            self.tool.release()
            self.settled = None
            self.hold(SETTLE_S)
            self.settled = invert(self.ee_pose()) @ self.tool.pose()
            self.log.max_slip = (0.0, 0.0)
            return
        self.finger_targets = self.w.finger_values(width)
        self.tool.grasp(T_ee_tool)
        self.hold(SETTLE_S)

    def open_gripper(self) -> None:
        self.tool.fix_to_world(self.tool.pose())
        self.held = None
        self.settled = None
        self.grip_force = float(self.loaded.robot.gripper.max_grip_force_n)
        self.finger_targets = self.w.finger_values(self.loaded.robot.gripper.max_opening_m)
        self.hold(SETTLE_S)


def simulated_holds(loaded: LoadedTask, Q: Array, T_ee_tool: Array, points_tool: Array,
                    wrenches_world: Array, seconds: float = 0.5) -> Array:
    """The joint torques (k, n) N·m the position motors apply after ``seconds`` of holding
    each configuration of ``Q`` (k, n) still, the tool held at ``T_ee_tool``, under constant
    ``wrenches_world`` (k, 6) ([f, m], N and N·m, world axes) at ``points_tool`` ((k, 3) or
    (3,), tool frame, m): the dynamics' answer to what :meth:`World.static_torques`
    predicts. One World; each hold starts at rest at its configuration."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    W = np.atleast_2d(np.asarray(wrenches_world, dtype=float))
    P = np.broadcast_to(np.asarray(points_tool, dtype=float), (len(Q), 3))
    out = np.zeros_like(Q)
    with World(loaded) as world:
        r = _Runner(world, None, 1.0, 0.5, 1)
        r.q_cmd = Q[0].copy()
        r.setup()
        r.close_grasp(T_ee_tool, None)
        c = world.client
        for i, (q, w, p) in enumerate(zip(Q, W, P, strict=True)):
            for j, v in zip(r.arm, q, strict=True):
                c.resetJointState(world.robot_id, j, float(v), 0.0)
            r.q_cmd = q.copy()
            r.tool.fix_to_world(r.ee_pose() @ np.asarray(T_ee_tool, dtype=float))
            r.tool.grasp(np.asarray(T_ee_tool, dtype=float))
            r.extra = (np.asarray(p, dtype=float), np.asarray(w, dtype=float))
            r.hold(seconds)
            out[i] = [s[3] for s in c.getJointStates(world.robot_id, r.arm)]
    return out


class FrictionHold:
    """One grasp held by friction at one configuration, ready to be loaded again and again:
    the World built, the pads closed on the handle at ``T_ee_tool`` (4x4) with the arm at
    ``q`` (rad), the tool settled for ``SETTLE_S``, and that state saved; each :meth:`slip`
    starts from it (PyBullet's ``restoreState``), so holds of one grasp are independent and
    replayable. Close it (or use it in a ``with``)."""

    engine = "pybullet"

    def __init__(self, loaded: LoadedTask, q: Array, T_ee_tool: Array) -> None:
        self.world = World(loaded)
        try:
            r = _Runner(self.world, None, 1.0, 0.5, 1, contact="friction")
            r.q_cmd = np.asarray(q, dtype=float).copy()
            r.setup()
            r.close_grasp(np.asarray(T_ee_tool, dtype=float), None)
            self.state = self.world.client.saveState()
        except BaseException:
            self.world.close()
            raise
        self.runner, self.t0 = r, r.t

    def slip(self, point_tool: Array, wrench_world: Array, seconds: float,
             stop: float = math.inf) -> tuple[float, float]:
        """How far (mm, degrees) the tool moves in the hand, from the pose it settled at,
        when ``wrench_world`` ([f, m], N and N·m, world axes) ramps up over ``RAMP_S`` on the
        tool at ``point_tool`` (tool frame, m) and then stays for the rest of ``seconds``:
        the largest of either over the hold, which ends early once either passes ``stop``
        (the largest is then past it)."""
        r = self.runner
        self.world.client.restoreState(self.state)
        r.t, r.log = self.t0, ExecutionLog(r.limits, 1 << 62)  # no trace
        w, p = np.asarray(wrench_world, dtype=float), np.asarray(point_tool, dtype=float)
        r.qd_cmd = np.zeros(len(r.arm))
        for k in range(round(seconds / r.dt)):
            r.extra = (p, w * min(1.0, (k + 1) * r.dt / RAMP_S))
            r.step()
            if max(r.log.max_slip) > stop:  # slipped past any threshold: no need to go on
                break
        return r.log.max_slip

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> FrictionHold:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def friction_hold_slip(loaded: LoadedTask, q: Array, T_ee_tool: Array, point_tool: Array,
                       wrench_world: Array, seconds: float = 1.5) -> tuple[float, float]:
    """:meth:`FrictionHold.slip` of one hold: the dynamics' answer to C0's limit surface."""
    with FrictionHold(loaded, q, T_ee_tool) as hold:
        return hold.slip(point_tool, wrench_world, seconds)


def simulated_hold(loaded: LoadedTask, q: Array, T_ee_tool: Array, point_tool: Array,
                   wrench_world: Array, seconds: float = 1.0) -> Array:
    """:func:`simulated_holds` of one configuration: the torques (n,) N·m."""
    return simulated_holds(loaded, np.asarray(q)[None], T_ee_tool, point_tool,
                           np.asarray(wrench_world)[None], seconds)[0]


def simulation_steps(plan: PlanFile, speed_rad_s: float = SPEED_RAD_S,
                     contact: str = "fixed") -> int:
    """The steps :func:`simulate_plan` takes to execute ``plan`` without a fault."""
    dt = DT / FRICTION_STEPS_PER_DT if contact == "friction" else DT
    settle, ramp = round(SETTLE_S / dt), round(RAMP_S / dt)
    n = 2 * settle
    for step in plan.execution:
        if step.step != "path":
            n += settle
            continue
        v = plan.values[step.variable or ""]
        duration, _ = timed(np.asarray(v.joint_path, dtype=float), speed_rad_s)  # type: ignore[union-attr]
        n += math.ceil(duration / dt) + (ramp if v.kind == "action" else 0)
    return n


def simulate_plan(plan: PlanFile, *, wrench_scale: float = 1.0, speed_rad_s: float = SPEED_RAD_S,
                  record_every: int = 4, contact: str = "fixed",
                  loaded: LoadedTask | None = None,
                  progress: Callable[[str, int], None] | None = None) -> SimResult:
    """Execute ``plan`` in dynamics (see the module docstring); stops at the first torque
    fault. With the fixed grasp ``slip`` is never set (``max_slip_mm``, ``max_slip_deg``
    measure the constraint's compliance). ``speed_rad_s``: the fastest joint's peak speed;
    ``record_every``: steps between trace samples; ``loaded``: the task as planned when it is
    not the plan's task file as it stands (e.g. with a wrench level added); ``progress``:
    called as ``progress(path, k)`` after every ``k`` = :data:`PROGRESS_STEPS` steps (of
    :func:`simulation_steps` in all), ``path`` the variable being executed or ""."""
    if contact not in ("fixed", "friction"):
        raise OptionError("contact", contact, "expected fixed (a fixed constraint holds the "
                          "tool in the hand) or friction (the pads hold it by friction)")
    if not (math.isfinite(wrench_scale) and wrench_scale >= 0):
        raise OptionError("wrench_scale", wrench_scale, "expected a finite number >= 0")
    if not (math.isfinite(speed_rad_s) and 0 < speed_rad_s <= 5):
        raise OptionError("speed_rad_s", speed_rad_s, "expected a number in (0, 5] rad/s")
    loaded = loaded or plan_task(plan)
    t0 = time.perf_counter()
    with World(loaded) as world:
        r = _Runner(world, plan, wrench_scale, speed_rad_s, max(1, record_every), contact)
        r.progress = progress
        r.setup()
        completed = run_execution(plan, r)
        return r.log.result(completed, r.t, time.perf_counter() - t0, wrench_scale, contact,
                            "pybullet")
