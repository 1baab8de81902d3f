"""Executing plans in PyBullet's dynamics: torques against the statics worked by hand, a plan
that executes cleanly at its load and faults under a deeper cut (thesis §6.4), the command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tooluse.cli import app
from tooluse.engine.plan_read import read_plan
from tooluse.engine.solve import solve_task
from tooluse.geometry.se3 import invert
from tooluse.sim.execute import simulate_plan, simulated_hold
from tooluse.spec.resolve import load_task
from tooluse.world.world import World

ROOT = Path(__file__).resolve().parents[1]
KNIFE = ROOT / "specs" / "knife_cutting.yaml"
runner = CliRunner()


DEEPER_CUT = 10.0
"""Thesis §6.4's domain change: the knife planned for balsa at a tenth of its crushing
strength (the ``hard`` level's source) meets balsa at its full 7 MPa, ten times the wrench."""


@pytest.fixture(scope="module")
def knife_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """knife_cutting planned for ``hard`` with the grasp held rigidly (C0 and stable taken
    out: no grasp of the Panda's pads holds the hard cut by friction, so the torque
    experiment, like the thesis's, assumes a grasp that does not slip)."""
    outcome = solve_task(KNIFE, seed=0, level="hard", without=("C0", "stable"))
    assert outcome.plan.status == "solved"
    path = tmp_path_factory.mktemp("plan") / "plan.json"
    path.write_text(json.dumps(outcome.record))
    return path


def _fd_jacobian(world: World, q: np.ndarray, T_ee_point: np.ndarray) -> np.ndarray:
    """(6, n) world-frame Jacobian of a point fixed in the hand, by central differences of FK
    (the point's velocity rows, then the hand's angular velocity rows)."""
    h = 1e-6
    J = np.zeros((6, len(q)))
    for i in range(len(q)):
        dq = np.zeros(len(q))
        dq[i] = h
        Tp, Tm = world.fk(q + dq), world.fk(q - dq)
        J[:3, i] = ((Tp @ T_ee_point)[:3, 3] - (Tm @ T_ee_point)[:3, 3]) / (2 * h)
        dR = Tp[:3, :3] @ Tm[:3, :3].T  # ~ I + [w]x (2h)
        J[3:, i] = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0],
                             dR[1, 0] - dR[0, 1]]) / (4 * h)
    return J


def test_a_simulated_hold_matches_the_statics_worked_by_hand(knife_plan: Path) -> None:
    """Holding a configuration still, the motors' torques in PyBullet's dynamics are gravity's
    (the numpy model's, from the URDF inertials) minus J^T w for the wrench on the tool, with
    J from finite differences of FK: within 0.5 % of each joint's limit."""
    plan = json.loads(knife_plan.read_text())
    loaded = load_task(KNIFE)
    T_ee_tool = invert(np.array(plan["values"]["G"]["T_tool_ee"]))
    q = np.array(plan["values"]["xi_a"]["joint_path"][4])
    point_tool = np.array([0.01, -0.005, 0.08])
    w = np.array([6.0, -4.0, 15.0, 0.3, -0.5, 0.2])  # N, N·m, world axes
    loaded_tau = simulated_hold(loaded, q, T_ee_tool, point_tool, w)
    free_tau = simulated_hold(loaded, q, T_ee_tool, point_tool, np.zeros(6))
    with World(loaded) as world:
        world.set_configuration(q)
        world.attach_tool(T_ee_tool)
        limits = np.asarray(world.torque_limits, dtype=float)
        gravity = world.gravity_torques(q)
        T_ee_point = T_ee_tool @ np.array([[1, 0, 0, point_tool[0]], [0, 1, 0, point_tool[1]],
                                           [0, 0, 1, point_tool[2]], [0, 0, 0, 1.0]])
        J = _fd_jacobian(world, q, T_ee_point)
    assert np.max(np.abs(free_tau - gravity) / limits) < 0.005
    assert np.max(np.abs((loaded_tau - free_tau) - (-J.T @ w)) / limits) < 0.005
    assert np.max(np.abs(loaded_tau - free_tau) / limits) > 0.02  # the wrench mattered


