"""Drawing a plan with PyBullet's TinyRenderer (headless): key frames, an animation, and the
robot coloured by its joints' torque ratios at the action's worst waypoint (thesis Fig. 4.2).

The plan's World is loaded from its task; every configuration of the plan is put with
kinematic resets, the tool where plan.json says it is at that configuration (``tool_xyz_qxyzw``)
and the pads at each segment's gripper opening. Fixtures whose collision shape is a mesh get
a visual copy (TinyRenderer draws visual shapes only). The camera looks at the middle of the
robot's base, the tool's rest pose and the action's start from a fixed yaw and pitch.
"""

from __future__ import annotations

import io
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.atomic import save_figure, write_atomic
from tooluse.engine.plan_file import PathValue, PlanFile, plan_task, planned_action
from tooluse.sim.diagrams import (
    force_plan_figure,
    grasp_model_values,
    grasp_set_figure,
    limit_surface_figure,
)
from tooluse.spec.findings import OptionError
from tooluse.spec.resolve import LoadedTask
from tooluse.spec.scene import MeshShape
from tooluse.world.world import World

__all__ = ["Frame", "RenderResult", "render_plan"]

Array = NDArray[np.float64]

FIXTURE_RGBA = (0.80, 0.66, 0.45, 1.0)
TOOL_RGBA = (0.20, 0.40, 0.85, 1.0)
KEY_FRAMES = ("start", "at the grasp", "tool lifted", "action starts", "action ends",
              "tool placed")


@dataclass(frozen=True)
class Frame:
    """One configuration of the execution: arm joints, tool pose, pad opening, label."""

    q: Array
    tool_xyz_qxyzw: Array
    opening_m: float
    path: str
    label: str


