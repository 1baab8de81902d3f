"""A lower bound on the clearance of many configurations at once: the sphere model.

:class:`~tooluse.world.clearance.Clearance` asks PyBullet for the exact clearance of one
configuration (0.2-0.5 ms). :class:`ClearanceBound` answers the same classes, in the same
order, for a batch of configurations (N, n) in one compiled call, with numbers that are never
larger where the bodies are apart:

- each robot link with collision geometry is covered by spheres (its collision hull cut into
  pieces, :func:`~tooluse.geometry.spheres.cover`, reaching at most :data:`ROBOT_SPHERE_M`
  beyond it), in its URDF link frame, placed by the kinematic model's FK; the held
  tool's convex parts the same way (:data:`TOOL_SPHERE_M`), in the end-effector frame through
  the grasp;
- each fixture, and the resting tool's convex parts, by halfspaces that contain it
  (:func:`~tooluse.geometry.spheres.enclosing_planes`: a 26-DOP and its largest facets; a
  cylinder through the prism about it, a concave mesh through its hull);
- a link against a fixture: ``min_s (max_j n_j . c_s - h_j) - r_s``; two covered bodies:
  ``min |c_s - c_t| - r_s - r_t``. Each body's spheres are grouped in clusters of at most
  8 and enclosed by one bounding sphere; the compiled loop (:mod:`tooluse.world.bound_kernel`)
  tests bounding spheres, then clusters nearest first, then their spheres, and stops for a
  class once its bound is not positive.

The geometry is that of PyBullet's collision shapes (:func:`collision_points`, the hulls of
the URDF's meshes without the 1 mm margin, which the exact clearance adds back too), so a
bound that is positive is at most the exact clearance (a test samples 10,000 configurations
per scene, hand empty and holding each tool). Where the bound is not positive it says
nothing; the exact clearance decides there. Covers are computed once per geometry and cached
under the collision cache (``spheres/``), keyed by the points and the tolerance.
"""

from __future__ import annotations

import copy
import hashlib
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.geometry.spheres import bounding_sphere, cluster, cover, enclosing_planes
from tooluse.world.bound_kernel import bound_kernel, reference
from tooluse.world.clearance import Clearance, collision_points
from tooluse.world.shapes import cache_dir, convex_decomposition, read_obj_parts

__all__ = ["BOUND_CAP_M", "ROBOT_SPHERE_M", "TOOL_SPHERE_M", "ClearanceBound", "cached_cover"]

Array = NDArray[np.float64]

ROBOT_SPHERE_M = 0.01
"""How far (m) a robot link's cover may reach beyond the link's enclosing halfspaces (the
``tolerance`` of :func:`~tooluse.geometry.spheres.cover`): smaller bounds closer to the exact
clearance with more spheres (Panda: 581 at 10 mm; the bound's median gap to the exact
clearance 11-12 mm, tests/test_bound.py holds it under 3 cm)."""
TOOL_SPHERE_M = 0.004
"""The same for a held tool's convex parts (m): tools are small and held near the links."""
BOUND_CAP_M = 0.15
"""The bound is computed up to this (m): farther counts as this far. Larger than the exact
clearance's cap, since a bound costs the same whatever it is, and a long edge certifies
with one bound at each end."""
_PAD_M = 2e-6  # PyBullet's link frames are single precision: 1e-7 m, with room
_COVER_VERSION = 2


def cached_cover(points: Array, tolerance: float) -> tuple[Array, Array]:
    """:func:`~tooluse.geometry.spheres.cover` of ``points`` (k, 3, m), cached on disk by the
    points' bytes and the tolerance (a cover costs 0.1-2 s; a world is built in many
    processes)."""
    points = np.ascontiguousarray(np.round(points, 9), dtype=float)  # no float noise in a key
    key = hashlib.sha256(points.tobytes() + repr((tolerance, _PAD_M, _COVER_VERSION)).encode()
                         ).hexdigest()[:32]
    path = cache_dir() / "spheres" / f"{key}.npz"
    if path.is_file():
        with np.load(path) as data:
            return data["centres"], data["radii"]
    centres, radii = cover(points, tolerance, pad=_PAD_M)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
    np.savez(tmp, centres=centres, radii=radii)
    tmp.replace(path)  # atomic: parallel workers never read half a file
    return centres, radii


