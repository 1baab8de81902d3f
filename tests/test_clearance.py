"""The World's clearance and motion bounds, checked against PyBullet and the meshes.

What certifies an edge (tooluse.world.clearance, tooluse.world.spaces): distances that are
those of the collision geometry (PyBullet's hull margin accounted for), clearances that agree
with the contact test, and motion bounds that no point of a link or of the held tool exceeds.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import trimesh

from tooluse.geometry.se3 import make_pose, quat_xyzw_to_matrix
from tooluse.spec import load_task
from tooluse.world import World
from tooluse.world.clearance import ROBOT_HULL_MARGIN_M
from tooluse.world.ik import make_ik_solver
from tooluse.world.spaces import configuration_space

from .conftest import SPECS


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    w = World(load_task(SPECS / "hammer_pulling.yaml"))
    yield w
    w.close()


def _pose(pos: object, orn: object) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = quat_xyzw_to_matrix(np.asarray(orn, dtype=float))
    T[:3, 3] = np.asarray(pos, dtype=float)
    return T


def link_vertices(world: World) -> dict[int, np.ndarray]:
    """Each robot link's collision mesh vertices (k, 3) in its inertial frame, read from the
    files PyBullet loaded (the meshes themselves, not the margin-inflated hulls)."""
    c = world.client
    out: dict[int, np.ndarray] = {}
    for link in range(c.getNumJoints(world.robot_id)):
        pts = []
        for shape in c.getCollisionShapeData(world.robot_id, link):
            if shape[2] != c.GEOM_MESH:
                continue
            mesh = trimesh.load_mesh(shape[4].decode(), force="mesh")
            v = mesh.vertices * np.asarray(shape[3])
            T = _pose(shape[5], shape[6])
            pts.append(v @ T[:3, :3].T + T[:3, 3])
        if pts:
            out[link] = np.vstack(pts)
    return out


def world_vertices(world: World, verts: dict[int, np.ndarray]) -> dict[int, np.ndarray]:
    """The vertices of :func:`link_vertices` in the world frame, at the current configuration."""
    c = world.client
    out = {}
    for link, v in verts.items():
        s = c.getLinkState(world.robot_id, link, computeForwardKinematics=1)
        T = _pose(s[0], s[1])
        out[link] = v @ T[:3, :3].T + T[:3, 3]
    return out


def test_robot_hull_margin_is_measured_and_added_back(world: World) -> None:
    """The hand lowered until the lowest collision vertex of the robot's moving links is
    2.000 mm above the table top: PyBullet reads 1 mm (its margin on URDF hulls), the World's
    clearance reads 2 mm."""
    verts = link_vertices(world)
    q = np.asarray(world.loaded.robot.start_configuration, dtype=float)
    table = world.fixture_ids["table"]
    top = world.client.getAABB(table, -1)[1][2]

    hand = {world.link_index[n] for n in ("panda_hand", "panda_leftfinger", "panda_rightfinger")}

    def lowest(q: np.ndarray, links: set[int] | None = None) -> float:
        world.set_configuration(q)
        return min(float(v[:, 2].min()) for link, v in world_vertices(world, verts).items()
                   if links is None or link in links)

    T = world.fk(q).copy()
    T[2, 3] -= lowest(q, hand) - top - 0.002
    ik = make_ik_solver("fast", model=world.kinematics, link=world.ee_link)
    q2 = ik.solve(T, np.random.default_rng(0), seed=q, max_solutions=1).solutions[0]
    assert lowest(q2) == pytest.approx(top + 0.002, abs=1e-6)  # the hand is lowest
    raw = min(p[8] for p in world.client.getClosestPoints(world.robot_id, table, 0.05)
              if p[3] >= 0)
    assert raw == pytest.approx(0.002 - ROBOT_HULL_MARGIN_M, abs=2e-5)
    assert pytest.approx(0.001) == ROBOT_HULL_MARGIN_M
    assert float(np.min(world.clearance(q2))) == pytest.approx(0.002, abs=2e-5)


def test_clearance_and_the_contact_test_agree(world: World) -> None:
    """Random configurations: a clearance below -0.1 mm is a collision, a collision has a
    clearance below 0.1 mm (the two queries differ only in how PyBullet's float32 solvers
    round near contact)."""
    rng = np.random.default_rng(11)
    seen = {True: 0, False: 0}
    for _ in range(150):
        q = rng.uniform(world.lower, world.upper)
        d = float(np.min(world.clearance(q)))
        hit = world.in_collision(q)
        seen[hit] += 1
        if d < -1e-4:
            assert hit, (q, d)
        if hit:
            assert d < 1e-4, (q, d)
    assert seen[True] > 10 and seen[False] > 10


def test_no_point_moves_farther_than_its_motion_bound(world: World) -> None:
    """Along random straight edges a -> b with the tool held, every collision vertex of every
    moving link, and of the tool, moves at most the bound of its class (against the static
    bodies) from where it was at a."""
    verts = link_vertices(world)
    tool_mesh = trimesh.load_mesh(str(world.loaded.tool_mesh_file), force="mesh")
    tool_v = tool_mesh.vertices * world.loaded.tool.mesh_scale
    T_ee_tool = make_pose([0.0, 0.0, 0.05])
    rng = np.random.default_rng(3)
    with world.holding(T_ee_tool):
        space = configuration_space(world)
        cl = world._clearance
        for _ in range(25):
            a = rng.uniform(world.lower, world.upper)
            b = np.clip(a + rng.uniform(-0.6, 0.6, 7), world.lower, world.upper)
            world.set_configuration(a)
            v0 = world_vertices(world, verts)
            t0 = world.tool_pose()
            tool0 = tool_v @ t0[:3, :3].T + t0[:3, 3]
            for s in np.linspace(0.1, 1.0, 10):
                q = a + s * (b - a)
                bound = np.asarray(space.bound_fn(a, q))  # type: ignore[misc]
                world.set_configuration(q)
                v = world_vertices(world, verts)
                for link, cls in cl.link_class.items():
                    moved = float(np.max(np.linalg.norm(v[link] - v0[link], axis=1)))
                    assert moved <= bound[cls] + 1e-6, (world.link_name[link], moved, bound[cls])
                T = world.tool_pose()
                moved = float(np.max(np.linalg.norm(tool_v @ T[:3, :3].T + T[:3, 3] - tool0,
                                                     axis=1)))
                assert moved <= bound[cl.tool_class] + 1e-6, (moved, bound[cl.tool_class])


def test_a_certified_world_edge_is_free_at_every_fine_sample(world: World) -> None:
    """Edges the configuration space certifies are contact-free when sampled every 1e-3 rad;
    and some random edges are refused (both answers occur)."""
    rng = np.random.default_rng(8)
    space = configuration_space(world)
    q0 = np.asarray(world.loaded.robot.start_configuration, dtype=float)
    answers = {True: 0, False: 0}
    for _ in range(12):
        b = np.clip(q0 + rng.uniform(-1.2, 1.2, 7), world.lower, world.upper)
        free = space.edge_free(q0, b)
        answers[free] += 1
        if free:
            n = int(np.ceil(np.max(np.abs(b - q0)) / 1e-3))
            for s in np.linspace(0.0, 1.0, n + 1):
                assert not world.in_collision(q0 + s * (b - q0))
    assert answers[True] > 0 and answers[False] > 0