@dataclass
class RenderResult:
    files: dict[str, str]
    frames: int
    worst_waypoint: int
    worst_ratio: list[float]
    grasp_model_values: dict[str, float]  # worst limit-surface value per model (< 1 holds)

    def summary(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _frames(plan: PlanFile) -> tuple[list[Frame], dict[str, int]]:
    """Every configuration in execution order, and the index of each key frame."""
    out: list[Frame] = []
    keys: dict[str, int] = {}
    for step in plan.execution:
        if step.step != "path" or step.variable is None:
            continue
        v = plan.values[step.variable]
        assert isinstance(v, PathValue)
        Q = np.asarray(v.joint_path, dtype=float)
        poses = np.asarray(v.tool_xyz_qxyzw, dtype=float)
        first = len(out)
        for i in range(len(Q)):  # segments share their end configurations: the later one
            seg = [s for s in v.segments if s.start <= i][-1]
            out.append(Frame(Q[i], poses[i], seg.gripper.opening_m, step.variable, seg.label))
        if v.kind == "action":
            keys.setdefault("action starts", first)
            keys["action ends"] = len(out) - 1
        elif v.kind == "transit" and "at the grasp" not in keys:
            keys["start"] = first
            keys["at the grasp"] = len(out) - 1
        elif v.kind == "transfer" and "tool lifted" not in keys:
            lift = v.segments[0]
            keys["tool lifted"] = first + (lift.end - lift.start)
        if v.kind == "transfer":
            keys["tool placed"] = len(out) - 1
    return out, keys


class _Scene:
    def __init__(self, plan: PlanFile, size: tuple[int, int], gui: bool = False,
                 loaded: LoadedTask | None = None) -> None:
        self.plan = plan
        self.loaded = loaded or plan_task(plan)
        self.world = World(self.loaded, gui=gui)
        self.size = size
        w, c = self.world, self.world.client
        for f in self.loaded.scene.fixtures:
            body = w.fixture_ids[f.name]
            if isinstance(f.shape, MeshShape):
                vis = c.createVisualShape(c.GEOM_MESH,
                                          fileName=str(self.loaded.fixture_mesh_files[f.name]),
                                          meshScale=[f.shape.scale] * 3, rgbaColor=FIXTURE_RGBA)
                pos, orn = c.getBasePositionAndOrientation(body)
                c.createMultiBody(0.0, -1, vis, basePosition=pos, baseOrientation=orn)
            else:
                c.changeVisualShape(body, -1, rgbaColor=(0.75, 0.75, 0.75, 1.0))
        tool = self.loaded.tool
        self.tool_vis = c.createMultiBody(0.0, -1, c.createVisualShape(
            c.GEOM_MESH, fileName=str(self.loaded.tool_mesh_file),
            meshScale=[tool.mesh_scale] * 3, rgbaColor=TOOL_RGBA))
        c.resetBasePositionAndOrientation(w.tool_id, [0, 0, -10], [0, 0, 0, 1])  # hidden
        base = self.loaded.robot.base_pose.matrix()[:3, 3]
        rest = w.T_world_tool_rest[:3, 3]
        action = next((np.asarray(v.tool_xyz_qxyzw, dtype=float)[0, :3]
                       for v in plan.values.values() if v.kind == "action"), rest)
        pts = np.stack([base, rest, action])
        target = pts.mean(axis=0) + np.array([0.0, 0.0, 0.15])
        dist = 1.0 + 1.2 * float(np.max(np.linalg.norm(pts - target, axis=1)))
        self.view = c.computeViewMatrixFromYawPitchRoll(target.tolist(), dist, 35.0, -25.0,
                                                        0.0, 2)
        self.proj = c.computeProjectionMatrixFOV(45.0, size[0] / size[1], 0.05, 10.0)

    def put(self, f: Frame) -> None:
        w, c = self.world, self.world.client
        w.set_finger_opening(f.opening_m)
        w.set_configuration(f.q)
        c.resetBasePositionAndOrientation(w.tool_id, [0, 0, -10], [0, 0, 0, 1])  # hidden
        c.resetBasePositionAndOrientation(self.tool_vis, f.tool_xyz_qxyzw[:3].tolist(),
                                          f.tool_xyz_qxyzw[3:].tolist())

    def image(self, size: tuple[int, int] | None = None) -> NDArray[np.uint8]:
        c = self.world.client
        W, H = size or self.size
        _, _, rgb, _, _ = c.getCameraImage(W, H, self.view, self.proj,
                                           renderer=c.ER_TINY_RENDERER,
                                           lightDirection=[1.0, -1.0, 2.0], shadow=1)
        return np.reshape(np.asarray(rgb, dtype=np.uint8), (H, W, 4))[:, :, :3].copy()

    def close(self) -> None:
        self.world.close()


def _torque_ratios(scene: _Scene) -> tuple[int, Array, Array]:
    """The action's worst waypoint (index, configuration) and its joints' |tau| / tau_lim."""
    plan, w, loaded = scene.plan, scene.world, scene.loaded
    pa = planned_action(plan, loaded)
    action, Q = pa.action, pa.joint_path
    limits = np.asarray(w.torque_limits, dtype=float)
    fp = plan.force_plan
    if fp is not None and all(x.joint_torques is not None for x in fp.waypoints):
        ratio = np.abs([x.joint_torques for x in fp.waypoints]) / limits  # the plan's loads
    else:
        with w.holding(pa.T_ee_tool):
            tau = w.static_torques(Q, action.actions[:, :3, 3], action.wrenches,
                                   arm_gravity=loaded.task.planner.include_arm_gravity)
        ratio = np.abs(tau) / limits
    k = int(np.argmax(ratio.max(axis=1)))
    return k, Q[k], ratio[k]


def _grid(images: list[NDArray[np.uint8]], titles: list[str], path: Path, title: str) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cols = 3
    rows = (len(images) + cols - 1) // cols
    h, w = images[0].shape[:2]
    fig = Figure(figsize=(cols * w / 100, rows * h / 100 + 0.5), dpi=100)
    FigureCanvasAgg(fig)
    for i, (img, t) in enumerate(zip(images, titles, strict=True)):
        ax = fig.add_subplot(rows, cols, i + 1)
        ax.imshow(img)
        ax.set_title(t, fontsize=9)
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.01, right=0.99, top=0.92, bottom=0.01, wspace=0.02, hspace=0.1)
    save_figure(fig, path)


