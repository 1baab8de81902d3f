"""The sphere model's clearance bound (tooluse.world.bound) against PyBullet's exact clearance.

The bound is what lets a certified edge skip the exact clearance, so it must never exceed it:
checked on 10,000 configurations of every built-in scene, hand empty and holding the scene's
tool, class by class. The covers enclose every vertex of the geometry PyBullet collides (the
link meshes read from the files PyBullet loaded, not from the code under test); the compiled
kernel and FK equal their plain numpy forms.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from tooluse.model.samplers import sample_grasp
from tooluse.spec import load_task
from tooluse.world import World
from tooluse.world.bound import BOUND_CAP_M
from tooluse.world.shapes import convex_decomposition, read_obj_parts

from .conftest import SPECS
from .test_clearance import _pose, link_vertices

SCENES = [("hammer_pulling", None), ("knife_cutting", None), ("screw_driving", None),
          ("wrench_turning", None), ("screw_driving", "xarm6")]
"""Every built-in scene with the Panda, and the xArm 6 in one (its own meshes)."""


@pytest.fixture(scope="module", params=SCENES, ids=lambda p: "-".join(x for x in p if x))
def world(request: pytest.FixtureRequest) -> Iterator[World]:
    task, robot = request.param
    w = World(load_task(SPECS / f"{task}.yaml", robot=robot))
    yield w
    w.close()


def _configurations(world: World, n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(world.lower, world.upper, (n, len(world.lower)))


def _grasp(world: World) -> np.ndarray:
    return sample_grasp(world.loaded, np.random.default_rng(0)).T_ee_tool


@pytest.mark.parametrize("held", [False, True])
def test_the_bound_never_exceeds_the_exact_clearance(world: World, held: bool) -> None:
    """10,000 configurations: wherever a class's bound is positive, PyBullet's clearance of
    that class is at least as large (both capped at the bound's cap). The bound is also
    useful: positive for nearly every class that is clear, and within a few cm."""
    Q = _configurations(world, 10_000, seed=1 + held)
    with world.holding(_grasp(world) if held else None):
        B = world.clearance_bound(Q, cap=BOUND_CAP_M)
        E = np.array([world.clearance(q, cap=BOUND_CAP_M) for q in Q])
    over = B - np.maximum(E, 0.0)
    worst = np.unravel_index(np.argmax(over), over.shape)
    assert over.max() <= 1e-6, f"bound {B[worst]:.6f} > exact {E[worst]:.6f} at {worst}"
    clear = E > 0.01
    assert (B[clear] > 0).mean() > 0.97
    near = clear & (E < BOUND_CAP_M)
    assert np.median((E - B)[near]) < 0.03


def test_where_the_bound_is_positive_nothing_touches(world: World) -> None:
    """The fast check's shortcut (``free_fn``): a configuration whose every bound is positive
    has no contact by :meth:`World.in_collision`."""
    Q = _configurations(world, 1000, seed=7)
    free = world.clearance_bound(Q, cap=1e-3).min(axis=1) > 0
    hit = np.array([world.in_collision(q) for q in Q])
    assert not (free & hit).any()
    # and it clears most of what is clear: 95 % on the Panda; 65 % on the xArm 6, whose link 5
    # and gripper base are 19 mm apart (median), which two 10 mm covers do not resolve
    assert free.sum() > 0.6 * (~hit).sum()


def test_every_collision_vertex_lies_in_its_links_spheres(world: World) -> None:
    """Each link's spheres, placed by the numpy FK, contain every vertex of the link's
    collision meshes as PyBullet placed them (its single-precision frames: 1e-6 m)."""
    bound = world.sphere_model
    verts = link_vertices(world)
    for q in _configurations(world, 3, seed=11):
        world.set_configuration(q)
        poses = world.kinematics.link_poses(q)
        b = bound.robot_bodies
        for i, link in enumerate(bound.links):
            if link not in verts:
                continue
            s = world.client.getLinkState(world.robot_id, link, computeForwardKinematics=1)
            V = verts[link] @ _pose(s[0], s[1])[:3, :3].T + np.asarray(s[0])
            idx = np.flatnonzero(b.sph_body == i)
            T = poses[b.body_frame[i]]
            C = b.sph_c[idx] @ T[:3, :3].T + T[:3, 3]
            d = (np.linalg.norm(V[:, None] - C[None], axis=2) - b.sph_r[idx][None]).min(axis=1)
            assert d.max() <= 1e-6, f"{world.link_name[link]}: a vertex {d.max():.2e} m out"


def test_every_tool_vertex_lies_in_the_tool_spheres(world: World) -> None:
    bound = world.sphere_model
    parts = read_obj_parts(convex_decomposition(world.loaded.tool_mesh_file))
    V = np.vstack(parts) * world.loaded.tool.mesh_scale
    C, R = bound.tool_cover
    d = (np.linalg.norm(V[:, None] - C[None], axis=2) - R[None]).min(axis=1)
    assert d.max() <= 0.0


@pytest.mark.parametrize("held", [False, True])
def test_the_compiled_kernel_equals_every_sphere_pair(world: World, held: bool) -> None:
    """With pruning, the kernel finds the least sphere distance of every class that the
    plain numpy form finds from all of them (where that is positive; a bound that is not
    positive is not positive in both)."""
    Q = _configurations(world, 60, seed=13)
    with world.holding(_grasp(world) if held else None):
        ok, _ = world._allowed_ids(())
        model = world.sphere_model
        for cap in (1e-3, 0.05, BOUND_CAP_M):
            fast, slow = model(Q, ok, cap), model.reference(Q, ok, cap)
            assert ((fast > 0) == (slow > 0)).all()
            np.testing.assert_allclose(np.where(slow > 0, fast, 0.0),
                                       np.where(slow > 0, slow, 0.0), atol=1e-12)


def test_compiled_fk_equals_the_numpy_form(world: World) -> None:
    km = world.kinematics
    Q = _configurations(world, 50, seed=17)
    np.testing.assert_allclose(km.link_poses(Q), km.link_poses_numpy(Q), atol=1e-12)
    np.testing.assert_allclose(km.link_poses(Q[0]), km.link_poses_numpy(Q[0]), atol=1e-12)