def _fixture_points(fixture: Any, mesh_file: Path | None) -> Array:
    """World points (k, 3) whose hull contains the fixture's collision geometry."""
    import trimesh  # when used

    from tooluse.spec.scene import BoxShape, CylinderShape

    shape = fixture.shape
    if isinstance(shape, BoxShape):
        half = np.asarray(shape.size_m) / 2.0
        v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    elif isinstance(shape, CylinderShape):  # the 16-gon prism about it
        k = 16
        a = 2 * np.pi * np.arange(k) / k
        r = shape.radius_m / np.cos(np.pi / k)
        ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        h = shape.length_m / 2.0
        v = np.vstack([np.hstack([ring, np.full((k, 1), z)]) for z in (-h, h)])
    else:
        v = trimesh.load_mesh(mesh_file).vertices * shape.scale
    T = fixture.pose.matrix()
    return v @ T[:3, :3].T + T[:3, 3]


def _pad_rows(blocks: list[Array]) -> Array:
    """Blocks (P_i, 4) stacked into (B, max P_i, 4), each padded by repeating its first row
    (a repeated halfspace changes no maximum)."""
    P = max(len(b) for b in blocks)
    return np.stack([np.vstack([b, np.repeat(b[:1], P - len(b), axis=0)]) for b in blocks])


class _Bodies:
    """Bodies covered by spheres, each in one frame, in the kernel's layout
    (:mod:`tooluse.world.bound_kernel`): fine spheres, their clusters, each body's clusters
    and bounding sphere; all local to the body's frame, ``body_frame`` its model link
    index."""

    def __init__(self, covers: list[tuple[Array, Array]], frames: list[int]) -> None:
        sph_c, sph_r, sph_body, cl_c, cl_r, members, cl_start, body_start = \
            [], [], [], [], [], [], [0], [0]
        body_c, body_r = [], []
        s0 = 0
        for b, (centres, radii) in enumerate(covers):
            p_c, p_r, mem = cluster(centres, radii)
            for row in mem:
                idx = np.unique(row) + s0
                members.append(idx)
                cl_start.append(cl_start[-1] + len(idx))
            cl_c.append(p_c)
            cl_r.append(p_r)
            body_start.append(body_start[-1] + len(p_r))
            sph_c.append(centres)
            sph_r.append(radii)
            sph_body.append(np.full(len(radii), b))
            c, r = bounding_sphere(p_c, p_r)
            body_c.append(c)
            body_r.append(r)
            s0 += len(radii)
        self.sph_c, self.sph_r = np.vstack(sph_c), np.concatenate(sph_r)
        self.sph_body = np.concatenate(sph_body).astype(np.int64)
        self.cl_c, self.cl_r = np.vstack(cl_c), np.concatenate(cl_r)
        self.cl_start = np.array(cl_start, dtype=np.int64)
        self.cl_members = np.concatenate(members).astype(np.int64)
        self.body_start = np.array(body_start, dtype=np.int64)
        self.body_c, self.body_r = np.array(body_c), np.array(body_r)
        self.body_frame = np.array(frames, dtype=np.int64)

    def moved(self, T: Array, frame: int) -> _Bodies:
        """These bodies with every centre mapped by the rigid motion ``T`` (4, 4) and their
        frame ``frame``: a held tool's spheres from its frame into the hand's."""
        out = copy.copy(self)
        R, p = T[:3, :3], T[:3, 3]
        out.sph_c, out.cl_c, out.body_c = (x @ R.T + p for x in (self.sph_c, self.cl_c,
                                                                  self.body_c))
        out.body_frame = np.full_like(self.body_frame, frame)
        return out

    def __add__(self, other: _Bodies) -> _Bodies:
        """The bodies of both, ``other``'s after these (its indices shifted)."""
        out = copy.copy(self)
        S, K, B = len(self.sph_r), len(self.cl_r), len(self.body_r)
        out.sph_c, out.sph_r = np.vstack([self.sph_c, other.sph_c]), np.r_[self.sph_r,
                                                                            other.sph_r]
        out.sph_body = np.r_[self.sph_body, other.sph_body + B]
        out.cl_c, out.cl_r = np.vstack([self.cl_c, other.cl_c]), np.r_[self.cl_r, other.cl_r]
        out.cl_start = np.r_[self.cl_start, other.cl_start[1:] + self.cl_start[-1]]
        out.cl_members = np.r_[self.cl_members, other.cl_members + S]
        out.body_start = np.r_[self.body_start, other.body_start[1:] + K]
        out.body_c, out.body_r = np.vstack([self.body_c, other.body_c]), np.r_[self.body_r,
                                                                                other.body_r]
        out.body_frame = np.r_[self.body_frame, other.body_frame]
        return out


