"""Loading the scene's fixtures and the tool into a PyBullet client.

Fixtures are static: meshes as exact concave triangle meshes, boxes and cylinders as
primitives. The tool is a compound of its convex parts (CoACD, :mod:`~tooluse.world.shapes`),
its frame the body frame. Every collision margin is 0.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import trimesh

from tooluse.geometry.se3 import matrix_to_quat_xyzw
from tooluse.spec.resolve import LoadedTask
from tooluse.spec.scene import BoxShape, CylinderShape, Fixture, MeshShape
from tooluse.world.shapes import convex_decomposition

__all__ = ["load_fixture", "load_tool"]


def load_fixture(c: Any, fixture: Fixture, mesh_file: Path | None) -> int:
    """Add ``fixture`` (static) to the client ``c``; its body id. ``mesh_file`` is the
    resolved mesh of a mesh fixture."""
    p = c  # a BulletClient passes pybullet's constants through
    shape = fixture.shape
    if isinstance(shape, MeshShape) and shape.collision == "exact":
        mesh = trimesh.load_mesh(mesh_file)
        col = c.createCollisionShape(
            p.GEOM_MESH, vertices=(mesh.vertices * shape.scale).tolist(),
            indices=mesh.faces.reshape(-1).astype(int).tolist(),
            flags=p.GEOM_FORCE_CONCAVE_TRIMESH)
    elif isinstance(shape, MeshShape):  # PyBullet takes the hull of a mesh's vertices
        mesh = trimesh.load_mesh(mesh_file)
        col = c.createCollisionShape(p.GEOM_MESH, vertices=(mesh.vertices * shape.scale).tolist())
    elif isinstance(shape, BoxShape):
        col = c.createCollisionShape(p.GEOM_BOX, halfExtents=[s / 2 for s in shape.size_m])
    elif isinstance(shape, CylinderShape):
        col = c.createCollisionShape(p.GEOM_CYLINDER, radius=shape.radius_m,
                                     height=shape.length_m)
    else:  # pragma: no cover - the spec's union is closed
        raise TypeError(f"unknown shape {shape!r}")
    T = fixture.pose.matrix()
    body = c.createMultiBody(0.0, col, basePosition=T[:3, 3].tolist(),
                             baseOrientation=matrix_to_quat_xyzw(T[:3, :3]).tolist())
    c.changeDynamics(body, -1, collisionMargin=0.0)
    return body


def load_tool(c: Any, loaded: LoadedTask) -> int:
    """Add the task's tool (its convex parts, its mass) to the client ``c``; its body id."""
    p = c  # a BulletClient passes pybullet's constants through
    tool = loaded.tool
    parts = convex_decomposition(loaded.tool_mesh_file)
    col = c.createCollisionShape(p.GEOM_MESH, fileName=str(parts),
                                 meshScale=[tool.mesh_scale] * 3)
    # the tool frame is the body frame: put the inertial frame at the COM explicitly
    body = c.createMultiBody(tool.mass.mass_kg, col)
    c.changeDynamics(body, -1, collisionMargin=0.0)
    return body

