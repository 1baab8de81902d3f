"""The checks of a task's ``wrench`` block against its tool path and scene: each level's
``profile`` one factor per waypoint; of the ``reaction`` (:mod:`tooluse.spec.reaction`), each
contact on a fixture of the scene, its point on that fixture's surface (``rolling`` only on a
roll path), and a reaction that leaves the hand something to hold."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from tooluse.spec.findings import Finding
from tooluse.spec.load import Parsed
from tooluse.spec.reaction import ON_SURFACE_M, contact_on_surface, holds_alone
from tooluse.spec.scene import BoxShape, CylinderShape, Fixture, SceneSpec
from tooluse.spec.task import RollPath, TaskSpec

__all__ = ["wrench_problems"]


def _nominal_start(task: TaskSpec, scene: SceneSpec) -> np.ndarray | None:
    """The start frame in the world with every TSR bound at its middle (None when the
    reference frame does not resolve: reported elsewhere)."""
    try:
        T = scene.frame_pose(task.tool_start.relative_to)
    except (KeyError, ValueError):
        return None
    for tsr in task.tool_start.chain:
        g = tsr.to_geometry()
        T = T @ g.pose(0.5 * (g.lower + g.upper))
    return T


def _fixture_mesh(fixture: Fixture, mesh_path: Callable[[str], Path]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The fixture's geometry as a triangle mesh (vertices, faces) in the world frame."""
    import trimesh

    shape = fixture.shape
    if isinstance(shape, BoxShape):
        mesh = trimesh.creation.box(extents=shape.size_m)
    elif isinstance(shape, CylinderShape):
        mesh = trimesh.creation.cylinder(radius=shape.radius_m, height=shape.length_m)
    else:
        mesh = trimesh.load(mesh_path(shape.mesh), force="mesh")
        mesh.apply_scale(shape.scale)
    mesh.apply_transform(fixture.pose.matrix())
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)


def wrench_problems(parsed: Parsed, scene_parsed: Parsed,
                    mesh_path: Callable[[str], Path]) -> list[Finding]:
    """What is wrong with the task's wrench block against its path and scene; ``mesh_path``
    resolves a scene's mesh reference to its file."""
    task, scene = parsed.spec, scene_parsed.spec
    assert isinstance(task, TaskSpec) and isinstance(scene, SceneSpec)
    src = parsed.source
    out: list[Finding] = []
    m = task.waypoint_count()
    for name, level in task.wrench.levels.items():
        if level.profile is not None and len(level.profile) != m:
            out.append(src.problem(("wrench", "levels", name, "profile"), f"expected {m} "
                                   f"factors (one per waypoint of the tool path), got "
                                   f"{len(level.profile)}"))
    reaction = task.wrench.reaction
    if reaction is None:
        return out
    fixtures = {f.name: f for f in scene.fixtures}
    start = _nominal_start(task, scene)
    path = task.tool_path
    rolling = path.contacts() if isinstance(path, RollPath) else None
    for ci, c in enumerate(reaction.contacts):
        loc = ("wrench", "reaction", "contacts", ci)
        if c.point == "rolling" and rolling is None:
            out.append(src.problem((*loc, "point"), f"point: rolling needs a roll tool path "
                                   f"(where its profile touches the part), got a "
                                   f"{path.type} path; give the point in the start frame"))
            continue
        if c.fixture not in fixtures:
            out.append(src.problem((*loc, "fixture"), f"unknown fixture {c.fixture!r}; valid: "
                                   f"{', '.join(fixtures)}"))
            continue
        if start is None:
            continue
        p = rolling[0] if c.point == "rolling" and rolling is not None else np.asarray(
            c.point, dtype=float)
        try:
            d = contact_on_surface((start @ np.r_[p, 1.0])[:3],
                                   *_fixture_mesh(fixtures[c.fixture], mesh_path))
        except (OSError, ValueError) as exc:  # the mesh itself is reported by the scene's check
            del exc
            continue
        if d > ON_SURFACE_M:
            where = "the roll path's contact" if c.point == "rolling" else "the point"
            out.append(src.problem((*loc, "point"), f"{where} {np.round(p, 5).tolist()} lies "
                                   f"{d * 1e3:.1f} mm from the surface of fixture "
                                   f"{c.fixture!r} (the tool at its nominal start pose); "
                                   f"expected a point on it (within {ON_SURFACE_M * 1e3:g} mm)"))
    if out:
        return out
    m = len(rolling) if rolling is not None else 1
    points = [np.array([rolling[k] if c.point == "rolling" and rolling is not None
                        else np.asarray(c.point, dtype=float) for c in reaction.contacts])
              .reshape(-1, 3) for k in range(m)]
    for name, level in task.wrench.levels.items():
        w = np.asarray(level.wrench, dtype=float)
        if np.any(w) and holds_alone(reaction, w, points):
            out.append(src.problem(("wrench", "reaction"), f"the reaction holds the work "
                                   f"wrench of level {name!r} by itself: nothing is left for "
                                   "the hand; list only what the part supplies besides the "
                                   "work (a nut takes forces and moments across its bolt, "
                                   "not the turn about it)"))
            break
    return out