class ClearanceBound:
    """The sphere model of one World: lower bounds of its :class:`Clearance` classes for
    batches of configurations (see the module docstring). Built by the World."""

    def __init__(self, world: Any, clearance: Clearance) -> None:
        """``world``: the World (its client, kinematic model, robot and fixtures, at its
        current configuration); ``clearance``: its exact :class:`Clearance` (the classes)."""
        self.world = world
        self.exact = clearance
        c, km = world.client, world.kinematics
        self.links = list(clearance.shaped)  # PyBullet link indices with collision geometry
        self.model_index = {link: km.link_index(world.link_name[link]) for link in self.links}
        self.link_covers = []
        for link in self.links:
            local = collision_points(c, world.robot_id, link, local=True)
            self.link_covers.append(cached_cover(local, ROBOT_SPHERE_M))
        # the tool's parts, in the tool frame
        parts = read_obj_parts(convex_decomposition(world.loaded.tool_mesh_file))
        scale = world.loaded.tool.mesh_scale
        self.tool_parts = [p * scale for p in parts]
        tc, tr = zip(*(cached_cover(p, TOOL_SPHERE_M) for p in self.tool_parts), strict=True)
        self.tool_cover = (np.vstack(tc), np.concatenate(tr))
        self.tool_part_planes = [enclosing_planes(p) for p in self.tool_parts]
        self.tool_planes = enclosing_planes(np.vstack(self.tool_parts))
        # the fixtures, in the world frame
        loaded = world.loaded
        self.fixture_planes = {
            world.fixture_ids[f.name]: enclosing_planes(
                _fixture_points(f, loaded.fixture_mesh_files.get(f.name)))
            for f in loaded.scene.fixtures}
        # links no arm joint moves (the base): static, so judged by their hulls' halfspaces
        self.static_links = {link for link in self.links
                             if not any(km.moved_by(world.link_name[link]))}
        self.static_link_planes = {
            link: enclosing_planes(collision_points(c, world.robot_id, link))
            for link in self.static_links}
        frames = [self.model_index[link] for link in self.links]
        self.robot_bodies = _Bodies(self.link_covers, frames)
        self.tool_bodies = _Bodies([self.tool_cover], [0])  # in the tool frame
        self._terms: dict[tuple[Any, ...], tuple[Any, ...]] = {}

    @property
    def sphere_count(self) -> int:
        """Fine spheres of the robot's links."""
        return len(self.robot_bodies.sph_r)

    # -- the terms of the classes -----------------------------------------------------------

    def _static_objects(self, held: bool) -> tuple[list[object], Array, Array, Array]:
        """The static bodies in groups: each group's body (a PyBullet id, or ``("robot",
        link)`` for a robot link no joint moves), halfspaces enclosing it (G, P, 4, world
        frame), its objects' first index (G + 1,) and the objects' halfspaces (O, P, 4): each
        fixture and static link one group of one object and, when not held, the tool where
        it is, a group of its convex parts."""
        ids: list[object] = list(self.fixture_planes)
        groups = [self.fixture_planes[f] for f in ids]
        for link in sorted(self.static_links):
            ids.append(("robot", link))
            groups.append(self.static_link_planes[link])
        objects = list(groups)
        start = list(range(len(ids) + 1))
        if not held:
            T = self.world._T_world_tool

            def moved(planes: Array) -> Array:
                n = planes[:, :3] @ T[:3, :3].T
                return np.hstack([n, (planes[:, 3] + n @ T[:3, 3])[:, None]])

            groups.append(moved(self.tool_planes))
            objects += [moved(p) for p in self.tool_part_planes]
            start.append(len(objects))
            ids.append(self.world.tool_id)
        padded = _pad_rows(groups + objects)
        return (ids, np.ascontiguousarray(padded[:len(groups)]),
                np.array(start, dtype=np.int64), np.ascontiguousarray(padded[len(groups):]))

    def _setup(self, ok: frozenset[tuple[int, int, int, int]]) -> tuple[Any, ...]:
        """The bodies, static objects and terms of every class for the allowed pairs ``ok``
        and what the world holds: (class, body, static object) and (class, body, body)
        rows, cached."""
        w, cl = self.world, self.exact
        held = w.T_ee_tool is not None
        key = (ok, held, w._T_world_tool.tobytes() if not held else w.T_ee_tool.tobytes())
        found = self._terms.get(key)
        if found is not None:
            return found
        if len(self._terms) > 64:  # a grasp each: keep the cache small
            self._terms.clear()
        robot, tool = w.robot_id, w.tool_id
        ids, group_planes, group_start, planes = self._static_objects(held)
        bodies = self.robot_bodies
        gi = {link: i for i, link in enumerate(self.links)}
        tool_body = len(self.links)
        if held:  # the tool's spheres in the hand's frame, through the grasp
            bodies = bodies + self.tool_bodies.moved(w.T_ee_tool,
                                                     w.kinematics.link_index(w.ee_link))
        static = []  # (class, body, object group)
        group = {body: o for o, body in enumerate(ids)}
        for link in cl.moving:
            for o, body in enumerate(ids):
                if isinstance(body, int) and (robot, link, body, -1) not in ok:
                    static.append((cl.link_class[link], gi[link], o))
        if held:
            for o, body in enumerate(ids):
                if isinstance(body, int) and (tool, -1, body, -1) not in ok:
                    static.append((cl.tool_class, tool_body, o))
        pairs = []  # (class, body a, body b)
        for (a, b), k in cl.pair_class.items():
            if (robot, a, robot, b) in ok:
                continue
            if a in self.static_links or b in self.static_links:
                fixed, other = (a, b) if a in self.static_links else (b, a)
                static.append((k, gi[other], group[("robot", fixed)]))
            else:
                pairs.append((k, gi[a], gi[b]))
        if held:
            for j, link in enumerate(cl.moving):
                if link not in cl.rigid_with_hand and (robot, link, tool, -1) not in ok:
                    pairs.append((cl.first_tool_pair + j, gi[link], tool_body))
        found = (bodies, (group_planes, group_start, planes),
                 np.array(static, dtype=np.int64).reshape(-1, 3),
                 np.array(pairs, dtype=np.int64).reshape(-1, 3))
        self._terms[key] = found
        return found

    # -- the bound --------------------------------------------------------------------------

    def __call__(self, Q: Array, ok: frozenset[tuple[int, int, int, int]],
                 cap: float = BOUND_CAP_M) -> Array:
        """Lower bounds (N, C) (m, at most ``cap``) of the exact clearance classes at the
        configurations ``Q`` (N, n), the pairs in ``ok`` allowed: where a bound is positive
        the exact clearance is at least that; where it is not, nothing is said."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        b, objects, static, pairs = self._setup(ok)
        frames = np.ascontiguousarray(self.world.kinematics.link_poses(Q))  # (N, L, 4, 4)
        out = np.full((len(Q), self.exact.size), float(cap))
        bound_kernel(frames, b.sph_c, b.sph_r, b.cl_c, b.cl_r, b.cl_start, b.cl_members,
                     b.body_frame, b.body_c, b.body_r, b.body_start, *objects, static, pairs,
                     b.sph_body, out)
        return out

    def reference(self, Q: Array, ok: frozenset[tuple[int, int, int, int]],
                  cap: float = BOUND_CAP_M) -> Array:
        """:meth:`__call__` computed by :func:`~tooluse.world.bound_kernel.reference` (every
        sphere, no pruning; for tests)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        b, (_, group_start, planes), static, pairs = self._setup(ok)
        out = np.full((len(Q), self.exact.size), float(cap))
        reference(self.world.kinematics.link_poses(Q), b.sph_c, b.sph_r, b.body_frame,
                  b.sph_body, group_start, planes, static, pairs, out)
        return out