def test_a_plan_executes_at_its_load_and_faults_under_a_deeper_cut(knife_plan: Path) -> None:
    """Thesis §6.4 (Fig. 6.5): knife_cutting planned for `hard` completes at that load; the
    same plan in a harder material (``DEEPER_CUT`` x the cutting wrench) saturates a joint
    during the cut."""
    plan = read_plan(knife_plan)
    ok = simulate_plan(plan, wrench_scale=1.0)
    assert ok.completed and not ok.torque_fault and ok.ok
    assert max(ok.max_torque_ratio) < FAULT_LIMIT
    assert ok.max_tracking_error_rad < 0.01
    assert ok.max_slip_mm < 0.5  # the fixed grasp's compliance
    assert len(ok.trace["t"]) == len(ok.trace["tau"]) > 100
    assert plan.constraints_removed == ["C0", "stable"] and plan.wrench_level == "hard"
    deep = simulate_plan(plan, wrench_scale=DEEPER_CUT)
    assert deep.torque_fault and not deep.completed
    assert deep.fault_path == "xi_a"
    assert deep.fault_time is not None and abs(deep.fault_time - deep.trace["t"][-1]) < 1e-5
    assert deep.max_torque_ratio[deep.fault_joint] >= 0.999  # type: ignore[index]


FAULT_LIMIT = 0.999


def test_the_tracking_error_is_measured_at_the_instant_of_its_reference(knife_plan: Path) -> None:
    """The arm is compared with where the timing law puts it at the same instant (PyBullet's
    motor takes the target for now and the velocity for the step): the error is no longer one
    control step at the speed cap (speed x DT: 2.08 mrad at 0.5 rad/s, 1.04 at 0.25), the lag
    it used to measure. The command shows progress on stderr when it is not a terminal."""
    from tooluse.sim.execute import DT, PROGRESS_STEPS, simulation_steps

    plan = read_plan(knife_plan)
    done: list[int] = []
    fast = simulate_plan(plan, speed_rad_s=0.5, progress=lambda path, k: done.append(k))
    assert fast.ok
    assert fast.max_tracking_error_rad < 0.2 * 0.5 * DT
    tr = fast.trace
    assert max(float(np.max(np.abs(np.subtract(q, r)))) for q, r in
               zip(tr["q"], tr["q_ref"], strict=True)) <= fast.max_tracking_error_rad
    total = simulation_steps(plan, 0.5)
    assert 0 <= total - sum(done) < PROGRESS_STEPS and set(done) == {PROGRESS_STEPS}
    res = runner.invoke(app, ["simulate", str(knife_plan), "--speed", "0.25", "--json"])
    assert res.exit_code == 0, res.output
    slow = json.loads(res.stdout)["max_tracking_error_rad"]
    assert slow < 0.2 * 0.25 * DT and slow != pytest.approx(0.25 * DT, rel=0.1)
    steps = simulation_steps(plan, 0.25)
    assert f"simulate: {steps - steps % PROGRESS_STEPS}/{steps} after" in res.stderr


def test_simulate_command_exit_codes_json_and_figure(knife_plan: Path, tmp_path: Path) -> None:
    fig = tmp_path / "fig.png"
    res = runner.invoke(app, ["simulate", str(knife_plan), "--wrench-scale", "1",
                              "--wrench-scale", str(DEEPER_CUT), "--figure", str(fig), "--json"])
    assert res.exit_code == 1, res.output  # the deeper cut faults
    summary = json.loads(res.stdout)
    assert [r["torque_fault"] for r in summary["runs"]] == [False, True]
    for key in ("torque_fault", "fault_time", "max_torque_ratio", "slip", "max_slip_mm"):
        assert key in summary["runs"][0]
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "tooluse.plan/1"}')
    res = runner.invoke(app, ["simulate", str(bad)])
    assert res.exit_code == 2 and "not a tooluse.plan/2 file" in res.output
    res = runner.invoke(app, ["simulate", str(knife_plan), "--contact", "glue"])
    assert res.exit_code == 2 and "--contact glue: expected fixed" in res.output
    res = runner.invoke(app, ["simulate", str(knife_plan), "--speed", "7"])
    assert res.exit_code == 2 and "--speed 7.0: expected a number in (0, 5] rad/s" in res.output


