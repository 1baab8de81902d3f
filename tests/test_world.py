"""The World and the numpy kinematics, checked against PyBullet and finite differences."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import numpy as np
import pytest

from tooluse.geometry.se3 import invert, make_pose, quat_xyzw_to_matrix, rpy_to_matrix
from tooluse.spec import load_task
from tooluse.world import World
from tooluse.world.world import pair_allowed

from .conftest import SPECS

LINKS = ("panda_link2", "panda_link4", "panda_link7", "panda_hand", "panda_leftfinger",
         "panda_grasptarget")


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    w = World(load_task(SPECS / "hammer_pulling.yaml"))
    yield w
    w.close()


def _random_q(world: World, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    return rng.uniform(world.lower, world.upper, size=None if n is None else (n, 7))


def test_fk_agrees_with_pybullet_link_states(world: World) -> None:
    """PyBullet reports each link's inertial (COM) frame in double precision; our link pose
    times the URDF inertial offset must match it to 1e-9 m. (Its link-frame output goes
    through float32 and is only good to ~1e-7 m, so we compare the COM frame.)"""
    rng = np.random.default_rng(1)
    c, km = world.client, world.kinematics
    for _ in range(30):
        q = _random_q(world, rng)
        world.set_configuration(q)
        for name in LINKS:
            state = c.getLinkState(world.robot_id, world.link_index[name],
                                   computeForwardKinematics=True)
            T = world.fk(q, name)
            inertial = world.loaded.urdf.inertials[name]
            T_com = T @ make_pose(inertial.com_xyz, rpy_to_matrix(inertial.com_rpy))
            assert np.abs(T_com[:3, 3] - state[0]).max() <= 1e-9
            np.testing.assert_allclose(T_com[:3, :3], quat_xyzw_to_matrix(state[1]), atol=1e-9)
            assert np.abs(T[:3, 3] - state[4]).max() <= 1e-6  # float32 link frame
    batch = _random_q(world, rng, 20)
    np.testing.assert_allclose(km.fk(batch, "panda_hand"),
                               np.stack([km.fk(q, "panda_hand") for q in batch]), atol=1e-12)


def test_batched_kinematics_equal_the_single_configuration_code(world: World) -> None:
    """FK of every link, Jacobians and gravity torques of a batch (N, n) equal the same
    functions called one configuration at a time, to 1e-12 (the planners' loops take the
    batched forms)."""
    km = world.kinematics
    Q = _random_q(world, np.random.default_rng(5), 20)
    np.testing.assert_allclose(km.link_poses(Q), np.stack([km.link_poses(q) for q in Q]),
                               atol=1e-12)
    for frame in ("world", "local"):
        np.testing.assert_allclose(km.jacobian(Q, world.ee_link, frame=frame),
                                   np.stack([km.jacobian(q, world.ee_link, frame=frame)
                                             for q in Q]), atol=1e-12)
    np.testing.assert_allclose(km.gravity_torques(Q), np.stack([km.gravity_torques(q)
                                                                for q in Q]), atol=1e-12)


@pytest.mark.parametrize("frame", ["world", "local"])
def test_jacobian_matches_finite_differences_of_fk(world: World, frame: str) -> None:
    rng = np.random.default_rng(2)
    eps = 1e-6
    for _ in range(10):
        q = _random_q(world, rng)
        J = world.jacobian(q, frame=frame)
        T0 = world.fk(q)
        assert J.shape == (6, 7)
        for k in range(7):
            dq = np.zeros(7)
            dq[k] = eps
            Tp, Tm = world.fk(q + dq), world.fk(q - dq)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
            W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * eps) @ T0[:3, :3].T  # skew(omega), world
            w = np.array([W[2, 1], W[0, 2], W[1, 0]])
            if frame == "local":
                v, w = T0[:3, :3].T @ v, T0[:3, :3].T @ w
            np.testing.assert_allclose(J[:3, k], v, atol=1e-7)
            np.testing.assert_allclose(J[3:, k], w, atol=1e-7)


def test_gravity_torques_agree_with_pybullet_inverse_dynamics(world: World) -> None:
    rng = np.random.default_rng(3)
    c = world.client
    movable = [j for j in range(c.getNumJoints(world.robot_id))
               if c.getJointInfo(world.robot_id, j)[2] != c.JOINT_FIXED]
    for _ in range(20):
        q = _random_q(world, rng)
        world.set_configuration(q)
        positions = [c.getJointState(world.robot_id, j)[0] for j in movable]
        zeros = [0.0] * len(movable)
        tau = np.array(c.calculateInverseDynamics(world.robot_id, positions, zeros, zeros))
        np.testing.assert_allclose(world.gravity_torques(q, with_tool=False), tau[:7],
                                   atol=1e-9)
    Q = _random_q(world, rng, 5)
    np.testing.assert_allclose(world.kinematics.gravity_torques(Q),
                               np.stack([world.kinematics.gravity_torques(q) for q in Q]))


def test_static_torques_equal_gravity_minus_jacobian_transpose_wrench(world: World) -> None:
    """The one-pass torques (used by C2 and xi_a) against the explicit Jacobian at the point,
    single and batched: g(q) - J_p^T w."""
    rng = np.random.default_rng(4)
    km = world.kinematics
    Q = _random_q(world, rng, 12)
    points = rng.uniform(-0.5, 0.8, size=(12, 3))
    wrenches = rng.normal(0.0, 20.0, size=(12, 6))
    batch = km.static_torques(Q, link=world.ee_link, point_world=points, wrench_world=wrenches)
    for q, p, w, tau in zip(Q, points, wrenches, batch, strict=True):
        point_ee = (invert(world.fk(q)) @ np.append(p, 1.0))[:3]
        J = km.jacobian(q, world.ee_link, point=point_ee)
        expected = km.gravity_torques(q) - J.T @ w
        np.testing.assert_allclose(tau, expected, atol=1e-9)
        single = km.static_torques(q, link=world.ee_link, point_world=p, wrench_world=w,
                                   include_gravity=False)
        np.testing.assert_allclose(single, -J.T @ w, atol=1e-9)


def test_limits_are_arrays_from_the_urdf(world: World) -> None:
    np.testing.assert_allclose(world.torque_limits, [87, 87, 87, 87, 12, 12, 12])
    assert world.lower.shape == world.upper.shape == (7,)
    assert np.all(world.lower < world.upper)
    assert (world.lower[3], world.upper[3]) == (-3.1416, 0.0)  # panda_joint4's URDF <limit>


@pytest.mark.parametrize("task", ["hammer_pulling", "screw_driving", "wrench_turning",
                                  "knife_cutting"])
def test_start_is_free_and_the_tool_rests_on_its_holder(task: str) -> None:
    """The scene as built: the tool's mesh rests on its holder's pocket floor (no gap below
    it, nothing inside the holder), and it touches no other fixture."""
    import trimesh

    from tooluse.tools.checks import contains, vertical_gap

    loaded = load_task(SPECS / f"{task}.yaml")
    rest = loaded.scene.tool_rest
    holder = trimesh.load_mesh(loaded.fixture_mesh_files[rest.fixture])
    T_mm = rest.pose.matrix()
    T_mm[:3, 3] *= 1000.0
    tool = trimesh.load_mesh(loaded.tool_mesh_file).apply_transform(T_mm)
    assert abs(vertical_gap(tool, holder)) < 1e-3  # mm
    assert not np.any(contains(holder, tool.vertices[::3] + np.array([0.0, 0.0, 0.01])))
    with World(loaded) as w:
        assert w.rest_contacts == []  # measured with every pair enabled, on loading
        assert w.contacts(w.loaded.robot.start_configuration) == []
        others = [f for n, f in w.fixture_ids.items() if n != rest.fixture]
        assert all(pt[8] > 0 for f in others for pt in w.client.getClosestPoints(
            w.tool_id, f, 0.0))


def test_a_rest_pose_inside_the_holder_keeps_its_contacts_checked() -> None:
    """Skipping the resting tool's fixture pairs is only for a rest pose that touches
    nothing: sunk 2 cm (its tip into the table), the contacts are reported and always checked."""
    loaded = load_task(SPECS / "screw_driving.yaml")
    rest = loaded.scene.tool_rest
    xyz = list(rest.pose.xyz)
    xyz[2] -= 0.02
    sunk = rest.model_copy(update={"pose": rest.pose.model_copy(update={"xyz": xyz})})
    loaded = dataclasses.replace(loaded, scene=loaded.scene.model_copy(
        update={"tool_rest": sunk}))
    with World(loaded) as w:
        assert w.rest_contacts and all("tool" in (k.a, k.b) for k in w.rest_contacts)
        assert w.in_collision(w.loaded.robot.start_configuration)


def test_a_tool_sunk_into_the_table_is_a_collision_unless_allowed(world: World) -> None:
    T = make_pose([0.5, 0.0, 0.0])  # the handle centre on the table top: half inside
    world.place_tool(T)
    try:
        contacts = world.contacts(world.loaded.robot.start_configuration)
        assert [(k.a, k.b) for k in contacts] == [("table", "tool")]
        assert contacts[0].distance < -0.005
        assert world.contacts(allowed=[("tool", "table")]) == []
    finally:
        world.place_tool(world.T_world_tool_rest)


def test_in_collision_agrees_with_the_contact_list(world: World) -> None:
    """The fast test (id lookups, first hit) and the full contact list give the same answer
    for random configurations, held and not, with and without allowed pairs."""
    rng = np.random.default_rng(5)
    allowed_sets = [(), (("tool", "table"),), (("robot", "table"), ("tool", "robot"))]
    hits = 0
    try:
        for held in (False, True):
            if held:
                world.attach_tool(tool_grasp_offset())
            for _ in range(60):
                q = _random_q(world, rng)
                for allowed in allowed_sets:
                    expected = bool(world.contacts(q, allowed))
                    assert world.in_collision(q, allowed) == expected
                    hits += expected
    finally:
        world.place_tool(world.T_world_tool_rest)
    assert 0 < hits < 360  # both answers occur


def tool_grasp_offset() -> np.ndarray:
    """A grasp 5 cm along the tool's z from the end-effector frame."""
    return make_pose([0.0, 0.0, 0.05])


