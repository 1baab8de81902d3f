"""The force problem (issue 20): contact wrench cones worked by hand, the cone program's
critical load scale against closed forms and an independent solver, and the physics the
built-in tasks rely on (a lever, a grasp family that grades)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from tests.conftest import SPECS
from tooluse.constraints.forces import force_plan, grasp_scales, without_reaction
from tooluse.constraints.stability import limit_surface_value
from tooluse.engine.compile import compile_task
from tooluse.geometry.paths import roll_contacts, roll_path
from tooluse.model.action import ActionReference
from tooluse.model.samplers import sample_grasp, sample_tool_start
from tooluse.model.values import Grasp
from tooluse.spec.resolve import load_task
from tooluse.statics.closed import ball_scale, grasp_scale, torque_scale
from tooluse.statics.socp import S_MAX, TORSION_PER_RADIUS, Block, Hand, Torque, solve
from tooluse.world.world import World

N, MU, R, D = 70.0, 0.5, 0.01, 0.02  # the Panda's grip, pads and a 20 mm handle
K = TORSION_PER_RADIUS * R


def _scale(hand: Hand, work: list[float], fixed: list[float] | None = None,
           reactions: np.ndarray | None = None, blocks: tuple[Block, ...] = ()) -> float:
    return float(solve("scale", hand, np.zeros(6) if fixed is None else fixed, work,
                       reactions, blocks).value[0])


# -- cones worked by hand --------------------------------------------------------------------

def test_a_pure_torsion_at_the_cones_edge() -> None:
    """Two patches each hold k mu N about their normal, the split free: 2 k mu N in all."""
    hand = Hand("patches", N, MU, R, D)
    cap = 2 * K * MU * N  # 0.42 N·m
    assert _scale(hand, [0, 0, 0, 0, cap, 0]) == pytest.approx(1.0, rel=1e-6)
    # with a tangential force the ellipse shares: t = mu N / 2 per pad leaves sqrt(3)/2 of it
    s = _scale(hand, [0, 0, 0, 0, cap, 0], fixed=[MU * N, 0, 0, 0, 0, 0])
    assert s == pytest.approx(np.sqrt(1 - 0.25), rel=1e-6)


def test_a_centre_of_pressure_at_the_patch_rim() -> None:
    """Without friction the pads hold an in-plane moment only by their pressure: each pad's
    centre of pressure at its rim, r n, so 2 r N about x; about z the same."""
    hand = Hand("patches", N, 0.0, R, D)
    for axis in (3, 5):
        w = np.zeros(6)
        w[axis] = 2 * R * N  # 1.4 N·m
        assert _scale(hand, list(w)) == pytest.approx(1.0, rel=1e-6)
    # with friction the pads' tangential forces add a couple across the handle: mu N d more
    w = np.zeros(6)
    w[3] = 2 * R * N + MU * N * D
    assert _scale(Hand("patches", N, MU, R, D), list(w)) == pytest.approx(1.0, rel=1e-6)


def test_a_bilateral_reaction_takes_a_whole_force_and_a_contact_only_its_push() -> None:
    hand = Hand("patches", N, MU, R, D)
    along_x = np.eye(6)[:, :1][None]  # the part takes any force along x
    assert _scale(hand, [1e4, 0, 0, 0, 0, 0], reactions=along_x,
                  blocks=(Block("free", 1),)) == pytest.approx(S_MAX)
    # across it (z) the hand alone: 2 mu N
    assert _scale(hand, [0, 0, 2 * MU * N, 0, 0, 0], reactions=along_x,
                  blocks=(Block("free", 1),)) == pytest.approx(1.0, rel=1e-6)
    # a frictionless contact at the origin pushing along +z: it takes a push toward -z ...
    push = np.zeros((1, 6, 3))
    push[0, :3, :] = np.eye(3)[:, [2, 0, 1]]  # normal z, tangents x, y
    blocks = (Block("friction", 3, 0.0),)
    assert _scale(hand, [0, 0, -1e4, 0, 0, 0], reactions=push, blocks=blocks) == \
        pytest.approx(S_MAX)
    # ... never a pull
    assert _scale(hand, [0, 0, 2 * MU * N, 0, 0, 0], reactions=push, blocks=blocks) == \
        pytest.approx(1.0, rel=1e-6)


def test_the_torque_limits_bound_the_scale_and_the_ratio() -> None:
    """One joint carrying the hand's f_x with a 10 N·m limit and 1 m of lever: s* = 10 for a
    1 N work, and the least ratio at scale 1 is 0.1."""
    A = np.zeros((1, 1, 6))
    A[0, 0, 0] = 1.0
    t = Torque(A, np.zeros((1, 1)), np.array([10.0]))
    rigid = Hand("rigid")
    assert float(solve("scale", rigid, np.zeros(6), [-1, 0, 0, 0, 0, 0], torque=t).value[0]) \
        == pytest.approx(10.0, rel=1e-6)
    assert float(solve("ratio", rigid, np.zeros(6), [-1, 0, 0, 0, 0, 0], torque=t).value[0]) \
        == pytest.approx(0.1, rel=1e-6)
    tau = torque_scale(np.zeros((1, 1)), np.array([[1.0]]), np.array([10.0]))
    assert tau[0] == pytest.approx(10.0)


# -- the cone program against closed forms and an independent solver --------------------------

def test_the_cone_program_of_eq_4_1_is_its_closed_form() -> None:
    rng = np.random.default_rng(0)
    for model in ("one_pad", "two_pads"):
        for _ in range(20):
            fixed, work = rng.normal(size=6) * 2, rng.normal(size=6) * 5
            closed = grasp_scale(model, fixed, work, N, MU, R, D)[0]
            cone = _scale(Hand(model, N, MU, R, D), list(work), list(fixed))
            assert cone == pytest.approx(closed, rel=1e-6, abs=1e-7)


def test_eq_4_1s_closed_form_reaches_the_limit_surface_at_its_scale() -> None:
    """The thesis's models reproduce today's C0: their value at s* is 1 (eq. 4.1 and the
    soft-finger surface, whose first crossing is bisected)."""
    rng = np.random.default_rng(1)
    for model in ("one_pad", "two_pads", "soft_fingers"):
        for _ in range(10):
            fixed, work = rng.normal(size=6) * 0.5, rng.normal(size=6) * 3
            s = grasp_scale(model, fixed, work, N, MU, R, D)[0]
            if 0 < s < S_MAX:
                v = limit_surface_value(fixed + s * work, N, MU, R, model, D)
                assert v == pytest.approx(1.0, abs=1e-6), model


def _patches_feasible(w_hand: np.ndarray) -> float:
    """The least over the free split of the worst cone violation of the two patches holding
    ``w_hand`` (contact axes) by SLSQP: <= 0 when they can. Variables: pad 1's t_x, t_z,
    m_x, m_y, m_z (pad 2 takes the rest; the normal forces N -+ f_y / 2)."""
    h = D / 2
    n1, n2 = N - w_hand[1] / 2, N + w_hand[1] / 2

    def pads(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tx, tz, mx, my, mz = x
        tx2, tz2, my2 = w_hand[0] - tx, w_hand[2] - tz, w_hand[4] - my
        mx2 = w_hand[3] - mx - h * tz + h * tz2
        mz2 = w_hand[5] - mz + h * tx - h * tx2
        return np.array([tx, tz, mx, my, mz]), np.array([tx2, tz2, mx2, my2, mz2])

    def worst(z: np.ndarray) -> np.ndarray:
        a, b = pads(z[:5])
        out = []
        for (tx, tz, mx, my, mz), n in ((a, n1), (b, n2)):
            out += [np.sqrt(tx**2 + tz**2 + (my / K) ** 2 + 1e-12) / (MU * n) - 1,
                    np.sqrt(mx**2 + mz**2 + 1e-12) / (R * n) - 1]
        return z[5] - np.array(out)  # >= 0

    if min(n1, n2) <= 0:
        return 1.0
    best = np.inf
    for x0 in (np.zeros(5), np.r_[w_hand[0] / 2, w_hand[2] / 2, w_hand[3] / 2,
                                  w_hand[4] / 2, w_hand[5] / 2]):
        r = minimize(lambda z: z[5], np.r_[x0, 10.0], constraints=[{"type": "ineq",
                     "fun": worst}], method="SLSQP", options={"maxiter": 500, "ftol": 1e-12})
        best = min(best, float(r.x[5]) if r.success else np.inf)
    return best


def test_the_cone_programs_scale_against_a_scan_by_another_solver() -> None:
    """Random loads on the two patches (every component): the scale where SLSQP's least
    worst violation crosses 0, bisected on s, is the cone program's s* (to 1e-3)."""
    rng = np.random.default_rng(2)
    hand = Hand("patches", N, MU, R, D)
    for _ in range(6):
        fixed = rng.normal(size=6) * np.array([2, 2, 2, 0.05, 0.02, 0.05])
        work = rng.normal(size=6) * np.array([10, 10, 10, 0.3, 0.1, 0.3])
        s_cone = _scale(hand, list(work), list(fixed))
        assert 0 < s_cone < S_MAX
        lo, hi = 0.0, 2 * s_cone
        for _ in range(24):
            mid = (lo + hi) / 2
            if _patches_feasible(-(fixed + mid * work)) <= 0:
                lo = mid
            else:
                hi = mid
        assert lo == pytest.approx(s_cone, rel=1e-3)


