"""Loading the scene's fixtures and the tool into a PyBullet client.

Fixtures are static: meshes as exact concave triangle meshes, boxes and cylinders as
primitives. The tool is a compound of its convex parts (CoACD, :mod:`~tooluse.world.shapes`),
its frame the body frame. Every collision margin is 0.
"""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from tooluse.atomic import write_atomic
from tooluse.geometry.se3 import matrix_to_quat_xyzw
from tooluse.spec.resolve import LoadedTask
from tooluse.spec.scene import BoxShape, CylinderShape, Fixture, MeshShape
from tooluse.spec.urdf import TCP_LINK, mesh_path
from tooluse.world.shapes import cache_dir, convex_decomposition

__all__ = ["load_fixture", "load_tool", "robot_urdf"]


def load_fixture(c: Any, fixture: Fixture, mesh_file: Path | None) -> int:
    """Add ``fixture`` (static) to the client ``c``; its body id. ``mesh_file`` is the
    resolved mesh of a mesh fixture."""
    import trimesh  # when used: reading a store needs no mesh library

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


def robot_urdf(loaded: LoadedTask) -> Path:
    """The URDF file PyBullet loads for ``loaded``'s robot: its own, or, when the robot spec
    gives an ``end_effector_offset``, a copy in the cache with the grasp frame added as a
    fixed link (:data:`~tooluse.spec.urdf.TCP_LINK`, massless, as the Panda's own
    ``panda_grasptarget``) and every mesh path made absolute (the copy lives elsewhere); the
    same link :func:`~tooluse.spec.urdf.with_tcp` adds to the kinematic model."""
    if loaded.robot.end_effector_offset is None:
        return Path(loaded.urdf_file)
    joint = loaded.urdf.joints[f"{TCP_LINK}_joint"]
    src = Path(loaded.urdf_file)
    tree = ET.parse(src)
    root = tree.getroot()
    for mesh in root.iter("mesh"):
        mesh.set("filename", str(mesh_path(mesh.get("filename", ""), src.parent)))
    link = ET.SubElement(root, "link", name=TCP_LINK)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "mass", value="0.0")
    ET.SubElement(inertial, "inertia", ixx="0.0", ixy="0", ixz="0", iyy="0.0", iyz="0",
                  izz="0.0")
    fixed = ET.SubElement(root, "joint", name=joint.name, type="fixed")
    ET.SubElement(fixed, "parent", link=joint.parent)
    ET.SubElement(fixed, "child", link=TCP_LINK)
    ET.SubElement(fixed, "origin", xyz=" ".join(f"{v:.17g}" for v in joint.origin_xyz),
                  rpy=" ".join(f"{v:.17g}" for v in joint.origin_rpy))
    text = ET.tostring(root, encoding="unicode")
    out = cache_dir() / "urdf" / f"{hashlib.sha256(text.encode()).hexdigest()[:20]}.urdf"
    if not out.is_file():
        out.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(out, text)
    return out