def test_self_collision_is_found_and_allowed_pairs_are_ignored(world: World) -> None:
    rng = np.random.default_rng(4)
    found = None
    for _ in range(400):
        q = _random_q(world, rng)
        hits = [k for k in world.contacts(q) if k.a.startswith("robot.")
                and k.b.startswith("robot.")]
        if hits:
            found = hits[0]
            break
    assert found is not None, "no self-collision in 400 random configurations"
    allowed = {tuple(sorted(p)) for p in world.loaded.robot.allowed_collisions}
    assert (found.a[6:], found.b[6:]) not in allowed
    assert pair_allowed("robot.panda_hand", "tool", [("robot", "tool")])
    assert not pair_allowed("robot.panda_hand", "table", [("robot.panda_link1", "table")])


@pytest.fixture
def own_world() -> Iterator[World]:
    """A World of this test's own: the finger contact below depends on the client's state,
    which the module's shared World carries from whichever tests ran before on the worker
    (under pytest-xdist a different set each run; one fresh-clone run found no finger
    contact there)."""
    w = World(load_task(SPECS / "hammer_pulling.yaml"))
    yield w
    w.close()


def test_the_held_tool_follows_the_hand_and_only_the_fingers_may_touch_it(
        own_world: World) -> None:
    world = own_world
    rng = np.random.default_rng(5)
    q0 = world.loaded.robot.start_configuration
    world.set_configuration(q0)
    T_ee_tool = make_pose([0.0, 0.0, 0.0], rpy_to_matrix([0.0, np.pi / 2, 0.0]))
    world.attach_tool(T_ee_tool)
    try:
        for _ in range(10):
            q = _random_q(world, rng)
            world.set_configuration(q)
            np.testing.assert_allclose(world.tool_pose(), world.fk(q) @ T_ee_tool, atol=1e-9)
        # the handle between the pads: the finger links are allowed to touch the held tool
        world.set_finger_opening(0.0)
        world.set_configuration(q0)
        world.client.performCollisionDetection()
        raw = world.client.getContactPoints(world.robot_id, world.tool_id)
        fingers = {world.link_index[n] for n in ("panda_leftfinger", "panda_rightfinger")}
        assert any(pt[3] in fingers and pt[8] < 0 for pt in raw)  # they do press into it
        names = {(k.a, k.b) for k in world.contacts()}
        assert not any("finger" in a + b and "tool" in a + b for a, b in names)
    finally:
        world.set_finger_opening(world.loaded.robot.gripper.max_opening_m)
        world.place_tool(world.T_world_tool_rest)
        world.set_configuration(q0)
    assert world.T_ee_tool is None
    np.testing.assert_allclose(world.tool_pose(), world.T_world_tool_rest, atol=1e-7)