def test_ball_scale_edge_cases() -> None:
    assert ball_scale(np.array([[2.0, 0.0]]), np.array([[1.0, 0.0]]))[0] == 0.0  # slips at 0
    assert ball_scale(np.array([[0.0, 0.0]]), np.array([[0.0, 0.0]]))[0] == S_MAX  # no load
    assert ball_scale(np.array([[0.0, 0.0]]), np.array([[0.5, 0.0]]))[0] == pytest.approx(2.0)


# -- the physics of the built-in tasks --------------------------------------------------------

def test_a_roll_paths_contact_stays_on_the_plane_and_moves_by_the_arc() -> None:
    axis, center, contact = [0, 1, 0], [0, 0, 0.05], [0, 0, 0]
    pts = roll_contacts(axis, center, contact, -0.8, 8)
    assert np.allclose(pts[:, 2], 0.0) and np.allclose(pts[:, 1], 0.0)
    assert pts[-1, 0] == pytest.approx(-0.05 * 0.8)
    # the material point at the contact does not slide: the centre's image is above it
    poses = roll_path(axis, center, contact, -0.8, 8)
    centres = poses[:, :3, :3] @ np.array(center) + poses[:, :3, 3]
    assert np.allclose(centres[:, :2] + [0, 0], pts[:, :2]) and np.allclose(
        centres[:, 2] - pts[:, 2], 0.05)


