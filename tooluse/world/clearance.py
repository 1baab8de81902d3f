"""Clearance of a configuration, and how far things can move: what certifies an edge.

An edge ``a -> b`` of joint space (straight interpolation) is certified free when nothing can
pass between the configurations checked on it. The pairs of bodies that may not touch fall
into *classes*, each with a bound on how far its bodies move relative to each other along
the edge, ``L_c(a, b) = sum_i r_ci |b_i - a_i|``:

- a moving robot link against the static bodies (fixtures, the resting tool): ``r_ci`` bounds
  the distance from joint i's axis to any point of the link, for the joints that move it;
- the held tool against the static bodies: the same for the tool;
- two links that move relative to each other, and a link against the held tool: the joints
  that move one but not the other, about which the farther body turns (the joints that move
  both carry them along together). The hand and its fingers never move relative to the held
  tool; where they are against it is the grasp configuration's business, so they are not
  queried while it is held.

The distance from joint i's origin to a link origin downstream is at most the sum of the fixed
offsets in between (:meth:`KinematicModel.origin_distance_bounds`), and every point of a link
is within its radius (:func:`link_radii`) of its origin, so the bounds hold in every
configuration. An edge is free when, for every class, the clearances at its ends add up to more
than its bound (the planners bisect until they do, :class:`~tooluse.planners.space.Space`).

:class:`Clearance` answers the clearance of the current configuration, per class, in metres,
up to a cap, with PyBullet's ``getClosestPoints``; a pair whose bounding boxes are farther
apart than the distance in question is not queried. Distances are those of the collision
geometry: PyBullet inflates the convex hulls it builds from a URDF by a margin
(:data:`ROBOT_HULL_MARGIN_M`, which ``changeDynamics(collisionMargin=0)`` does not reach; a
test measures it), which is added back.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.geometry.se3 import quat_xyzw_to_matrix

__all__ = ["ROBOT_HULL_MARGIN_M", "Clearance", "collision_points", "link_radii"]

Array = NDArray[np.float64]

ROBOT_HULL_MARGIN_M = 1e-3
"""PyBullet's collision margin on the convex hulls of a URDF's mesh links (m): a link 2.000 mm
from a box reads 1.000 mm (tests/test_world.py measures it)."""


def _pose(pos: Sequence[float], orn: Sequence[float]) -> Array:
    T = np.eye(4)
    T[:3, :3] = quat_xyzw_to_matrix(orn)
    T[:3, 3] = pos
    return T


def collision_points(client: Any, body: int, link: int, local: bool = False) -> Array | None:
    """The points (k, 3, m) whose convex hull is the collision geometry of ``link`` of
    ``body`` (a mesh's vertices, for PyBullet collides a URDF mesh as its hull; the corners of
    a box; the corners of a cube enclosing any other primitive), without PyBullet's hull
    margin: in the world frame at the current configuration, or with ``local`` in the link's
    URDF frame (from the URDF's own offsets, so the same bytes in every process and state);
    None when the link has none."""
    import trimesh  # when used: reading a store needs no mesh library

    shapes = client.getCollisionShapeData(body, link)
    if not shapes:
        return None
    if local:  # the inertial frame in the link frame
        info = client.getDynamicsInfo(body, link)
        inertial = (info[3], info[4])
    elif link == -1:
        inertial = client.getBasePositionAndOrientation(body)
    else:
        state = client.getLinkState(body, link, computeForwardKinematics=True)
        inertial = (state[0], state[1])
    out = []
    for shape in shapes:
        kind, dims, path = shape[2], np.asarray(shape[3], dtype=float), shape[4]
        T = _pose(*inertial) @ _pose(shape[5], shape[6])
        if kind == client.GEOM_MESH and path:
            mesh = trimesh.load_mesh(path.decode() if isinstance(path, bytes) else path,
                                     force="mesh")
            v = mesh.vertices * dims
        else:  # a primitive: its bounding box
            half = np.abs(dims) / 2.0 if kind == client.GEOM_BOX else np.full(3, dims.max())
            v = np.array(list(itertools.product(*[(-h, h) for h in half])))
        out.append(v @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)


def link_radii(client: Any, body: int, links: Sequence[int]) -> dict[int, float]:
    """For each link of ``body`` with collision geometry: the largest distance (m) from its
    link frame origin to its collision geometry (:func:`collision_points`), margin included.
    Rigid, so one configuration tells."""
    out: dict[int, float] = {}
    for link in links:
        points = collision_points(client, body, link)
        if points is None:
            continue
        if link == -1:
            origin = np.asarray(client.getBasePositionAndOrientation(body)[0])
        else:
            origin = np.asarray(client.getLinkState(body, link,
                                                    computeForwardKinematics=True)[4])
        r = float(np.max(np.linalg.norm(points - origin, axis=1)))
        out[link] = r + ROBOT_HULL_MARGIN_M
    return out


def _gaps(lo_a: Array, hi_a: Array, lo_b: Array, hi_b: Array) -> Array:
    """Distances between axis-aligned boxes, row by row (0 when they overlap): a lower bound
    of the distance between anything inside them."""
    gap = np.maximum(0.0, np.maximum(lo_a - hi_b, lo_b - hi_a))
    return np.sqrt(np.einsum("ij,ij->i", gap, gap))


class Clearance:
    """The classes of pairs of one World and their clearances (built by the World; see
    :meth:`World.clearance` and :meth:`World.motion_bounds`).

    Class order: one per moving robot link (against the static bodies), then the held tool
    (against the static bodies), then one per pair of robot links that move relative to each
    other, then one per robot link against the held tool. Without a held tool its classes
    stay at the cap."""

    def __init__(self, world: Any, link_radius: dict[int, float]) -> None:
        """``world``: the :class:`~tooluse.world.world.World` that builds it (its client, body
        ids, links and allowed pairs); ``link_radius``: :func:`link_radii` of its robot."""
        self.world = world
        c = world.client
        self.closest, self.aabb = c.getClosestPoints, c.getAABB
        km = world.kinematics
        self.radius = link_radius
        self.moving = [link for link in sorted(link_radius) if link >= 0
                       and any(km.moved_by(world.link_name[link]))]
        self.shaped = sorted(link_radius)
        moved = {link: km.moved_by(world.link_name[link]) for link in self.shaped}
        allowed = {frozenset((world.link_index[a], world.link_index[b]))
                   for a, b in world.loaded.robot.allowed_collisions}
        self.self_pairs = [(a, b) for a, b in itertools.combinations(self.shaped, 2)
                           if frozenset((a, b)) not in allowed and moved[a] != moved[b]]
        self.n_links = len(self.moving)
        self.tool_class = self.n_links
        self.first_self = self.n_links + 1
        self.first_tool_pair = self.first_self + len(self.self_pairs)
        self.size = self.first_tool_pair + len(self.moving)
        self.link_class = {link: k for k, link in enumerate(self.moving)}
        hand = km.moved_by(world.ee_link)
        self.rigid_with_hand = {link for link in self.moving if moved[link] == hand}
        self.pair_class = {pair: self.first_self + k for k, pair in enumerate(self.self_pairs)}
        index = {link: i for i, link in enumerate(self.shaped)}
        self.pi = np.array([index[a] for a, _ in self.self_pairs], dtype=int)
        self.pj = np.array([index[b] for _, b in self.self_pairs], dtype=int)
        self.mi = np.array([index[link] for link in self.moving], dtype=int)
        boxes = {f: np.array(c.getAABB(f, -1)) for f in world.fixture_ids.values()}
        self.fixtures = list(boxes)
        self.fixture_lo = np.array([boxes[f][0] for f in self.fixtures])
        self.fixture_hi = np.array([boxes[f][1] for f in self.fixtures])
        self._local_terms: dict[bool, tuple[Array, Array, Array, Array]] = {}

    def robot_allowed(self, ok: frozenset[tuple[int, int, int, int]], body: int) -> bool:
        """Whether every moving robot link may touch ``body`` (then its distances do not
        matter)."""
        robot = self.world.robot_id
        return all((robot, link, body, -1) in ok for link in self.moving)

    def _terms(self, held: bool) -> list[list[tuple[int, float | None, Array]]]:
        """Per class, the bodies whose motion it bounds: (model link index of the body's
        centre, its radius (None: the held tool's), the joints that move it relative to the
        other body of the pair)."""
        w = self.world
        km = w.kinematics
        name = w.link_name
        ee = km.link_index(w.ee_link)
        ee_moved = np.array(km.moved_by(w.ee_link))

        def moved(link: int) -> Array:
            return np.array(km.moved_by(name[link]))

        terms: list[list[tuple[int, float | None, Array]]] = [[] for _ in range(self.size)]
        for link in self.moving:
            terms[self.link_class[link]] = [(km.link_index(name[link]), self.radius[link],
                                             moved(link))]
        if held:
            terms[self.tool_class] = [(ee, None, ee_moved)]
        for (a, b), k in self.pair_class.items():
            ma, mb = moved(a), moved(b)
            terms[k] = [(km.link_index(name[b]), self.radius[b], mb & ~ma),
                        (km.link_index(name[a]), self.radius[a], ma & ~mb)]
        if held:
            for j, link in enumerate(self.moving):
                terms[self.first_tool_pair + j] = [(ee, None, ee_moved & ~moved(link))]
        return terms

    def bounds(self, tool_radius: float) -> Array:
        """``R`` (C, n), m: row c bounds, in every configuration, how far the bodies of class
        c move relative to each other per radian of each joint (see the module docstring);
        ``tool_radius`` (m) bounds the held tool's points about the end-effector origin (0:
        no tool held)."""
        reach = self.world.kinematics.origin_distance_bounds()
        R = np.zeros((self.size, self.world.kinematics.n))
        for c, terms in enumerate(self._terms(tool_radius > 0)):
            for center, extent, mask in terms:
                e = tool_radius if extent is None else extent
                for k in np.flatnonzero(mask):
                    R[c, k] += reach[k][center] + e
        return R

    def local_batch(self, poses: Array, tool_radius: float) -> Array:
        """``r`` (N, C, n), m: the same as :meth:`bounds` at each configuration of the link
        poses ``poses`` (N, L, 4, 4, :meth:`KinematicModel.link_poses`): the distance of each
        body's centre from each joint's axis there, plus its radius (and 1 µm)."""
        km = self.world.kinematics
        key = tool_radius > 0
        cache = self._local_terms.get(key)
        if cache is None:
            terms = self._terms(tool_radius > 0)
            rows = [(c, center, extent, mask) for c, ts in enumerate(terms)
                    for center, extent, mask in ts if mask.any()]
            onehot = np.zeros((self.size, len(rows)))
            onehot[[r[0] for r in rows], np.arange(len(rows))] = 1.0
            cache = self._local_terms[key] = (
                onehot, np.array([r[1] for r in rows], int),
                np.array([np.nan if r[2] is None else r[2] for r in rows]),
                np.array([r[3] for r in rows], dtype=float))
        onehot, center, extent, mask = cache
        extent = np.where(np.isnan(extent), tool_radius, extent) + 1e-6
        unique, row = np.unique(center, return_inverse=True)
        joint_T = poses[:, km._arm_joint_child]  # (N, n, 4, 4)
        joint_o = joint_T[..., :3, 3]
        axes = np.einsum("nkij,kj->nki", joint_T[..., :3, :3], km._axes)
        v = poses[..., :3, 3][:, unique, None] - joint_o[:, None]  # (N, U, n, 3)
        dist = np.linalg.norm(np.cross(v, axes[:, None]), axis=3)  # (N, U, n), axes unit
        return np.einsum("ct,ntk->nck", onehot, mask * (dist[:, row.reshape(-1)]
                                                        + extent[:, None]))

    def __call__(self, ok: frozenset[tuple[int, int, int, int]], cap: float) -> Array:
        """The clearance (m, at most ``cap``) of each class in the current configuration,
        the pairs in ``ok`` allowed; negative where something penetrates."""
        w = self.world
        robot, tool = w.robot_id, w.tool_id
        margin = ROBOT_HULL_MARGIN_M
        held = w.T_ee_tool is not None
        d = np.full(self.size, cap)
        boxes = np.array([np.concatenate(self.aabb(robot, link)) for link in self.shaped])
        lo, hi = boxes[:, :3], boxes[:, 3:]
        mlo, mhi = lo[self.mi], hi[self.mi]
        link_class = self.link_class
        t_lo, t_hi = (np.asarray(v) for v in self.aabb(tool, -1))
        # box gaps of every moving link to every fixture and to the tool, at once (M, F + 1)
        olo = np.vstack([self.fixture_lo, t_lo])
        ohi = np.vstack([self.fixture_hi, t_hi])
        gap = np.maximum(0.0, np.maximum(mlo[:, None, :] - ohi[None], olo[None] - mhi[:, None, :]))
        gaps_mf = np.sqrt(np.einsum("mfi,mfi->mf", gap, gap))
        near = gaps_mf.min(axis=0) < cap
        link_tool = gaps_mf[:, -1]
        for k, f in enumerate(self.fixtures):
            if near[k] and not self.robot_allowed(ok, f):
                for p in self.closest(robot, f, cap):
                    cls = link_class.get(p[3])
                    if cls is not None and (p[1], p[3], p[2], p[4]) not in ok:
                        d[cls] = min(d[cls], p[8] + margin)
        if held:
            far = _gaps(self.fixture_lo, self.fixture_hi, t_lo[None], t_hi[None])
            for k, f in enumerate(self.fixtures):
                if far[k] < cap and (tool, -1, f, -1) not in ok:
                    for p in self.closest(tool, f, cap):
                        if (p[1], p[3], p[2], p[4]) not in ok:
                            d[self.tool_class] = min(d[self.tool_class], p[8])
        if held:  # the links that move relative to the hand (the hand and fingers carry
            # the tool along: their distances to it were those of the grasp configuration)
            for j in np.flatnonzero(link_tool < cap):
                link = self.moving[j]
                if link not in self.rigid_with_hand and (robot, link, tool, -1) not in ok:
                    cls = self.first_tool_pair + j
                    for p in self.closest(robot, tool, cap, link, -1):
                        d[cls] = min(d[cls], p[8] + margin)
        elif near[-1] and not self.robot_allowed(ok, tool):
            for p in self.closest(robot, tool, cap):
                cls = link_class.get(p[3])
                if cls is not None and (p[1], p[3], p[2], p[4]) not in ok:
                    d[cls] = min(d[cls], p[8] + margin)
        gaps = _gaps(lo[self.pi], hi[self.pi], lo[self.pj], hi[self.pj])
        for k in np.flatnonzero(gaps < cap):
            a, b = self.self_pairs[k]
            if (robot, a, robot, b) in ok:
                continue
            cls = self.first_self + int(k)
            for p in self.closest(robot, robot, cap, a, b):
                d[cls] = min(d[cls], p[8] + 2.0 * margin)
        return d