def test_gravity_with_a_held_tool_adds_the_tool_weight_at_its_com(world: World) -> None:
    q = np.asarray(world.loaded.robot.start_configuration)
    world.set_configuration(q)
    T_ee_tool = make_pose([0.0, 0.0, 0.02])
    world.attach_tool(T_ee_tool)
    try:
        extra = world.gravity_torques(q) - world.gravity_torques(q, with_tool=False)
    finally:
        world.place_tool(world.T_world_tool_rest)
    tool = world.loaded.tool
    com_ee = (T_ee_tool @ np.array([*tool.mass.com_m, 1.0]))[:3]
    J = world.kinematics.jacobian(q, world.ee_link, point=com_ee)
    np.testing.assert_allclose(extra, J[:3].T @ np.array([0, 0, 9.81 * tool.mass.mass_kg]),
                               atol=1e-12)


def test_two_worlds_in_one_process_are_independent() -> None:
    a = World(load_task(SPECS / "knife_cutting.yaml"))
    b = World(load_task(SPECS / "wrench_turning.yaml"))
    try:
        assert a.client is not b.client
        qa = np.array(a.loaded.robot.start_configuration)
        qb = qa + 0.3
        a.set_configuration(qa)
        b.set_configuration(qb)
        ja = [a.client.getJointState(a.robot_id, j)[0] for j in a.arm_indices]
        jb = [b.client.getJointState(b.robot_id, j)[0] for j in b.arm_indices]
        np.testing.assert_allclose(ja, qa)
        np.testing.assert_allclose(jb, qb)
        assert set(a.fixture_ids) != set(b.fixture_ids)
    finally:
        a.close()
        b.close()


