"""Forward kinematics, Jacobians, gravity torques and the joint-space inertia of a fixed-base
robot, in numpy.

A :class:`KinematicModel` is built once from the URDF (via :mod:`tooluse.spec.urdf`) and then
evaluated on one configuration ``q`` of shape ``(n,)`` or a batch of shape ``(N, n)``; ``n`` is
the number of arm joints, in the robot spec's order. Other movable joints (the fingers) are held
at fixed positions. Frames are URDF link frames; everything is expressed in the world frame
(the robot base sits at ``base_pose``) unless a function says otherwise. Units: m, rad, kg, N·m.

Nothing here starts PyBullet; tests check it against PyBullet to 1e-9 m. Every link's FK
(:meth:`KinematicModel.link_poses`) runs the same arithmetic compiled
(:mod:`tooluse.world.fk_kernel`), tested equal to the numpy form to 1e-12.

Why one module over 400 lines: the model is one object, the tree of one robot and every
quantity of it the planners ask (poses, Jacobians, torques, bounds on its motion), which
share its compiled chains.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tooluse.geometry.se3 import make_pose, rpy_to_matrix
from tooluse.spec.urdf import UrdfInfo
from tooluse.world.fk_kernel import FIXED, PRISMATIC, REVOLUTE, link_poses_kernel

__all__ = ["GRAVITY", "KinematicModel", "Payload", "inertia_matrix"]

Array = NDArray[np.float64]
GRAVITY = 9.81  # m/s², along -z of the world


@dataclass(frozen=True)
class Payload:
    """A rigid body carried by a link (the grasped tool): mass (kg), centre of mass (m) in
    that link's frame and, for :meth:`KinematicModel.mass_matrix`, its inertia about the
    centre of mass in that link's axes (kg·m², ``(ixx, ixy, ixz, iyy, iyz, izz)``; None: a
    point mass)."""

    link: str
    mass_kg: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float] | None = None


def inertia_matrix(i: tuple[float, ...] | Array) -> Array:
    """The symmetric 3x3 tensor of ``(ixx, ixy, ixz, iyy, iyz, izz)`` (URDF's order)."""
    ixx, ixy, ixz, iyy, iyz, izz = (float(v) for v in i)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclass(frozen=True)
class _Joint:
    """One edge of the tree: ``T_parent_child(q) = origin @ motion(axis, q)``."""

    parent: int  # parent link index (-1: the world, for the root link)
    child: int
    origin: Array  # (4, 4)
    axis: Array  # (3,) unit, in the child frame
    kind: str  # "revolute", "prismatic" or "fixed"
    var: int  # index into q, or -1 when held fixed
    fixed_value: float


class KinematicModel:
    """The kinematic tree of a fixed-base robot with its arm joints as variables."""

    def __init__(
        self,
        urdf: UrdfInfo,
        arm_joints: Sequence[str],
        base_pose: ArrayLike | None = None,
        fixed_positions: Mapping[str, float] | None = None,
    ) -> None:
        """Build the tree. ``base_pose`` is ``T_world_base`` (4x4, identity by default);
        ``fixed_positions`` gives the value (rad or m) of movable joints that are not arm joints
        (default 0)."""
        fixed_positions = dict(fixed_positions or {})
        self.arm_joints: tuple[str, ...] = tuple(arm_joints)
        self.T_world_base: Array = np.eye(4) if base_pose is None else np.asarray(base_pose, float)
        children = {j.child for j in urdf.joints.values()}
        roots = [name for name in urdf.links if name not in children]
        if len(roots) != 1:
            raise ValueError(f"expected one root link, got {roots}")
        self.link_names: tuple[str, ...]
        order: list[str] = [roots[0]]
        joints: list[_Joint] = []
        by_parent: dict[str, list] = {}
        for j in urdf.joints.values():
            by_parent.setdefault(j.parent, []).append(j)
        index = {roots[0]: 0}
        frontier = [roots[0]]
        while frontier:
            link = frontier.pop(0)
            for j in by_parent.get(link, []):
                index[j.child] = len(order)
                order.append(j.child)
                frontier.append(j.child)
                kind = j.type if j.type in ("revolute", "prismatic") else "fixed"
                if j.type == "continuous":
                    kind = "revolute"
                var = self.arm_joints.index(j.name) if j.name in self.arm_joints else -1
                axis = np.asarray(j.axis, dtype=float)
                norm = float(np.linalg.norm(axis))
                joints.append(_Joint(
                    parent=index[link], child=index[j.child],
                    origin=make_pose(j.origin_xyz, rpy_to_matrix(j.origin_rpy)),
                    axis=axis / norm if norm > 0 else np.array([0.0, 0.0, 1.0]),
                    kind=kind, var=var, fixed_value=float(fixed_positions.get(j.name, 0.0)),
                ))
        missing = [n for n in self.arm_joints if n not in urdf.joints]
        if missing:
            raise ValueError(f"unknown arm joints {missing}")
        self.link_names = tuple(order)
        self._joints = joints  # in topological order: parents before children
        self._link_index = index
        self._parent_joint = {jt.child: jt for jt in joints}
        self._compile_cache: dict[int, tuple[list[tuple[Array, _Joint]], Array]] = {}
        self._reach: list[dict[int, float]] | None = None
        self._fk_arrays: tuple[Array, ...] | None = None  # the tree for the compiled FK
        # the arm joints that move each link (its ancestors), as a boolean mask (L, n)
        n = len(self.arm_joints)
        self._moves = np.zeros((len(order), n), dtype=bool)
        for jt in joints:
            self._moves[jt.child] = self._moves[jt.parent] if jt.parent >= 0 else False
            if jt.var >= 0:
                self._moves[jt.child, jt.var] = True
        self._arm_joint_child = np.array(
            [next(jt.child for jt in joints if jt.var == k) for k in range(n)], dtype=int)
        arm = [self._parent_joint[k] for k in self._arm_joint_child]
        self._axes = np.stack([jt.axis for jt in arm])  # (n, 3), in each joint's child frame
        self._prismatic = np.array([jt.kind == "prismatic" for jt in arm])
        lim = [urdf.joints[name] for name in self.arm_joints]
        self.lower: Array = np.array([j.lower if j.lower is not None else -np.inf for j in lim])
        self.upper: Array = np.array([j.upper if j.upper is not None else np.inf for j in lim])
        self.effort: Array = np.array([j.effort if j.effort is not None else np.inf for j in lim])
        inertials = urdf.inertials or {}
        self.masses: Array = np.array([inertials[name].mass if name in inertials else 0.0
                                       for name in order])
        self.coms: Array = np.array([inertials[name].com_xyz if name in inertials else (0, 0, 0)
                                     for name in order], dtype=float)
        # each link's inertia about its COM in the link's axes (L, 3, 3): URDF's tensor is in
        # the inertial frame, rotated by com_rpy from the link frame
        self.inertias: Array = np.zeros((len(order), 3, 3))
        for k, name in enumerate(order):
            if name in inertials:
                R = rpy_to_matrix(inertials[name].com_rpy)
                self.inertias[k] = R @ inertia_matrix(inertials[name].inertia) @ R.T
        heavy = np.flatnonzero(self.masses > 0)
        # the links with mass: indices, masses, COMs in link axes (for gravity_torques)
        self._bodies = (heavy, self.masses[heavy], self.coms[heavy])

    # -- frames -----------------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of arm joints."""
        return len(self.arm_joints)

    @property
    def arm_joint_links(self) -> tuple[str, ...]:
        """The child link of each arm joint (its frame is the joint frame), in arm order."""
        return tuple(self.link_names[int(k)] for k in self._arm_joint_child)

    def link_index(self, link: str) -> int:
        """Index of ``link`` in :attr:`link_names`; ValueError naming the valid links."""
        try:
            return self._link_index[link]
        except KeyError:
            raise ValueError(f"unknown link {link!r}; valid: {', '.join(self.link_names)}") \
                from None

    def moved_by(self, link: str) -> tuple[bool, ...]:
        """Which arm joints move ``link`` (n,): two links moved by the same joints never move
        relative to each other."""
        return tuple(bool(v) for v in self._moves[self.link_index(link)])

    def origin_distance_bounds(self) -> list[dict[int, float]]:
        """For each arm joint k: ``{link index: bound}`` over the links it moves, a bound (m)
        on the distance from joint k's frame origin (on its axis) to the link's frame origin
        that holds in every configuration: the sum of the lengths of the joint offsets in
        between (a revolute joint turns its child, it does not move it away; a prismatic
        one adds its largest travel, or its fixed value when it is not an arm joint)."""
        if self._reach is None:
            reach: list[dict[int, float]] = []
            for k in range(self.n):
                start = int(self._arm_joint_child[k])
                found = {start: 0.0}
                for jt in self._joints:  # topological: a parent is reached before its child
                    if jt.parent in found and jt.child not in found:
                        step = float(np.linalg.norm(jt.origin[:3, 3]))
                        if jt.kind == "prismatic":
                            travel = abs(jt.fixed_value) if jt.var < 0 else max(
                                abs(self.lower[jt.var]), abs(self.upper[jt.var]))
                            step += float(travel)
                        found[jt.child] = found[jt.parent] + step
                reach.append(found)
            self._reach = reach
        return self._reach

    def _chain(self, link: int) -> list[_Joint]:
        chain = []
        while link in self._parent_joint:
            jt = self._parent_joint[link]
            chain.append(jt)
            link = jt.parent
        return chain[::-1]

    @staticmethod
    def _apply(A: Array, jt: _Joint, value: Array) -> Array:
        """``A @ motion(jt, value)`` for a batch A (N, 4, 4) and values (N,), without building
        the motion matrices (a rotation about z, the common case, mixes two columns)."""
        if jt.kind == "fixed":
            return A
        if jt.kind == "prismatic":
            out = A.copy()
            out[:, :, 3] += (A[:, :, :3] @ jt.axis) * value[:, None]
            return out
        c, s = np.cos(value)[:, None], np.sin(value)[:, None]
        out = A.copy()
        if jt.axis[0] == 0.0 and jt.axis[1] == 0.0:  # about +-z
            s = s * np.sign(jt.axis[2])
            out[:, :, 0] = A[:, :, 0] * c + A[:, :, 1] * s
            out[:, :, 1] = A[:, :, 1] * c - A[:, :, 0] * s
            return out
        x, y, z = jt.axis  # Rodrigues for a general axis
        C = 1.0 - c
        R = np.stack([
            np.hstack([c + x * x * C, x * y * C - z * s, x * z * C + y * s]),
            np.hstack([y * x * C + z * s, c + y * y * C, y * z * C - x * s]),
            np.hstack([z * x * C - y * s, z * y * C + x * s, c + z * z * C]),
        ], axis=1)  # (N, 3, 3)
        out[:, :, :3] = A[:, :, :3] @ R
        return out

    def _values(self, jt: _Joint, q: Array) -> Array:
        return q[:, jt.var] if jt.var >= 0 else np.full(q.shape[0], jt.fixed_value)

    def link_poses(self, q: ArrayLike) -> Array:
        """World poses of every link: (L, 4, 4) for q (n,), or (N, L, 4, 4) for q (N, n); the
        compiled loop (:mod:`tooluse.world.fk_kernel`), equal to :meth:`link_poses_numpy`."""
        q2, single = self._batch(q)
        if self._fk_arrays is None:
            kinds = {"fixed": FIXED, "revolute": REVOLUTE, "prismatic": PRISMATIC}
            J = self._joints
            self._fk_arrays = (
                np.ascontiguousarray(self.T_world_base, dtype=float),
                np.array([jt.parent for jt in J], dtype=np.int64),
                np.array([jt.child for jt in J], dtype=np.int64),
                np.ascontiguousarray(np.stack([jt.origin for jt in J])),
                np.array([kinds[jt.kind] for jt in J], dtype=np.int64),
                np.ascontiguousarray(np.stack([jt.axis for jt in J])),
                np.array([jt.var for jt in J], dtype=np.int64),
                np.array([jt.fixed_value for jt in J], dtype=float))
        out = np.empty((q2.shape[0], len(self.link_names), 4, 4))
        link_poses_kernel(np.ascontiguousarray(q2), *self._fk_arrays, out)
        return out[0] if single else out

    def link_poses_numpy(self, q: ArrayLike) -> Array:
        """:meth:`link_poses` in numpy, the whole batch one joint at a time (the reference the
        compiled loop is tested against)."""
        q2, single = self._batch(q)
        N = q2.shape[0]
        out = np.empty((N, len(self.link_names), 4, 4))
        out[:, 0] = self.T_world_base
        for jt in self._joints:
            out[:, jt.child] = self._apply(out[:, jt.parent] @ jt.origin, jt,
                                           self._values(jt, q2))
        return out[0] if single else out

    def origins_and_axes(self, q: ArrayLike) -> tuple[Array, Array, Array]:
        """From one pass of FK at ``q`` (n,): the world position of every link origin (L, 3),
        of every arm joint (n, 3, on its axis) and that joint's axis direction (n, 3)."""
        poses = self.link_poses(q)
        joint_T = poses[self._arm_joint_child]
        axes = np.einsum("kij,kj->ki", joint_T[:, :3, :3], self._axes)
        return poses[:, :3, 3], joint_T[:, :3, 3], axes

    def compiled_chain(self, link: int) -> tuple[list[tuple[Array, _Joint]], Array]:
        """The chain to link index ``link`` with fixed joints (and fixed-valued movable ones)
        folded into the next origin: ``[(origin (4,4), joint)]`` for each arm joint on the chain
        (``joint.var``, ``joint.kind``, ``joint.axis``), and the trailing constant (4,4). The
        link pose is ``T_world_base @ prod(origin @ motion(joint, q[joint.var])) @ tail``."""
        cached = self._compile_cache.get(link)
        if cached is not None:
            return cached
        steps: list[tuple[Array, _Joint]] = []
        acc = np.eye(4)
        for jt in self._chain(link):
            acc = acc @ jt.origin
            if jt.var >= 0:
                steps.append((acc, jt))
                acc = np.eye(4)
            elif jt.kind != "fixed":
                acc = self._apply(acc[None], jt, np.array([jt.fixed_value]))[0]
        self._compile_cache[link] = (steps, acc)
        return steps, acc

    def _chain_frames(self, q2: Array, link: int) -> tuple[list[tuple[Array, _Joint]], Array]:
        """World frames of the arm joints on the chain to ``link`` and its pose (N, 4, 4)."""
        steps, tail = self.compiled_chain(link)
        T = np.broadcast_to(self.T_world_base, (q2.shape[0], 4, 4))
        frames = []
        for origin, jt in steps:
            T = self._apply(T @ origin, jt, q2[:, jt.var])
            frames.append((T, jt))
        return frames, T @ tail

    def fk(self, q: ArrayLike, link: str) -> Array:
        """World pose ``T_world_link``: (4, 4) for q (n,), (N, 4, 4) for q (N, n)."""
        q2, single = self._batch(q)
        T = self._chain_frames(q2, self.link_index(link))[1]
        return T[0] if single else T

    # -- derivatives and statics ----------------------------------------------------------

    def jacobian(self, q: ArrayLike, link: str, frame: str = "world",
                 point: ArrayLike | None = None) -> Array:
        """Geometric Jacobian ``[v; w] = J q_dot`` of ``link``: (6, n) or (N, 6, n).

        ``v`` is the velocity of the link origin (or of ``point``, given in the link frame, m)
        and ``w`` the angular velocity. ``frame="world"`` expresses both in world axes;
        ``frame="local"`` in the link's own axes.
        """
        if frame not in ("world", "local"):
            raise ValueError(f"frame: expected 'world' or 'local', got {frame!r}")
        q2, single = self._batch(q)
        frames, T_link = self._chain_frames(q2, self.link_index(link))
        p = T_link[:, :3, 3]
        if point is not None:
            p = p + T_link[:, :3, :3] @ np.asarray(point, dtype=float)
        J = np.zeros((q2.shape[0], 6, self.n))
        for T, jt in frames:
            self._fill_column(J, T, jt, p)
        if frame == "local":
            Rt = np.transpose(T_link[:, :3, :3], (0, 2, 1))
            J = np.concatenate([Rt @ J[:, :3], Rt @ J[:, 3:]], axis=1)
        return J[0] if single else J

    @staticmethod
    def _fill_column(J: Array, T: Array, jt: _Joint, p: Array) -> None:
        """Column ``jt.var`` of J (N, 6, n) for joint frames T (N, 4, 4) and points p (N, 3)."""
        a = T[:, :3, :3] @ jt.axis
        if jt.kind == "prismatic":
            J[:, :3, jt.var] = a
        else:
            J[:, :3, jt.var] = np.cross(a, p - T[:, :3, 3])
            J[:, 3:, jt.var] = a

    def _columns(self, poses: Array, p: Array, mask: NDArray[np.bool_]) -> Array:
        """(N, 6, n) Jacobian columns at world points p (N, 3) of a body moved by ``mask``."""
        J = np.zeros((p.shape[0], 6, self.n))
        for k in np.flatnonzero(mask):
            jt = self._parent_joint[self._arm_joint_child[k]]
            self._fill_column(J, poses[:, jt.child], jt, p)
        return J

    def gravity_torques(self, q: ArrayLike, payloads: Sequence[Payload] = (),
                        g: float = GRAVITY) -> Array:
        """Arm torques that hold the robot (and payloads) still against gravity, g(q) (N·m).

        The motor torque at zero velocity, as PyBullet's ``calculateInverseDynamics`` returns:
        ``tau = sum_l J_com_l^T (m_l g z_up)``. Shape (n,) or (N, n).
        """
        return self.static_torques(q, payloads, g=g)

    def static_torques(self, q: ArrayLike, payloads: Sequence[Payload] = (),
                       link: str | None = None, point_world: ArrayLike | None = None,
                       wrench_world: ArrayLike | None = None, g: float = GRAVITY,
                       include_gravity: bool = True, arm_gravity: bool = True) -> Array:
        """Motor torques holding ``q`` still (N·m): ``g(q) - J_p(q)^T w``, shape (n,) or (N, n).

        ``g(q)`` holds the links (unless ``arm_gravity`` is false) and ``payloads`` against
        gravity (all gravity is omitted unless ``include_gravity``); a payload's weight is the
        external wrench ``[m g, 0]`` at its centre of mass, so ``arm_gravity=False`` gives the
        thesis's ``-J^T w_ext`` with the tool's weight in ``w_ext``. ``w = [f, m]``
        (``wrench_world``, (6,) or (N, 6), N and N·m, world
        axes) is an external wrench on ``link`` acting at ``point_world`` ((3,) or (N, 3), m,
        world frame). For a revolute joint upstream of ``link`` with world axis ``a_i`` through
        ``p_i``, ``(J_p^T w)_i = a_i . ((p - p_i) x f + m)``; for a prismatic one ``a_i . f``;
        0 for the other joints. One pass of forward kinematics serves both terms.
        """
        q2, single = self._batch(q)
        N = q2.shape[0]
        poses = self.link_poses(q2)
        joint_T = poses[:, self._arm_joint_child]  # (N, n, 4, 4)
        p = joint_T[:, :, :3, 3]
        a = np.einsum("nkij,kj->nki", joint_T[:, :, :3, :3], self._axes)  # (N, n, 3)
        tau = np.zeros((N, self.n))
        if include_gravity and (arm_gravity or payloads):
            links, m, com_local = self._bodies
            if not arm_gravity:
                links, m, com_local = links[:0], m[:0], com_local[:0]
            if payloads:
                links = np.concatenate([links, [self.link_index(pl.link) for pl in payloads]])
                m = np.concatenate([m, [pl.mass_kg for pl in payloads]])
                com_local = np.vstack([com_local, [pl.com for pl in payloads]])
            # world COMs (N, B, 3); joint i carries the bodies downstream of it (mask (B, n)):
            # tau_i = a_i . ((sum_b m_b c_b - M_i p_i) x m g z_up), summed over those bodies
            body_T = poses[:, links]  # (N, B, 4, 4); index first: mixing an index array, a
            # slice and an integer in one subscript would move the broadcast axis to the front
            c = body_T[:, :, :3, 3] + np.einsum("nbij,bj->nbi", body_T[:, :, :3, :3],
                                                com_local)
            mask = self._moves[links].astype(float)
            S = np.einsum("b,nbi,bk->nki", m, c, mask)  # (N, n, 3)
            M = m @ mask  # (n,)
            r = S - M[None, :, None] * p
            up = np.array([0.0, 0.0, g])  # r x up = (r_y g, -r_x g, 0)
            tau += (a[..., 0] * r[..., 1] - a[..., 1] * r[..., 0]) * g
            if self._prismatic.any():  # a prismatic joint holds the weight along its axis
                tau[:, self._prismatic] = (a[:, self._prismatic] @ up) * M[self._prismatic]
        if wrench_world is not None:
            if point_world is None or link is None:
                raise ValueError("wrench_world needs link and point_world")
            w = np.broadcast_to(np.asarray(wrench_world, dtype=float), (N, 6))
            x = np.broadcast_to(np.asarray(point_world, dtype=float), (N, 3))
            f, mom = w[:, None, :3], w[:, None, 3:]
            r = x[:, None, :] - p  # (N, n, 3)
            rxf = np.stack([r[..., 1] * f[..., 2] - r[..., 2] * f[..., 1],
                            r[..., 2] * f[..., 0] - r[..., 0] * f[..., 2],
                            r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]], axis=-1)
            lever = np.where(self._prismatic[None, :, None], 0.0, rxf + mom) + np.where(
                self._prismatic[None, :, None], f, 0.0)
            jtw = np.einsum("nki,nki->nk", a, lever)
            tau -= jtw * self._moves[self.link_index(link)]
        return tau[0] if single else tau

    def mass_matrix(self, q: ArrayLike, payloads: Sequence[Payload] = ()) -> Array:
        """The arm's joint-space inertia ``M(q)`` (kg·m², or kg for a prismatic joint's row),
        shape (n, n) or (N, n, n): ``sum_b m_b Jv_b^T Jv_b + Jw_b^T R_b I_b R_b^T Jw_b`` over
        the links with mass and ``payloads`` (``Jv_b`` the Jacobian of body b's centre of
        mass, ``Jw_b`` its angular one, ``I_b`` its inertia about the COM in its link's axes,
        ``R_b`` that link's world rotation); the other movable joints (the fingers) held
        still, so it is the arm block of the full tree's inertia (PyBullet's
        ``calculateMassMatrix``, tested against it)."""
        q2, single = self._batch(q)
        poses = self.link_poses(q2)
        joint_T = poses[:, self._arm_joint_child]  # (N, n, 4, 4)
        p = joint_T[:, :, :3, 3]
        a = np.einsum("nkij,kj->nki", joint_T[:, :, :3, :3], self._axes)  # (N, n, 3)
        # every link with mass or inertia: as the file gives them (a massless link with a
        # rotational inertia, as the Panda's panda_link8, counts as PyBullet and MuJoCo count it)
        links = np.flatnonzero((self.masses > 0) | np.any(self.inertias != 0, axis=(1, 2)))
        m, com_local, inertia = self.masses[links], self.coms[links], self.inertias[links]
        if payloads:
            links = np.concatenate([links, [self.link_index(pl.link) for pl in payloads]])
            m = np.concatenate([m, [pl.mass_kg for pl in payloads]])
            com_local = np.vstack([com_local, [pl.com for pl in payloads]])
            inertia = np.concatenate([inertia, [np.zeros((3, 3)) if pl.inertia is None
                                                else inertia_matrix(pl.inertia)
                                                for pl in payloads]])
        body_T = poses[:, links]  # (N, B, 4, 4): index first (see static_torques)
        R = body_T[:, :, :3, :3]
        c = body_T[:, :, :3, 3] + np.einsum("nbij,bj->nbi", R, com_local)
        mask = self._moves[links].astype(float)[None, :, :, None]  # (1, B, n, 1)
        rot = np.where(self._prismatic[None, None, :, None], 0.0, a[:, None])  # (N, 1, n, 3)
        lin = np.where(self._prismatic[None, None, :, None], a[:, None],
                       np.cross(a[:, None], c[:, :, None, :] - p[:, None]))  # (N, B, n, 3)
        Jv, Jw = lin * mask, rot * mask
        I_world = R @ inertia[None] @ np.swapaxes(R, -1, -2)  # (N, B, 3, 3)
        M = np.einsum("b,nbki,nbli->nkl", m, Jv, Jv) + \
            np.einsum("nbki,nbij,nblj->nkl", Jw, I_world, Jw)
        return M[0] if single else M

    def velocity_torques(self, q: ArrayLike, qd: ArrayLike, payloads: Sequence[Payload] = (),
                         eps: float = 1e-6) -> Array:
        """The velocity-product (Coriolis and centrifugal) torques ``C(q, qd) qd`` (N·m) of
        the arm moving at ``qd`` (rad/s) through ``q``: ``q`` (n,) with ``qd`` (n,) or
        (s, n), or ``q`` (N, n) with ``qd`` (N, n) or (N, s, n) (several velocities at each
        configuration); the result has ``qd``'s shape. ``h_i = sum_jk (dM_ij/dq_k -
        1/2 dM_jk/dq_i) qd_j qd_k`` (Lagrange's equations), the derivatives of
        :meth:`mass_matrix` by central differences of ``eps`` rad (error of order
        ``eps^2``), once per configuration. What the motors add to hold a path at speed,
        besides ``M qdd`` and the static torques (PyBullet's ``calculateInverseDynamics`` at
        zero acceleration less gravity: tested against it)."""
        q2, _ = self._batch(q)
        qd = np.asarray(qd, dtype=float)
        N, n = q2.shape
        qd3 = qd.reshape(N, -1, n)  # (N, s, n)
        steps = np.eye(n) * eps
        shifted = np.concatenate([q2[:, None] + steps, q2[:, None] - steps], axis=1)
        M = self.mass_matrix(shifted.reshape(-1, n), payloads).reshape(N, 2, n, n, n)
        dM = (M[:, 0] - M[:, 1]) / (2 * eps)  # (N, k, i, j): dM_ij / dq_k
        h = np.einsum("nkij,nsj,nsk->nsi", dM, qd3, qd3) - \
            0.5 * np.einsum("nijk,nsj,nsk->nsi", dM, qd3, qd3)
        return h.reshape(qd.shape)

    def within_limits(self, q: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """True where every joint is inside [lower - tol, upper + tol]: bool or (N,) bools."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower - tol) & (q <= self.upper + tol), axis=-1)

    def _batch(self, q: ArrayLike) -> tuple[Array, bool]:
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        q2 = q[None] if single else q
        if q2.ndim != 2 or q2.shape[1] != self.n:
            raise ValueError(f"q: expected shape ({self.n},) or (N, {self.n}), got {q.shape}")
        return q2, single
