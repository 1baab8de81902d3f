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

__all__ = ["force_plan_figure", "grasp_model_values", "grasp_set_figure",
           "limit_surface_figure", "surface_diagram_points"]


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


def force_plan_figure(plan: PlanFile, path: Path) -> Path:
    """Draw the plan's force plan along its action into ``path`` (PNG): each pad's normal
    force and friction (``|(t_x, t_z)|``), the part's reactions (the magnitude of each
    contact's force, of the bilateral forces and moments) and the hand's force, and the
    critical load scale of C0, C2 and both per waypoint (log scale; >= 1 holds)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fp = plan.force_plan
    assert fp is not None
    rows = fp.waypoints
    i = np.arange(len(rows))
    fig = Figure(figsize=(11.0, 3.8), dpi=110)
    FigureCanvasAgg(fig)
    a, b, c = fig.subplots(1, 3)

    def col(get: object) -> np.ndarray:
        return np.array([get(r) if r.hand_wrench is not None else np.nan  # type: ignore[operator]
                         for r in rows], dtype=float)

    if all(r.pads is not None for r in rows):
        for j, (side, colour) in enumerate((("+y", "#1f77b4"), ("-y", "#ff7f0e"))):
            a.plot(i, col(lambda r, j=j: r.pads[j][0]), "-o", ms=3, color=colour,
                   label=f"pad {side}: normal n")
            a.plot(i, col(lambda r, j=j: np.hypot(r.pads[j][1], r.pads[j][2])), "--s", ms=3,
                   color=colour, label=f"pad {side}: friction |t|")
        a.set_title(f"pads ({fp.grasp_model}, grip {fp.grip_force_n:g} N each)", fontsize=8)
    else:
        a.text(0.5, 0.5, f"{fp.grasp_model}: no pad split", ha="center", transform=a.transAxes)
    a.set_xlabel("waypoint")
    a.set_ylabel("N")
    a.legend(fontsize=6)
    b.plot(i, col(lambda r: np.linalg.norm(r.hand_wrench[:3])), "-o", ms=3, color="black",
           label="hand |f|")
    if fp.bilateral_axes:
        forces = [k for k, ax in enumerate(fp.bilateral_axes) if ax.startswith("f")]
        b.plot(i, col(lambda r: np.linalg.norm([r.reactions.bilateral[k] for k in forces])),
               "-^", ms=3, label="part: bilateral |f|")
    names = sorted({n for r in rows if r.reactions for n in r.reactions.contacts})
    for n in names:
        b.plot(i, col(lambda r, n=n: np.linalg.norm(r.reactions.contacts[n])), "-v", ms=3,
               label=f"part: {n} |f|")
    b.plot(i, [np.linalg.norm(r.work[:3]) for r in rows], ":", color="grey",
           label="work |f|")
    b.set_title(f"loads by {fp.load_model}", fontsize=8)
    b.set_xlabel("waypoint")
    b.set_ylabel("N")
    b.legend(fontsize=6)
    for key, style in (("C0", "-o"), ("C2", "-s"), ("joint", "-^")):
        c.plot(i, [getattr(r.critical_scale, key) for r in rows], style, ms=3, label=key)
    c.axhline(1.0, color="black", lw=0.8)
    c.set_yscale("log")
    c.set_title("critical load scale s* (>= 1 holds)", fontsize=8)
    c.set_xlabel("waypoint")
    c.legend(fontsize=6)
    fig.suptitle(f"{plan.task}: force plan at level {plan.wrench_level}", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, Path(path))


def surface_diagram_points(loaded: LoadedTask, action: ActionReference) -> np.ndarray:
    """The points the limit-surface diagram draws for ``action``: the external wrench at each
    waypoint of its reference as each patch of the robot's grasp model carries it, in that
    patch's units ((m * patches, 3); a patch that lifts off is a row of infinities)."""
    grip = loaded.robot.gripper
    w = grasp_wrenches(loaded, action, action.reference)  # (m, 6) contact axes
    width = pad_width(loaded, action.T_ee_tool)
    model = "soft_fingers" if grip.friction_model == "patches" else grip.friction_model
    return np.concatenate([surface_points(x, grip.grip_force_n, loaded.friction_coefficient(),
                                          grip.pad_radius_m, model, width)
                           for x in w])


def _pad_points(plan: PlanFile) -> np.ndarray:
    """The force plan's pads in their cones' units ``(t_x, t_z, m_y / k) / (mu n)`` (2m, 3)."""
    fp = plan.force_plan
    assert fp is not None
    k = TORSION_PER_RADIUS * fp.pad_radius_m
    out = [(tx / (fp.mu * n), tz / (fp.mu * n), my / (k * fp.mu * n))
           for r in fp.waypoints if r.pads for n, tx, tz, _, my, _ in r.pads]
    return np.array(out).reshape(-1, 3)


def limit_surface_figure(loaded: LoadedTask, plan: PlanFile, path: Path) -> Path:
    """Draw the limit surface of the robot's grasp model and the plan's action wrenches, as
    its patches carry them (:func:`surface_diagram_points`), into ``path`` (PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    action = planned_action(plan, loaded).action
    w = grasp_wrenches(loaded, action, action.reference)  # (m, 6) contact axes
    grip = loaded.robot.gripper
    model, mu = grip.friction_model, loaded.friction_coefficient()
    cones = model == "patches" and plan.force_plan is not None
    pts = _pad_points(plan) if cones else surface_diagram_points(loaded, action)
    lifted = ~np.all(np.isfinite(pts), axis=1)
    pts = pts[~lifted]
    unit = "patches" if model in ("soft_fingers", "patches") else "waypoints"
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
    if cones:
        fp = plan.force_plan
        assert fp is not None
        cop = max((np.hypot(mx, mz) / (fp.pad_radius_m * n) for r in fp.waypoints if r.pads
                   for n, _, _, mx, _, mz in r.pads), default=0.0)
        note = (f"the force plan's pads (patch contacts, the split free, loads by "
                f"{fp.load_model}); the centres of pressure reach {cop:.2f} of the pad radius")
    elif model == "soft_fingers":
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
