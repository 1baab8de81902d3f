"""Two matplotlib diagrams of a task: the grasp set on the handle (thesis Fig. 3.3) and the
limit surface of eq. 4.1 with a plan's wrenches (Fig. 4.1).

Grasp set: ``n`` grasps drawn from the task's grasp set (the samplers the engines use, seeded),
shown in the handle frame (mm) around the handle box: each grasp's two pad centres (the end
effector's origin ± half the grip width along its y, the closing direction) joined by a line,
and its approach direction (the end effector's z) as a short arrow, coloured by family.

Limit surface: the ellipsoid of a patch contact in its own units ``(t_x / mu n, t_z / mu n,
m_y / (k mu n))`` — the unit sphere — with the external wrench on the tool at every waypoint
of the plan's action (:func:`grasp_wrenches`, the tool's weight and the task wrench at its
level, as C0 judges them) as each patch of the robot's grasp model carries it
(:func:`~tooluse.constraints.stability.surface_points`): one point per waypoint for
``one_pad`` and ``two_pads`` (``n = N'``), two for ``soft_fingers`` (each patch with its own
share and normal force ``N +- f_y / 2``). A point inside is a patch that holds. For eq. 4.1's
models the moments ``m_x, m_z`` they ignore are printed beside (thesis §4.1 and the stability
issue this project found: a grasp can pass with a large moment on those axes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tooluse.atomic import save_figure
from tooluse.constraints.stability import (
    TORSION_PER_RADIUS,
    c0_values,
    grasp_wrenches,
    normal_force,
    pad_width,
    surface_points,
)
from tooluse.engine.plan_file import PlanFile, planned_action
from tooluse.geometry.se3 import invert
from tooluse.model.action import ActionReference
from tooluse.model.samplers import sample_grasp
from tooluse.spec.resolve import LoadedTask

__all__ = ["grasp_model_values", "grasp_set_figure", "limit_surface_figure",
           "surface_diagram_points"]


def grasp_set_figure(loaded: LoadedTask, path: Path, n: int = 60, seed: int = 0) -> Path:
    """Draw ``n`` grasps of the grasp set around the handle into ``path`` (PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rng = np.random.default_rng(seed)
    T_tool_handle = loaded.tool.handle.pose.matrix()
    hx, hy, hz = (np.asarray(loaded.tool.handle.size_m) * 1e3 / 2).tolist()
    fig = Figure(figsize=(7.0, 6.0), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    corners = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1)
                        for sz in (-1, 1)])
    for i in range(8):
        for j in range(i + 1, 8):
            if np.sum(corners[i] != corners[j]) == 1:
                ax.plot(*zip(corners[i], corners[j], strict=True), color="#888888", lw=0.8)
    families = [g.name for g in loaded.task.grasp_set]
    colours = {f: c for f, c in zip(families, ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                               "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                                               "#bcbd22", "#17becf"] * 4, strict=False)}
    seen: set[str] = set()
    for _ in range(n):
        g = sample_grasp(loaded, rng)
        T = invert(T_tool_handle) @ g.T_tool_ee  # the hand in the handle frame
        half = pad_width(loaded, g.T_ee_tool) / 2
        o, y, z = T[:3, 3], T[:3, 1], T[:3, 2]
        pads = np.stack([o - half * y, o + half * y]) * 1e3
        label = g.family if g.family not in seen else None
        seen.add(g.family)
        ax.plot(*pads.T, color=colours[g.family], lw=1.4, label=label)
        ax.scatter(*pads.T, color=colours[g.family], s=8)
        tail = (o - 0.03 * z) * 1e3
        ax.quiver(*tail, *(0.02 * z * 1e3), color=colours[g.family], lw=0.8,
                  arrow_length_ratio=0.3)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    side, tall = max(hx, hy) + 35, hz + 15
    ax.set_xlim(-side, side)
    ax.set_ylim(-side, side)
    ax.set_zlim(-tall, tall)
    ax.set_box_aspect((side, side, tall))  # millimetres alike on every axis
    ax.legend(fontsize=6, loc="upper left", ncols=2)
    ax.set_title(f"{loaded.task.name}: {n} grasps of the grasp set on the handle "
                 "(pads and approach)", fontsize=9)
    return save_figure(fig, Path(path))


def grasp_model_values(loaded: LoadedTask, plan: PlanFile) -> dict[str, float]:
    """The worst limit-surface value over the plan's action waypoints under each grasp model
    (``one_pad``, ``two_pads``, ``soft_fingers``; < 1 holds), the spec's grip as it stands."""
    return c0_values(loaded, planned_action(plan, loaded).action)


def surface_diagram_points(loaded: LoadedTask, action: ActionReference) -> np.ndarray:
    """The points the limit-surface diagram draws for ``action``: the external wrench at each
    waypoint of its reference as each patch of the robot's grasp model carries it, in that
    patch's units ((m * patches, 3); a patch that lifts off is a row of infinities)."""
    grip = loaded.robot.gripper
    w = grasp_wrenches(loaded, action, action.reference)  # (m, 6) contact axes
    width = pad_width(loaded, action.T_ee_tool)
    return np.concatenate([surface_points(x, grip.grip_force_n, loaded.friction_coefficient(),
                                          grip.pad_radius_m, grip.friction_model, width)
                           for x in w])


def limit_surface_figure(loaded: LoadedTask, plan: PlanFile, path: Path) -> Path:
    """Draw the limit surface of the robot's grasp model and the plan's action wrenches, as
    its patches carry them (:func:`surface_diagram_points`), into ``path`` (PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    action = planned_action(plan, loaded).action
    w = grasp_wrenches(loaded, action, action.reference)  # (m, 6) contact axes
    grip = loaded.robot.gripper
    model, mu = grip.friction_model, loaded.friction_coefficient()
    pts = surface_diagram_points(loaded, action)
    lifted = ~np.all(np.isfinite(pts), axis=1)
    pts = pts[~lifted]
    unit = "patches" if model == "soft_fingers" else "waypoints"
    fig = Figure(figsize=(7.5, 5.5), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 40), np.linspace(0, np.pi, 20))
    ax.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v),
                      color="#9999cc", lw=0.4)
    inside = np.sum(pts**2, axis=1) < 1.0
    if inside.any():
        ax.scatter(*pts[inside].T, color="#2ca02c", s=18, label=f"{unit} inside (holds)")
    if (~inside).any():
        ax.scatter(*pts[~inside].T, color="#d62728", s=18, label=f"{unit} outside (slips)")
    ax.set_xlabel("t_x / μn")
    ax.set_ylabel("t_z / μn")
    ax.set_zlabel("m_y / kμn")
    r = max(1.2, float(np.max(np.abs(pts))) * 1.1) if len(pts) else 1.2
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(-r, r)
    ax.legend(fontsize=7, loc="upper left")
    head = (f"{plan.task}: limit surface of {model}, grip {grip.grip_force_n:g} N, μ {mu:g}; "
            f"{len(w)} waypoints at level {plan.wrench_level}")
    if model == "soft_fingers":
        width = pad_width(loaded, action.T_ee_tool)
        note = (f"two patches {width * 1e3:.0f} mm apart, n = N ± f_y/2 each"
                + (f"; {int(lifted.sum())} lifted off (n ≤ 0: slips)" if lifted.any() else ""))
    else:
        n_eff = normal_force(grip.grip_force_n, model)
        k_mu_n = TORSION_PER_RADIUS * grip.pad_radius_m * mu * n_eff
        ignored = float(np.max(np.hypot(w[:, 3], w[:, 5])))
        soft = c0_values(loaded, action, ("soft_fingers",))["soft_fingers"]
        note = (f"n = N' = {n_eff:g} N; moments eq. 4.1 ignores: |(m_x, m_z)| up to "
                f"{ignored:.2f} N·m (k μ N' = {k_mu_n:.2f} N·m); soft-finger value, all six "
                f"components: {soft:.2f} (< 1 holds)")
    ax.set_title(f"{head}\n{note}", fontsize=8)
    return save_figure(fig, Path(path))