def test_tool_rest_pose_round_trips(world: World) -> None:
    T = world.tool_pose()
    np.testing.assert_allclose(invert(T) @ world.T_world_tool_rest, np.eye(4), atol=1e-7)


@pytest.mark.parametrize("tool", ["hammer", "screwdriver", "wrench", "knife"])
def test_tool_collision_parts_are_faithful_to_the_mesh(tool: str) -> None:
    """The convex parts cover the tool and overreach its surface by less than 1.5 mm."""
    import trimesh

    from tooluse.tools.checks import surface_distance, winding_number
    from tooluse.world.shapes import convex_decomposition, read_obj_parts

    mesh_file = SPECS.parent / "tools_stl" / f"{tool}.stl"
    mesh = trimesh.load_mesh(mesh_file)
    hulls = [trimesh.convex.convex_hull(v) for v in read_obj_parts(convex_decomposition(mesh_file))]
    surface = np.vstack([h.sample(400, seed=1) for h in hulls])
    outside = surface[winding_number(mesh, surface) < 0.5]
    if len(outside):
        assert surface_distance(mesh, outside).max() < 1.5  # mm; the holders leave 2.5 mm
    rng = np.random.default_rng(0)
    box = rng.uniform(mesh.bounds[0], mesh.bounds[1], size=(3000, 3))
    inside = box[winding_number(mesh, box) > 0.5]
    assert len(inside) > 50
    covered = np.zeros(len(inside), dtype=bool)
    for h in hulls:  # inside a convex hull: behind every face plane
        offsets = np.einsum("ij,ij->i", h.face_normals, h.triangles[:, 0])
        covered |= np.all(inside @ h.face_normals.T - offsets <= 1e-6, axis=1)
    assert covered.mean() > 0.99