def test_reaction_columns_of_many_contact_sets_are_each_sets_unit_wrenches() -> None:
    """A bilateral force along z and a friction contact at p with normal n: the columns are
    e_z, then [d; p x d] for d = n and its two tangents, for every set of a batch alike."""
    from tooluse.spec.reaction import ReactionSpec, reaction_columns

    spec = ReactionSpec.model_validate({
        "bilateral": {"forces": ["z"], "moments": []},
        "contacts": [{"name": "c", "fixture": "f", "point": "rolling",
                      "normal": [0.0, 0.0, 1.0], "friction_coefficient": 0.3}],
        "source": "a test"})
    pts = np.array([[[0.1, 0.0, 0.0]], [[0.0, 0.2, -0.1]]])  # two sets of one contact
    C, blocks = reaction_columns(spec, pts)
    assert C.shape == (2, 6, 4) and blocks == [("free", 1, 0.0), ("friction", 3, 0.3)]
    for k, p in enumerate(pts[:, 0]):
        assert np.array_equal(C[k, :, 0], [0, 0, 1, 0, 0, 0])
        d = C[k, :3, 1:]
        assert np.allclose(d[:, 0], [0, 0, 1]) and np.allclose(d.T @ d, np.eye(3))
        for j in range(3):
            assert np.allclose(C[k, 3:, 1 + j], np.cross(p, d[:, j]), atol=1e-15)
        one, _ = reaction_columns(spec, pts[k])
        assert np.array_equal(one, C[k])


@pytest.fixture(scope="module")
def hammer():
    loaded = load_task(SPECS / "hammer_pulling.yaml")
    with World(loaded) as world:
        yield loaded, world, compile_task(loaded, world, "hard")


def _along(loaded, family: str, offset: float) -> Grasp:
    """The grasp of ``family`` at ``offset`` (m) along the handle, no turn."""
    g = next(f for f in loaded.task.grasp_set if f.name == family)
    tsr = g.chain[0].to_geometry()
    d = 0.5 * (tsr.lower + tsr.upper)
    d[2] = offset
    T_handle_ee = tsr.pose(d)
    T_tool_ee = loaded.tool.handle.pose.matrix() @ T_handle_ee
    return Grasp(family, np.linalg.inv(T_tool_ee))