@pytest.mark.xdist_group("knife_quick")  # one worker computes the session's quick run
def test_validate_trials_show_the_torque_model_and_the_ablations(knife_quick,
                                                                  tmp_path: Path) -> None:
    """The `validate` experiment on knife_cutting. At 4 x hard: the plan made with the torque
    checks executes without a fault and its predicted torques match the held ones within
    0.1 % of the limits; the plan made without them faults during the cut (Fig. 4.2). At hard
    with the pads holding the knife by friction: the patch model finds a grasp that holds
    the cut (a plan), PyBullet's friction contact lets it creep past 2 mm (the patch model's
    false stable at this boundary, which the slip experiment counts); the plan made without
    the grasp checks slips far more."""
    store, _ = knife_quick  # the quick run of every experiment on the knife
    from tooluse.bench.store import Store

    recs = {r.variant: r for r in Store(store).records() if r.experiment == "validate"}
    on, off = recs["torque_on"], recs["torque_off"]
    assert on.status == off.status == "ok"
    assert on.result.torque_fault is False
    assert max(on.result.torque_error.max_error_over_limit) < 0.001
    assert off.result.torque_fault is True and off.result.fault_path == "xi_a"
    g_on, g_off = recs["grasp_on"], recs["grasp_off"]
    assert g_on.status == g_off.status == "ok"
    assert g_on.result.contact == g_off.result.contact == "friction"
    assert g_off.result.slip is True and g_off.result.max_slip_deg > 10 * g_on.result.max_slip_deg
    report = runner.invoke(app, ["report", str(store), "--out", str(tmp_path / "rep")])
    assert report.exit_code == 0, report.output
    text = (tmp_path / "rep" / "validate.md").read_text()
    assert "| knife_cutting | torque_off | 4 × hard | fixed |" in text
    assert "joint 6 on xi_a: 1" in text
    assert "| knife_cutting | grasp_on | 1 × hard | friction | 1/1 (100 %) |" in text
    assert "| knife_cutting | grasp_off | 1 × hard | friction | 1/1 (100 %) |" in text
    held = on.result.torque_error
    assert len(held.predicted_over_limit) == len(held.held_over_limit) == held.waypoints > 5
    # the same plans again: MuJoCo, and (fixed grasp) both simulators with Gaz et al.'s
    # inertias; the plan with the torque checks (and their dynamic margin) faults in none,
    # the one without faults in MuJoCo too, and the simulators' peak torques agree
    runs = {f"{e.engine}/{e.dynamics}": e for e in on.result.executions}
    assert set(runs) == {"mujoco/urdf", "pybullet/panda_gaz2019", "mujoco/panda_gaz2019"}
    assert not any(e.torque_fault for e in runs.values())
    assert all(e.completed for e in runs.values())
    mj = np.asarray(runs["mujoco/urdf"].max_torque_ratio)
    assert np.abs(mj - np.asarray(on.result.max_torque_ratio)).max() < 0.05
    off_runs = {f"{e.engine}/{e.dynamics}": e for e in off.result.executions}
    assert off_runs["mujoco/urdf"].torque_fault
    assert [e.engine for e in g_on.result.executions] == ["mujoco"]  # friction: URDF only
    agreement = (tmp_path / "rep" / "validate_engines.md").read_text()
    assert "| knife_cutting | torque_on | fixed | 1 |" in agreement
    assert (tmp_path / "rep" / "fig_torque_model.png").read_bytes()[:4] == b"\x89PNG"