def test_holding_nests_and_puts_everything_back(world: World) -> None:
    """World.holding is the one way to change what the hand holds: inside, the tool follows
    the hand at the grasp (fingers closed on the handle); nested blocks of the same state
    change nothing; on leaving, the tool is as it was (held at the outer grasp, or at the
    pose it had)."""
    q = np.asarray(world.loaded.robot.start_configuration, dtype=float)
    world.set_configuration(q)
    a = make_pose([0.0, 0.0, 0.01], rpy_to_matrix([0.0, np.pi / 2, 0.0]))
    b = make_pose([0.0, 0.0, -0.02], rpy_to_matrix([np.pi / 2, 0.0, 0.0]))
    open_fingers = list(world.finger_positions)
    with world.holding(a):
        np.testing.assert_allclose(world.tool_pose(), world.fk(q) @ a, atol=1e-9)
        assert world.finger_positions != open_fingers
        with world.holding(a):
            assert world.T_ee_tool is not None and np.array_equal(world.T_ee_tool, a)
        with world.holding(b):
            np.testing.assert_allclose(world.tool_pose(), world.fk(q) @ b, atol=1e-9)
            with world.resting():
                assert world.T_ee_tool is None
                np.testing.assert_allclose(world.tool_pose(), world.T_world_tool_rest,
                                           atol=1e-7)
                assert world.finger_positions == open_fingers
            np.testing.assert_allclose(world.tool_pose(), world.fk(q) @ b, atol=1e-9)
        assert np.array_equal(world.T_ee_tool, a)
        np.testing.assert_allclose(world.tool_pose(), world.fk(q) @ a, atol=1e-9)
    assert world.T_ee_tool is None and world.finger_positions == open_fingers
    np.testing.assert_allclose(world.tool_pose(), world.T_world_tool_rest, atol=1e-7)


def test_outside_the_world_the_tool_is_held_only_through_holding() -> None:
    """No module of tooluse outside the world layer attaches or places the tool itself."""
    root = SPECS.parent / "tooluse"
    offenders = [str(p.relative_to(root)) for p in root.rglob("*.py")
                 if p.parent.name != "world" and p.parent.parent.name != "world"
                 and ("attach_tool(" in p.read_text() or "place_tool(" in p.read_text())]
    assert offenders == []