def test_the_hammer_is_a_lever_the_hand_force_falls_as_one_over_its_arm(hammer) -> None:
    """The block takes the nail's pull at the fulcrum; the hand supplies the moment about the
    fulcrum with a force at its lever arm. Grasps along the handle, away from the head: the
    force plan's hand wrench is a pure force (the pads push along their normal, the cheapest
    way to load them), and its size times its arm (the distance of its line from the
    fulcrum) is the nail's moment about the fulcrum at every grasp: the force falls as
    1 / arm (within 5 %), and C0's s* rises with the arm."""
    loaded, world, compiled = hammer
    problem = compiled.problem
    T = sample_tool_start(loaded, np.random.default_rng(0))
    i = 6  # a waypoint where the nail's pull has a lever about the fulcrum
    forces, arms, scales = [], [], []
    for offset in (0.01, 0.03, 0.05):  # m along the handle, away from the head
        g = _along(loaded, "xfaces_from_py_a", offset)
        action = ActionReference(loaded, g.T_ee_tool, T, "hard")
        q = problem.ik.solve(action.reference[i], np.random.default_rng(0)).solutions
        assert len(q), offset
        Q = np.repeat(np.asarray(q[:1]), len(action), axis=0)
        row = force_plan(problem, g, action, Q)["waypoints"][i]
        T_ee = world.fk(Q[i])
        f = T_ee[:3, :3] @ np.asarray(row["hand_wrench"][:3])
        assert np.linalg.norm(row["hand_wrench"][3:]) < 1e-3  # no couple: a pure force
        fulcrum = (action.T_world_start @ np.r_[loaded.task.tool_path.contacts()[i], 1.0])[:3]
        r = T_ee[:3, 3] - fulcrum
        forces.append(float(np.linalg.norm(f)))
        arms.append(float(np.linalg.norm(np.cross(r, f / np.linalg.norm(f)))))
        scales.append(float(grasp_scales(loaded, action, action.reference)[i]))
    moments = np.array(forces) * np.array(arms)
    assert np.ptp(moments) / moments.mean() < 0.05, (forces, arms)
    assert forces[0] > forces[1] > forces[2] and arms[0] < arms[1] < arms[2]
    assert scales[0] < scales[1] < scales[2]


def test_c0s_scale_grades_the_grasps_of_one_family() -> None:
    """With the part reacting, where the hand holds matters: within one family of the
    wrench and the hammer C0's s* spreads over more than 20 %; with the thesis's loads the
    wrench's couple is the same wherever the hand holds (one value per family)."""
    for task in ("wrench_turning", "hammer_pulling"):
        loaded = load_task(SPECS / f"{task}.yaml")
        thesis = without_reaction(loaded)
        rng = np.random.default_rng(4)
        T = sample_tool_start(loaded, rng)
        s, t = [], []
        for offset in np.linspace(-0.05, 0.05, 6):
            g = _along(loaded, "xfaces_from_py_a", float(offset))
            for ld, out in ((loaded, s), (thesis, t)):
                a = ActionReference(ld, g.T_ee_tool, T, "hard")
                out.append(float(np.min(grasp_scales(ld, a, a.reference))))
        assert (max(s) - min(s)) / np.mean(s) > 0.2, (task, s)
        if task == "wrench_turning":
            assert (max(t) - min(t)) / np.mean(t) < 0.01, t


def test_sampled_grasps_draw_the_scales_the_experiment_stores() -> None:
    """grasp_scales under each model: patches hold what the soft fingers hold (they bound
    the same pads without fixing the split), with the thesis's loads."""
    loaded = without_reaction(load_task(SPECS / "knife_cutting.yaml"))
    rng = np.random.default_rng(5)
    for _ in range(5):
        g = sample_grasp(loaded, rng)
        a = ActionReference(loaded, g.T_ee_tool, sample_tool_start(loaded, rng), "hard")
        soft = grasp_scales(loaded, a, a.reference, "soft_fingers")
        patches = grasp_scales(loaded, a, a.reference, "patches")
        assert np.all(patches >= soft - 1e-6)


def test_a_batch_over_several_programs_gives_each_cases_own_optimum() -> None:
    """More cases than one program takes (``CHUNK``), one of them infeasible (the weight alone
    is beyond the pads): each case's s* is the one it has when solved alone."""
    from tooluse.statics.socp import CHUNK

    rng = np.random.default_rng(3)
    K = 2 * CHUNK + 5
    fixed = rng.normal(size=(K, 6)) * [2.0, 2.0, 2.0, 0.05, 0.05, 0.05]
    work = rng.normal(size=(K, 6)) * [5.0, 5.0, 5.0, 0.2, 0.2, 0.2]
    fixed[CHUNK + 1] = [500.0, 0, 0, 0, 0, 0]  # 500 N along the pads: s* = 0
    hand = Hand("patches", N, MU, R, D)
    batch = solve("scale", hand, fixed, work).value
    alone = np.array([_scale(hand, list(w), list(f)) for f, w in zip(fixed, work, strict=True)])
    assert batch[CHUNK + 1] == 0.0 and alone[CHUNK + 1] == 0.0
    others = np.delete(alone, CHUNK + 1)
    assert np.all((others > 0.01) & (others < S_MAX)), others  # interior optima
    np.testing.assert_allclose(batch, alone, rtol=1e-5, atol=1e-6)