def play_in_gui(plan: PlanFile, *, seconds_per_frame: float = 0.05, loops: int = 0) -> int:
    """Play the plan's configurations in PyBullet's GUI (kinematically: the key frames'
    sequence of :func:`render_plan`, the tool where the plan puts it), ``seconds_per_frame``
    apart, again and again until the window is closed (``loops`` > 0: that many times).
    Needs a display: an :class:`OptionError` of ``gui`` when ``DISPLAY`` (or
    ``WAYLAND_DISPLAY``) is unset.
    Returns the number of frames shown."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise OptionError("gui", None, "no display (DISPLAY is unset); PyBullet's GUI needs "
                          "one. The PNG and GIF of render_plan work headless")
    import pybullet  # its error type (imported quietly by the World already)

    seq, _ = _frames(plan)
    scene = _Scene(plan, (640, 480), gui=True)
    c = scene.world.client
    shown, k = 0, 0
    try:
        c.configureDebugVisualizer(c.COV_ENABLE_GUI, 0)
        c.resetDebugVisualizerCamera(1.6, 35.0, -25.0, [0.4, 0.0, 0.3])
        while c.isConnected() and (loops <= 0 or k < loops):
            for f in seq:
                if not c.isConnected():
                    break
                scene.put(f)
                shown += 1
                time.sleep(seconds_per_frame)
            k += 1
    except pybullet.error:  # the window was closed in the middle of a call
        if c.isConnected():
            raise
    finally:
        if c.isConnected():
            scene.close()
    return shown


def render_plan(plan: PlanFile, out_dir: Path, *, frames: int = 40,
                size: tuple[int, int] = (480, 360), loaded: LoadedTask | None = None
                ) -> RenderResult:
    """Write ``keyframes.png`` (six key frames of the execution), ``plan.gif`` (``frames``
    configurations evenly spread over the execution), ``torque.png`` (the robot at the
    action's worst waypoint, each link coloured by its joint's torque ratio, green 0 to red
    1), ``grasp_set.png`` (Fig. 3.3), ``limit_surface.png`` (Fig. 4.1, the plan's action
    wrenches) and ``force_plan.png`` (the pads' forces, the part's reactions and the critical
    load scales along the action) into ``out_dir``; ``loaded``: the plan's task, when already
    loaded (:func:`~tooluse.engine.plan_read.check_against_task`)."""
    from PIL import Image

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scene = _Scene(plan, size, loaded=loaded)
    try:
        seq, keys = _frames(plan)
        shots, titles = [], []
        for name in KEY_FRAMES:
            if name in keys:
                scene.put(seq[keys[name]])
                shots.append(scene.image())
                titles.append(name)
        keyframes = out_dir / "keyframes.png"
        _grid(shots, titles, keyframes, f"{plan.task}: key frames of the plan")

        pick = np.unique(np.linspace(0, len(seq) - 1, max(2, frames)).round().astype(int))
        small = (size[0] * 2 // 3, size[1] * 2 // 3)
        gif_frames = []
        for i in pick:
            scene.put(seq[i])
            gif_frames.append(Image.fromarray(scene.image(small)))
        gif = out_dir / "plan.gif"
        buf = io.BytesIO()
        gif_frames[0].save(buf, format="GIF", save_all=True, append_images=gif_frames[1:],
                           duration=100, loop=0)
        write_atomic(gif, buf.getvalue())

        k, _, ratio = _torque_ratios(scene)
        action_frames = [f for f in seq if plan.values[f.path].kind == "action"]
        scene.put(action_frames[min(k, len(action_frames) - 1)])
        w, c = scene.world, scene.world.client
        for j, r in enumerate(ratio):
            link = w.arm_indices[j]  # the link a joint moves is the joint's child link
            rgb = (min(1.0, 2 * r), min(1.0, 2 * (1 - r)), 0.1) if r <= 1 else (1.0, 0.0, 0.0)
            c.changeVisualShape(w.robot_id, link, rgbaColor=(*rgb, 1.0))
        torque = out_dir / "torque.png"
        _torque_figure(scene.image(), ratio, k, torque, plan)
        grasps = grasp_set_figure(scene.loaded, out_dir / "grasp_set.png")
        surface = limit_surface_figure(scene.loaded, plan, out_dir / "limit_surface.png")
        files = {"keyframes": str(keyframes), "gif": str(gif), "torque": str(torque),
                 "grasp_set": str(grasps), "limit_surface": str(surface)}
        if plan.force_plan is not None:
            files["force_plan"] = str(force_plan_figure(plan, out_dir / "force_plan.png"))
        return RenderResult(files, len(pick), k,
                            ratio.round(4).tolist(), grasp_model_values(scene.loaded, plan))
    finally:
        scene.close()


def _torque_figure(img: NDArray[np.uint8], ratio: Array, k: int, path: Path,
                   plan: PlanFile) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LinearSegmentedColormap
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 0.62, 0.92))
    ax.imshow(img)
    ax.axis("off")
    bar = fig.add_axes((0.68, 0.12, 0.3, 0.75))
    cmap = LinearSegmentedColormap.from_list("gr", [(0.0, 1.0, 0.1), (1.0, 1.0, 0.1),
                                                    (1.0, 0.0, 0.1)])
    joints = np.arange(1, len(ratio) + 1)
    bar.barh(joints, ratio, color=[cmap(min(r, 1.0)) for r in ratio], edgecolor="black",
             linewidth=0.5)
    bar.axvline(1.0, color="black", lw=0.8)
    bar.set_xlim(0, max(1.05, float(ratio.max()) * 1.05))
    bar.set_yticks(joints, [f"joint {j}" for j in joints], fontsize=8)
    bar.invert_yaxis()
    bar.set_xlabel("|τ| / τ_lim", fontsize=8)
    fig.suptitle(f"{plan.task}: torque ratio per joint at the action's worst waypoint ({k}), "
                 f"wrench level {plan.wrench_level}", fontsize=9)
    save_figure(fig, path)