@pytest.fixture
def pybullet_arm(world: World) -> Iterator[tuple[object, int, list[int], object]]:
    """The task's robot in a PyBullet client of its own, read with the URDF's inertias
    (``URDF_USE_INERTIA_FROM_FILE``): (client, body, the arm's indices among the movable
    joints, ``full(q, fill)``: a value per movable joint, the arm's from ``q``, the fingers'
    positions or ``fill``)."""
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    from tooluse.world.loading import robot_urdf

    c = BulletClient(connection_mode=pybullet.DIRECT)
    rid = c.loadURDF(str(robot_urdf(world.loaded)), useFixedBase=True,
                     flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
    movable = [j for j in range(c.getNumJoints(rid))
               if c.getJointInfo(rid, j)[2] != c.JOINT_FIXED]
    names = [c.getJointInfo(rid, j)[1].decode() for j in movable]
    arm = [names.index(n) for n in world.loaded.robot.arm_joints]
    fingers = dict(zip(world.loaded.robot.gripper.finger_joints, world.finger_positions,
                       strict=True))

    def full(q: np.ndarray, fill: float | None = None) -> list[float]:
        out = [fingers.get(n, 0.0) if fill is None else fill for n in names]
        for k, i in enumerate(arm):
            out[i] = float(q[k])
        return out

    try:
        yield c, rid, arm, full
    finally:
        c.disconnect()


def test_mass_matrix_agrees_with_pybullet_from_the_urdf_inertias(world: World,
                                                                 pybullet_arm) -> None:
    """``M(q)``'s arm block against PyBullet's ``calculateMassMatrix`` of the same URDF read
    with its inertias (``URDF_USE_INERTIA_FROM_FILE``), fingers held at their positions."""
    c, rid, arm, full = pybullet_arm
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = _random_q(world, rng)
        M_pb = np.array(c.calculateMassMatrix(rid, full(q)))[np.ix_(arm, arm)]
        M = world.kinematics.mass_matrix(q)
        np.testing.assert_allclose(M, M_pb, atol=1e-9 * np.abs(M_pb).max())
        assert np.all(np.linalg.eigvalsh(M) > 0)


def test_velocity_torques_agree_with_pybullets_inverse_dynamics(world: World,
                                                                pybullet_arm) -> None:
    """``C(q, qd) qd`` against PyBullet's ``calculateInverseDynamics`` of the same URDF at
    zero acceleration less its value at rest (gravity), fingers still; and zero at rest,
    quadratic in the speed."""
    c, rid, arm, full = pybullet_arm
    rng = np.random.default_rng(8)
    for _ in range(8):
        q, qd = _random_q(world, rng), rng.uniform(-1.0, 1.0, 7)
        zero = full(np.zeros(7), 0.0)
        moving = np.array(c.calculateInverseDynamics(rid, full(q), full(qd, 0.0), zero))[arm]
        still = np.array(c.calculateInverseDynamics(rid, full(q), zero, zero))[arm]
        h = world.kinematics.velocity_torques(q, qd)
        np.testing.assert_allclose(h, moving - still, atol=1e-6 * np.abs(moving).max())
        np.testing.assert_allclose(world.kinematics.velocity_torques(q, 2 * qd), 4 * h,
                                   rtol=1e-6, atol=1e-9)
        assert np.abs(h).max() > 1e-3  # not trivially zero at 1 rad/s
    np.testing.assert_allclose(world.kinematics.velocity_torques(q, np.zeros(7)), 0.0)


def test_mass_matrix_with_the_tool_adds_its_kinetic_energy(world: World) -> None:
    """Holding the tool adds ``m Jv^T Jv + Jw^T I Jw`` at its COM (its inertia in the hand's
    axes)."""
    q = np.asarray(world.loaded.robot.start_configuration)
    T_ee_tool = make_pose([0.0, 0.0, 0.02], rpy_to_matrix([0.3, -0.2, 0.5]))
    with world.holding(T_ee_tool):
        M_tool = world.mass_matrix(q)
        M_arm = world.kinematics.mass_matrix(q)  # the fingers closed on the handle
    tool = world.loaded.tool
    com_ee = (T_ee_tool @ np.array([*tool.mass.com_m, 1.0]))[:3]
    J = world.kinematics.jacobian(q, world.ee_link, point=com_ee)
    R = (world.kinematics.fk(q, world.ee_link) @ T_ee_tool)[:3, :3]
    I_world = R @ np.asarray(tool.mass.inertia_kg_m2) @ R.T
    expected = tool.mass.mass_kg * J[:3].T @ J[:3] + J[3:].T @ I_world @ J[3:]
    np.testing.assert_allclose(M_tool - M_arm, expected, atol=1e-12)