def test_render_draws_the_plan(knife_plan: Path, tmp_path: Path) -> None:
    """`tooluse render`: key frames and the torque picture are PNGs that are not all
    background, the GIF has the frames asked for (distinct ones: the arm moves)."""
    from PIL import Image

    res = runner.invoke(app, ["render", str(knife_plan), "--out", str(tmp_path), "--frames",
                              "12", "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    for name in ("keyframes", "torque", "grasp_set", "limit_surface"):
        img = np.asarray(Image.open(summary["files"][name]).convert("RGB"))
        background = np.median(img.reshape(-1, 3), axis=0)
        differs = np.any(np.abs(img.astype(int) - background) > 30, axis=2)
        # the robot and the scene are drawn (the limit surface: a sphere, axes and points)
        assert differs.mean() > (0.03 if name == "limit_surface" else 0.05), name
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    gif = Image.open(summary["files"]["gif"])
    assert gif.n_frames == summary["frames"] == 12
    first = np.asarray(gif.convert("RGB"))
    gif.seek(gif.n_frames // 2)
    middle = np.asarray(gif.convert("RGB"))
    assert np.mean(np.any(first != middle, axis=2)) > 0.01
    assert len(summary["worst_ratio"]) == 7
    values = summary["grasp_model_values"]
    assert set(values) == {"one_pad", "two_pads", "soft_fingers"}
    # planned without C0 for a load no grasp of the pads holds: the Panda's model says so
    assert values["soft_fingers"] > 1.0 and all(math.isfinite(v) for v in values.values())


def test_a_friction_grasp_holds_inside_the_limit_surface_and_slips_far_outside(
        knife_plan: Path) -> None:
    """`contact="friction"`: the pads hold the knife by friction alone (70 N each, mu 0.5).
    With only its weight, or a torsion about the pad normal at half eq. 4.1's bound
    (k mu N' = 0.6 r mu 2N = 0.42 N·m), it stays within 0.1 mm and 0.5 degrees; at ten times
    the bound it turns out of the grasp."""
    from tooluse.sim.execute import friction_hold_slip
    from tooluse.sim.result import SLIP_DEG, SLIP_MM

    plan = json.loads(knife_plan.read_text())
    loaded = load_task(KNIFE)
    T_ee_tool = invert(np.array(plan["values"]["G"]["T_tool_ee"]))
    q = np.array(plan["values"]["xi_a"]["joint_path"][0])
    with World(loaded) as world:
        pad_normal = world.fk(q)[:3, 1]  # the end effector's y: the closing direction
    g = loaded.robot.gripper
    bound = 0.6 * g.pad_radius_m * loaded.friction_coefficient() * 2 * g.grip_force_n
    assert abs(bound - 0.42) < 1e-9
    com = np.array(loaded.tool.mass.com_m)
    for m in (0.0, 0.5 * bound):
        mm, deg = friction_hold_slip(loaded, q, T_ee_tool, com, np.r_[0, 0, 0, m * pad_normal])
        assert mm < 0.1 and deg < 0.5, (m, mm, deg)
    mm, deg = friction_hold_slip(loaded, q, T_ee_tool, com,
                                 np.r_[0, 0, 0, 10 * bound * pad_normal])
    assert mm > SLIP_MM or deg > SLIP_DEG


def test_render_gui_needs_a_display_and_says_so(knife_plan: Path, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    res = runner.invoke(app, ["render", str(knife_plan), "--gui", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "no display" in res.output
    assert not list(tmp_path.iterdir())  # nothing drawn before the refusal


def test_render_gui_plays_every_frame_of_the_plan_in_pybullets_gui(knife_plan: Path) -> None:
    """Under a virtual X server (Xvfb, as `.ci/run` installs it), PyBullet's GUI opens and the
    plan's configurations are shown once each (one loop)."""
    import shutil
    import subprocess
    import sys

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed (Debian xvfb; .ci/run installs it)")
    code = ("import sys; from pathlib import Path; from tooluse.engine.plan_read import read_plan; "
            "from tooluse.sim.render import _frames, play_in_gui; "
            "p = read_plan(Path(sys.argv[1])); "
            "print('frames', play_in_gui(p, seconds_per_frame=0.0, loops=1), len(_frames(p)[0]))")
    proc = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 800x600x24", sys.executable, "-c",
                           code, str(knife_plan)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("frames"))
    _, shown, expected = line.split()
    assert int(shown) == int(expected) > 50
