"""The :class:`World`: one PyBullet client (DIRECT) holding the robot, the tool and the scene.

The World owns every PyBullet client of tooluse. It is built from a
:class:`~tooluse.spec.resolve.LoadedTask` and passed explicitly to whatever needs it; several
worlds can live in one process (each has its own client, never the global default one). The
sim layer drives a World's client in dynamics (motors, stepping, constraints, forces) and
renders with it, through the ids the World gives: ``robot_id``, ``tool_id``, ``fixture_ids``,
``arm_indices``, ``finger_indices``, ``ee_index`` and ``T_ee_com``.

Kinematics (FK, Jacobians, gravity torques) come from the numpy
:class:`~tooluse.world.kinematics.KinematicModel`; PyBullet is used for collision checking and
as the reference the kinematics are tested against.

Collision bodies are named ``robot.<link>``, ``tool`` and the fixture names. A contact counts as
a collision when its signed distance is below ``-tolerance`` (default 0: touching is allowed,
penetrating is not), unless the pair is allowed: the robot spec's allowed self-collisions
always, the finger links against a held tool always, and the pairs a stage allows.

Why one module over 400 lines: the World is one object, the owner of the client; its
configuration, tool holding and collision queries share its private state (body and link
ids, the collision filters in force, the held grasp). Loading the bodies
(:mod:`~tooluse.world.loading`), body names and contacts (:mod:`~tooluse.world.contacts`) and
the pose composition at the PyBullet boundary (:mod:`~tooluse.world.poses`) live apart.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.geometry.se3 import (
    invert,
    make_pose,
    matrix_to_quat_xyzw,
    quat_xyzw_to_matrix,
)
from tooluse.spec.resolve import LoadedTask
from tooluse.world.bound import BOUND_CAP_M, ClearanceBound
from tooluse.world.clearance import ROBOT_HULL_MARGIN_M, Clearance, link_radii
from tooluse.world.contacts import ROBOT, TOOL, Contact, pair_allowed
from tooluse.world.kinematics import KinematicModel, Payload
from tooluse.world.loading import load_fixture, load_tool, robot_urdf
from tooluse.world.meter import Meter
from tooluse.world.poses import compose_xyzw, grip_width
from tooluse.world.quiet import quiet_stdout
from tooluse.world.shapes import convex_decomposition, read_obj_parts

__all__ = ["REST_PENETRATION_M", "Contact", "World", "pair_allowed", "tool_grasp"]

Array = NDArray[np.float64]
Pair = tuple[int, int, int, int]  # (body_a, link_a, body_b, link_b) of a contact

REST_PENETRATION_M = 1e-4
"""The tool at rest sits on its holder's pocket floor, touching nothing else: a contact with
another fixture deeper than this (m) is a scene error."""


class World:
    """PyBullet world of one task: robot, tool and fixtures, with kinematics and collisions."""

    def __init__(self, loaded: LoadedTask, *, finger_opening_m: float | None = None,
                 gui: bool = False) -> None:
        """Load the task's robot, tool (resting in its holder) and fixtures.

        ``finger_opening_m`` is the distance between the pads (default: fully open); ``gui``
        connects PyBullet's GUI instead of DIRECT (it needs a display).
        """
        with quiet_stdout(stderr=True):  # PyBullet's build time on import, argv on connect
            import pybullet
            from pybullet_utils.bullet_client import BulletClient

            self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        self.loaded = loaded
        robot = loaded.robot
        self._p = pybullet
        c = self.client
        # the calls of every collision query, bound once (BulletClient builds a partial per
        # attribute access)
        self._reset_joints = c.resetJointStatesMultiDof
        self._link_state = c.getLinkState
        self._reset_base = c.resetBasePositionAndOrientation
        self._detect = c.performCollisionDetection
        self._contact_points = c.getContactPoints
        c.setGravity(0.0, 0.0, -9.81)
        T_base = robot.base_pose.matrix()
        self.robot_id = c.loadURDF(
            str(robot_urdf(loaded)), basePosition=T_base[:3, 3].tolist(),
            baseOrientation=matrix_to_quat_xyzw(T_base[:3, :3]).tolist(), useFixedBase=True,
            # the file's inertias (as MuJoCo reads them), not ones PyBullet computes from the
            # collision shapes: both simulators run the same arm
            flags=pybullet.URDF_USE_SELF_COLLISION | pybullet.URDF_USE_INERTIA_FROM_FILE)
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        base_name = c.getBodyInfo(self.robot_id)[0].decode()
        self.link_index[base_name] = -1
        for j in range(c.getNumJoints(self.robot_id)):
            info = c.getJointInfo(self.robot_id, j)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.link_name = {i: n for n, i in self.link_index.items()}
        self.arm_indices = [self.joint_index[n] for n in robot.arm_joints]
        """PyBullet joint indices of the arm joints (the robot spec's order); each joint's
        child link has the same index."""
        self.finger_indices = [self.joint_index[n] for n in robot.gripper.finger_joints]
        """PyBullet joint indices of the finger joints (the gripper spec's order)."""
        opening = robot.gripper.max_opening_m if finger_opening_m is None else finger_opening_m
        self.finger_positions = self.finger_values(opening)
        key = tuple(round(v, 9) for v in self.finger_positions)
        self.kinematics = KinematicModel(
            loaded.urdf, robot.arm_joints, base_pose=T_base,
            fixed_positions=dict(zip(robot.gripper.finger_joints, key, strict=True)))
        self._models = {key: self.kinematics}
        self.ee_link = loaded.ee_link
        self.ee_index = self.link_index[self.ee_link]
        """PyBullet link index of the end-effector (hand) link, ``ee_link``."""
        dyn = c.getDynamicsInfo(self.robot_id, self.ee_index)
        self.T_ee_com = make_pose(dyn[3], quat_xyzw_to_matrix(dyn[4]))
        """The hand link's inertial frame in its link frame (4x4): PyBullet's link state
        (indices 0, 1) and its constraints on the link refer to that frame. PyBullet's own
        (getDynamicsInfo): with the file's inertias it turns the URDF's inertial frame to the
        principal axes of a tensor with products of inertia."""
        self._com_ee = invert(self.T_ee_com)
        for link in self.link_index.values():  # exact geometry: no 1 mm hull margin
            c.changeDynamics(self.robot_id, link, collisionMargin=0.0)
        for a, b in robot.allowed_collisions:
            c.setCollisionFilterPair(self.robot_id, self.robot_id, self.link_index[a],
                                     self.link_index[b], 0)
        # always allowed: the robot's own allowed pairs, and the fingers on a held tool
        self.self_allowed = [(f"{ROBOT}.{a}", f"{ROBOT}.{b}") for a, b in robot.allowed_collisions]
        pads = robot.gripper.pad_links or [c.getJointInfo(self.robot_id, j)[12].decode()
                                           for j in self.finger_indices]
        self.finger_links = [f"{ROBOT}.{link}" for link in pads]
        """The links that may touch a held tool (the pads), as body names."""
        self.fixture_ids: dict[str, int] = {}
        for f in loaded.scene.fixtures:
            self.fixture_ids[f.name] = load_fixture(c, f, loaded.fixture_mesh_files.get(f.name))
        self.tool_id = load_tool(c, loaded)
        self._set_fingers()
        self.body_name = {self.robot_id: ROBOT, self.tool_id: TOOL,
                          **{i: n for n, i in self.fixture_ids.items()}}
        self._margin = {self.robot_id: ROBOT_HULL_MARGIN_M}  # see world/clearance.py
        self.T_ee_tool: Array | None = None
        self.meter = Meter()
        """Operations this world has done (collision queries, FK and torque evaluations)."""
        self._allowed_cache: dict[tuple[tuple[tuple[str, str], ...], bool, bool],
                                  tuple[frozenset[Pair], frozenset[Pair]]] = {}
        self.T_world_tool_rest = loaded.tool_rest_pose()
        self._resting = False  # the tool at its rest pose, touching only its holder
        self._T_world_tool = self.T_world_tool_rest  # where the tool was put, when not held
        self._rest_is_free = False
        self._disabled: frozenset[Pair] = frozenset()  # pairs PyBullet now skips
        self.set_configuration(robot.start_configuration)
        self.place_tool(self.T_world_tool_rest)
        self._clearance = Clearance(self, link_radii(c, self.robot_id,
                                                     sorted(self.link_index.values())))
        parts = read_obj_parts(convex_decomposition(loaded.tool_mesh_file))
        self._tool_points = np.vstack(parts) * loaded.tool.mesh_scale  # tool frame, m
        self._radii: dict[tuple[object, ...], Array] = {}
        self._bound: ClearanceBound | None = None  # the sphere model, built when first asked
        self._constant: dict[tuple[object, ...], list[Contact]] = {}  # constant_contacts
        holder = loaded.scene.tool_rest.fixture
        self.rest_contacts = [k for k in self.contacts(tolerance=REST_PENETRATION_M)
                              if TOOL in (k.a, k.b) and ({k.a, k.b} & set(self.fixture_ids))
                              and holder not in (k.a, k.b)]
        """Contacts of the resting tool with fixtures other than its holder deeper than
        :data:`REST_PENETRATION_M` (a scene error when not empty). It rests in its holder:
        that contact is the rest (a convex-hull holder even contains it), and a test holds
        the meshes of the built-in scenes to it."""
        self._rest_is_free = not self.rest_contacts
        self.place_tool(self.T_world_tool_rest)
        # the sphere model built and its compiled loops loaded now, not inside a timed solve
        # (numba compiles them once per machine, ~7 s, and caches them next to the source)
        ok, _ = self._allowed_ids(())
        self.sphere_model(self.q[None], ok, BOUND_CAP_M)

    # -- loading ----------------------------------------------------------------------------

    def finger_values(self, opening: float) -> list[float]:
        """The finger joint values (order of the gripper's ``finger_joints``) that put the pads
        ``opening`` m apart: the gripper's opening map, inside the URDF joint limits."""
        return self.loaded.finger_values(opening)

    # -- configuration ----------------------------------------------------------------------

    def set_configuration(self, q: ArrayLike) -> None:
        """Put the arm at ``q`` (rad; arm joint order of the robot spec); a held tool follows."""
        q = np.asarray(q, dtype=float)
        if q.shape != (len(self.arm_indices),):
            raise ValueError(f"q: expected shape ({len(self.arm_indices)},), got {q.shape}")
        self._reset_joints(self.robot_id, self.arm_indices, [[v] for v in q.tolist()])
        self.q = q.copy()
        if self.T_ee_tool is not None:
            # the tool from PyBullet's (double precision) COM frame of the hand, composed in
            # plain floats (PyBullet's multiplyTransforms rounds to ~1e-7): the same pose as
            # fk(q) @ T_ee_tool to ~1e-15 m, no numpy on the way
            state = self._link_state(self.robot_id, self.ee_index,
                                     computeForwardKinematics=True)
            pos, orn = compose_xyzw(state[0], state[1], *self._com_to_tool)
            self._reset_base(self.tool_id, pos, orn)

    def _set_fingers(self) -> None:
        for j, v in zip(self.finger_indices, self.finger_positions, strict=True):
            self.client.resetJointState(self.robot_id, j, float(v))

    def set_finger_opening(self, opening_m: float) -> None:
        """Set the distance between the pads (m); the kinematic model follows."""
        values = self.finger_values(opening_m)
        if values == self.finger_positions:
            return
        self.finger_positions = values
        self._set_fingers()
        key = tuple(round(v, 9) for v in values)
        if key not in self._models:  # built from the key, not from the first caller's values:
            robot = self.loaded.robot  # a model must not depend on what ran before
            self._models[key] = KinematicModel(
                self.loaded.urdf, robot.arm_joints, base_pose=robot.base_pose.matrix(),
                fixed_positions=dict(zip(robot.gripper.finger_joints, key, strict=True)))
        self.kinematics = self._models[key]
        self.set_configuration(self.q)

    def grip_width(self, T_ee_tool: ArrayLike) -> float:
        """Width of the handle between the pads for grasp ``T_ee_tool`` (m): the handle box's
        extent along the pad normal (the end-effector y axis)."""
        handle = self.loaded.tool.handle
        return grip_width(handle.pose.matrix(), handle.size_m, np.asarray(T_ee_tool, dtype=float))

    def _put_tool(self, T_world_tool: Array) -> None:
        self.client.resetBasePositionAndOrientation(
            self.tool_id, T_world_tool[:3, 3].tolist(),
            matrix_to_quat_xyzw(T_world_tool[:3, :3]).tolist())

    def place_tool(self, T_world_tool: ArrayLike) -> None:
        """Release the tool (if held), open the hand, put the tool at ``T_world_tool`` (4x4).

        At its contact-free rest pose the tool's contacts with the fixtures are not computed
        (see :meth:`_prepare`)."""
        self.T_ee_tool = None
        self.set_finger_opening(self.loaded.robot.gripper.max_opening_m)
        T = np.asarray(T_world_tool, dtype=float).copy()
        self._put_tool(T)
        self._T_world_tool = T
        self._resting = self._rest_is_free and np.array_equal(T, self.T_world_tool_rest)

    def attach_tool(self, T_ee_tool: ArrayLike, close: bool = True) -> None:
        """Hold the tool at grasp ``T_ee_tool`` (pose of the tool frame in the end-effector
        frame): from now on it follows the hand. ``close`` closes the pads on the handle."""
        T_ee_tool = np.asarray(T_ee_tool, dtype=float).copy()
        if close:
            self.set_finger_opening(self.grip_width(T_ee_tool))
        self.T_ee_tool = T_ee_tool
        self._resting = False
        C = self._com_ee @ T_ee_tool  # the tool in the hand's COM frame
        self._com_to_tool = (C[:3, 3].tolist(), matrix_to_quat_xyzw(C[:3, :3]).tolist())
        self._put_tool(self.fk(self.q) @ self.T_ee_tool)

    @contextlib.contextmanager
    def holding(self, T_ee_tool: ArrayLike | None) -> Iterator[None]:
        """The tool held at grasp ``T_ee_tool`` (the hand closed on the handle), or, with None,
        resting in its holder (the hand open), for the duration of a ``with`` block; then back
        as it was: held at the same grasp, or put where it was. Free when the tool is already
        in that state, so blocks nest. The one way for code outside the world to change what
        the hand holds."""
        prev_grasp, prev_pose = self.T_ee_tool, self._T_world_tool
        if T_ee_tool is None:
            same = prev_grasp is None and np.array_equal(prev_pose, self.T_world_tool_rest)
        else:
            same = prev_grasp is not None and np.array_equal(prev_grasp, T_ee_tool)
        if same:
            yield
            return
        if T_ee_tool is None:
            self.place_tool(self.T_world_tool_rest)
        else:
            self.attach_tool(T_ee_tool)
        try:
            yield
        finally:
            if prev_grasp is not None:
                self.attach_tool(prev_grasp)
            else:
                self.place_tool(prev_pose)

    def resting(self) -> contextlib.AbstractContextManager[None]:
        """``holding(None)``: the tool in its holder, the hand open, for a ``with`` block."""
        return self.holding(None)

    def tool_pose(self) -> Array:
        """World pose of the tool frame, read back from PyBullet (4x4)."""
        pos, orn = self.client.getBasePositionAndOrientation(self.tool_id)
        T = np.eye(4)
        T[:3, :3] = quat_xyzw_to_matrix(orn)
        T[:3, 3] = pos
        return T

    # -- kinematics ---------------------------------------------------------------------------

    @property
    def lower(self) -> Array:
        """Arm joint lower limits (rad)."""
        return self.kinematics.lower

    @property
    def upper(self) -> Array:
        """Arm joint upper limits (rad)."""
        return self.kinematics.upper

    @property
    def torque_limits(self) -> Array:
        """Arm torque limits (N·m): URDF effort unless the robot spec overrides."""
        return self.loaded.torque_limits()

    def fk(self, q: ArrayLike, link: str | None = None) -> Array:
        """World pose of ``link`` (default: the end effector): (4,4) or (N,4,4)."""
        q = np.asarray(q, dtype=float)
        self.meter.fk_calls += 1
        self.meter.fk_configurations += 0 if q.ndim == 1 else len(q) - 1
        return self.kinematics.fk(q, link or self.ee_link)

    def jacobian(self, q: ArrayLike, link: str | None = None, frame: str = "world") -> Array:
        """Geometric Jacobian (6, n) of ``link`` (default: the end effector), see
        :meth:`KinematicModel.jacobian`."""
        return self.kinematics.jacobian(q, link or self.ee_link, frame=frame)

    def gravity_torques(self, q: ArrayLike, with_tool: bool | None = None) -> Array:
        """Motor torques holding the arm (and the tool, when held) against gravity (N·m).

        ``with_tool`` defaults to whether the tool is held.
        """
        return self.kinematics.gravity_torques(q, self.payloads(with_tool))

    def static_torques(self, q: ArrayLike, point_world: ArrayLike, wrench_world: ArrayLike,
                       arm_gravity: bool = True) -> Array:
        """Motor torques (N·m) holding ``q`` ((n,) or (N, n)) still against ``wrench_world``
        ((6,) or (N, 6), ``[f, m]`` in world axes, N and N·m) that the part exerts on the tool
        at ``point_world`` ((3,) or (N, 3), world frame, m), gravity on the held tool, and,
        with ``arm_gravity``, gravity on the arm: ``tau = g(q) - J_p(q)^T w`` (thesis eq. 4.2
        with the arm's weight; ``arm_gravity=False`` leaves the tool's weight and the task
        wrench, the thesis's ``J^T w_ext``). The one torque function of tooluse: the torque
        constraints, the IK table and the re-check all call it. Shape (n,) or (N, n)."""
        q = np.asarray(q, dtype=float)
        self.meter.torque_calls += 1
        self.meter.torque_configurations += 0 if q.ndim == 1 else len(q) - 1
        return self.kinematics.static_torques(
            q, self.payloads(), link=self.ee_link, point_world=point_world,
            wrench_world=wrench_world, arm_gravity=arm_gravity)

    def payloads(self, with_tool: bool | None = None) -> tuple[Payload, ...]:
        """The held tool as a point-mass payload on the end effector (empty when not held);
        ``with_tool`` defaults to whether the tool is held."""
        held = self.T_ee_tool is not None if with_tool is None else with_tool
        if not held:
            return ()
        if self.T_ee_tool is None:
            raise ValueError("with_tool=True but no tool is held")
        mass = self.loaded.tool.mass
        com = self.T_ee_tool @ np.array([*mass.com_m, 1.0])
        R = np.asarray(self.T_ee_tool, dtype=float)[:3, :3]
        I = R @ np.asarray(mass.inertia_kg_m2, dtype=float) @ R.T  # noqa: E741 - ee axes
        return (Payload(self.ee_link, mass.mass_kg, tuple(com[:3]),
                        (I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2])),)

    def mass_matrix(self, q: ArrayLike) -> Array:
        """The arm's joint-space inertia ``M(q)`` with the tool when held (its mass and
        inertia on the end effector), (n, n) or (N, n, n), kg·m²:
        :meth:`KinematicModel.mass_matrix` with the URDF's inertials (the robot spec's
        identified ones where it gives them)."""
        return self.kinematics.mass_matrix(q, self.payloads())

    def velocity_torques(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """The velocity-product torques ``C(q, qd) qd`` (N·m) with the tool when held,
        (n,) or (N, n): :meth:`KinematicModel.velocity_torques` on :meth:`mass_matrix`'s
        bodies."""
        return self.kinematics.velocity_torques(q, qd, self.payloads())

    # -- collisions ---------------------------------------------------------------------------

    def contacts(self, q: ArrayLike | None = None, allowed: Iterable[tuple[str, str]] = (),
                 tolerance: float = 0.0) -> list[Contact]:
        """Contacts deeper than ``tolerance`` (m) that are not allowed, at ``q`` (default: the
        current configuration). ``allowed`` adds pairs of body names (``robot``, ``robot.<link>``,
        ``tool``, fixture names) to the always-allowed ones. With the tool at its rest pose the
        tool's contacts with fixtures are not computed when that pose is contact-free
        (:attr:`rest_contacts` is empty; see :meth:`_prepare`)."""
        ok = self._prepare(q, tuple(allowed))
        out: dict[tuple[str, str], Contact] = {}
        margin = self._margin
        for pt in self._contact_points():
            distance = pt[8] + margin.get(pt[1], 0.0) + margin.get(pt[2], 0.0)
            if distance >= -tolerance or (pt[1], pt[3], pt[2], pt[4]) in ok:
                continue
            a, b = self._name(pt[1], pt[3]), self._name(pt[2], pt[4])
            key = (min(a, b), max(a, b))
            if key not in out or distance < out[key].distance:
                out[key] = Contact(key[0], key[1], float(distance), tuple(pt[5]))
        return sorted(out.values(), key=lambda k: k.distance)

    def in_collision(self, q: ArrayLike | None = None, allowed: Iterable[tuple[str, str]] = (),
                     tolerance: float = 0.0) -> bool:
        """Whether :meth:`contacts` finds anything (the same test, stopping at the first
        contact that is not allowed)."""
        ok = self._prepare(q, tuple(allowed))
        margin = self._margin
        return any(pt[8] + margin.get(pt[1], 0.0) + margin.get(pt[2], 0.0) < -tolerance
                   and (pt[1], pt[3], pt[2], pt[4]) not in ok for pt in self._contact_points())

    def clearance(self, q: ArrayLike | None = None, allowed: Iterable[tuple[str, str]] = (),
                  cap: float = 0.05) -> Array:
        """The clearance (m, each at most ``cap``) of ``q`` (default: the current
        configuration) for each class of pairs that may not touch (``allowed`` adds pairs
        that may, as in :meth:`contacts`), in the order of :meth:`motion_bounds`; negative
        where something penetrates. Distances are those of the collision geometry,
        PyBullet's margin on the robot's hulls added back; see
        :mod:`tooluse.world.clearance`."""
        if q is not None:
            self.set_configuration(q)
        self.meter.tick()
        self.meter.clearance_queries += 1
        ok, _ = self._allowed_ids(tuple(allowed))
        return self._clearance(ok, cap)

    def clearance_bound(self, Q: ArrayLike, allowed: Iterable[tuple[str, str]] = (),
                        cap: float = BOUND_CAP_M) -> Array:
        """Lower bounds (N, C) (m, at most ``cap``) of :meth:`clearance` at the configurations
        ``Q`` (N, n), in one batched call of the sphere model
        (:class:`~tooluse.world.bound.ClearanceBound`): where a bound is positive, the exact
        clearance of that class is at least that. What the world holds now counts, as in
        :meth:`clearance`; the configuration is not changed."""
        ok, _ = self._allowed_ids(tuple(allowed))
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.meter.tick()
        self.meter.bound_queries += 1
        self.meter.bound_configurations += len(Q)
        return self.sphere_model(Q, ok, cap)

    @property
    def sphere_model(self) -> ClearanceBound:
        """The sphere model of the robot, the tool and the fixtures (built when first asked;
        its covers are cached on disk)."""
        if self._bound is None:
            self._bound = ClearanceBound(self, self._clearance)
        return self._bound

    def _tool_radius(self) -> float:
        """How far the held tool's collision geometry reaches from the end-effector origin
        (m; 0 when nothing is held)."""
        if self.T_ee_tool is None:
            return 0.0
        pts = self._tool_points @ self.T_ee_tool[:3, :3].T + self.T_ee_tool[:3, 3]
        return float(np.max(np.linalg.norm(pts, axis=1)))

    def local_motion_radii_batch(self, Q: ArrayLike) -> Array:
        """The radii of :meth:`motion_bounds` at each configuration of ``Q`` (N, n): each
        body's distance from each joint's axis there, plus its radius
        (:meth:`~tooluse.world.clearance.Clearance.local_batch`), from the kinematic model's
        link poses in one batched pass (double precision: PyBullet's
        single-precision frames lose 1e-4 m in a distance from an axis near 0): (N, C, n);
        the configuration is not changed."""
        poses = self.kinematics.link_poses(np.atleast_2d(np.asarray(Q, dtype=float)))
        return self._clearance.local_batch(poses, self._tool_radius())

    def constant_contacts(self, allowed: Iterable[tuple[str, str]] = ()) -> list[Contact]:
        """The contacts of :meth:`contacts` (at the current configuration) between bodies that
        no arm motion moves relative to each other (two links moved by the same joints, the
        hand and the tool it holds, two static bodies): the clearance classes leave them out,
        since no motion changes them."""
        pairs = tuple(allowed)
        key = (pairs, tuple(self.finger_positions), self._T_world_tool.tobytes() if
               self.T_ee_tool is None else self.T_ee_tool.tobytes(), self.T_ee_tool is None)
        found = self._constant.get(key)  # no arm motion changes them: once per state
        if found is not None:
            return found
        km = self.kinematics
        none = (False,) * km.n
        held = km.moved_by(self.ee_link) if self.T_ee_tool is not None else none

        def moved(name: str) -> tuple[bool, ...]:
            if name.startswith(f"{ROBOT}."):
                return km.moved_by(name[len(ROBOT) + 1:])
            return held if name == TOOL else none

        found = [k for k in self.contacts(allowed=pairs) if moved(k.a) == moved(k.b)]
        if len(self._constant) > 256:
            self._constant.clear()
        self._constant[key] = found
        return found

    def motion_bounds(self) -> Array:
        """``r`` (C, n), m per rad: along a straight joint motion ``dq`` the bodies of class
        c move at most ``r[c] @ |dq|`` relative to each other, in every configuration, for
        what the world holds now (the tool in the hand counts; the fingers as they are)."""
        grasp = None if self.T_ee_tool is None else self.T_ee_tool.tobytes()
        key = (tuple(self.finger_positions), grasp)
        found = self._radii.get(key)
        if found is None:
            found = self._radii[key] = self._clearance.bounds(self._tool_radius())
        return found

    def _prepare(self, q: ArrayLike | None, allowed: tuple[tuple[str, str], ...]
                 ) -> frozenset[Pair]:
        """Set ``q``, let PyBullet skip the pairs whose contacts cannot matter, run its
        collision detection; the allowed ``(body_a, link_a, body_b, link_b)`` (both orders).

        Skipped (collision filter off): the allowed pairs between different bodies, and, with
        the tool at its rest pose, when that pose touches no fixture (checked on loading:
        :attr:`rest_contacts`), the tool's pairs with the fixtures (neither moves, so they
        cannot change, and a tool nested in a concave holder mesh is most of the cost of a
        query). The filters change only when the allowed set or
        the tool's state does, so a planner's many queries of one stage pay once."""
        if q is not None:
            self.set_configuration(q)
        self.meter.tick()
        self.meter.collision_queries += 1
        ok, skip = self._allowed_ids(allowed)
        if skip != self._disabled:
            c = self.client
            for ba, la, bb, lb in self._disabled - skip:
                c.setCollisionFilterPair(ba, bb, la, lb, 1)
            for ba, la, bb, lb in skip - self._disabled:
                c.setCollisionFilterPair(ba, bb, la, lb, 0)
            self._disabled = skip
        self._detect()
        return ok

    def _allowed_ids(self, allowed: tuple[tuple[str, str], ...]
                     ) -> tuple[frozenset[Pair], frozenset[Pair]]:
        """For ``allowed`` in the current state: every ``(body_a, link_a, body_b, link_b)``
        (both orders) whose contact is allowed (``allowed``, the robot's allowed pairs, the
        fingers on a held tool, a body with itself), and the pairs of different bodies
        PyBullet may skip (one order; the robot's own pairs are filtered once, on loading).
        Cached per argument and state."""
        key = (allowed, self.T_ee_tool is not None, self._resting)
        found = self._allowed_cache.get(key)
        if found is None:
            pairs = [*allowed, *self.self_allowed]
            if self.T_ee_tool is not None:
                pairs += [(TOOL, f) for f in self.finger_links]
            c = self.client
            parts = [(b, link) for b in self.body_name
                     for link in range(-1, c.getNumJoints(b))]
            names = {part: self._name(*part) for part in parts}
            ok = frozenset((*pa, *pb) for pa in parts for pb in parts
                           if names[pa] == names[pb]
                           or pair_allowed(names[pa], names[pb], pairs))
            skip = {(ba, la, bb, lb) for ba, la, bb, lb in ok if ba < bb}
            if self._resting:
                fixtures = set(self.fixture_ids.values())
                skip |= {(min(pa[0], pb[0]), pa[1] if pa[0] < pb[0] else pb[1],
                          max(pa[0], pb[0]), pb[1] if pa[0] < pb[0] else pa[1])
                         for pa in parts if pa[0] == self.tool_id
                         for pb in parts if pb[0] in fixtures}
            found = self._allowed_cache[key] = (ok, frozenset(skip))
        return found

    def base_contacts(self) -> list[Contact]:
        """The robot's base link in a fixture deeper than :data:`REST_PENETRATION_M`: both
        are static, so PyBullet's collision detection never pairs them; its closest-point
        query does. Depths as :meth:`contacts` (the robot's hull margin added back)."""
        c, rid = self.client, self.robot_id
        margin = self._margin.get(rid, 0.0)
        out = []
        for name, fid in self.fixture_ids.items():
            pts = c.getClosestPoints(rid, fid, 0.0, linkIndexA=-1)
            depth = min((p[8] + margin for p in pts), default=0.0)
            if depth < -REST_PENETRATION_M:
                p = min(pts, key=lambda p: p[8])
                out.append(Contact(self._name(rid, -1), name, float(depth), tuple(p[5])))
        return out

    def _name(self, body: int, link: int) -> str:
        name = self.body_name.get(body, f"body{body}")
        return f"{ROBOT}.{self.link_name[link]}" if name == ROBOT else name

    # -- lifetime -----------------------------------------------------------------------------

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        if getattr(self, "client", None) is not None:
            self.client.disconnect()
            self.client = None  # type: ignore[assignment]

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        with contextlib.suppress(Exception):
            self.close()


def tool_grasp(world: World, T_world_ee: ArrayLike) -> Array:
    """The grasp ``T_ee_tool`` that holds the tool where it is now, for a hand at
    ``T_world_ee``."""
    return invert(np.asarray(T_world_ee, float)) @ world.tool_pose()

