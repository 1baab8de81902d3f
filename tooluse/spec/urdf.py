"""A small URDF reader (XML only, no PyBullet) for checking names and reading limits."""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "PYBULLET_DATA_PREFIX",
    "TCP_LINK",
    "UrdfInertial",
    "UrdfInfo",
    "UrdfJoint",
    "pybullet_root",
    "read_urdf",
    "resolve_urdf_path",
    "with_tcp",
]

PYBULLET_DATA_PREFIX = "pybullet_data:"


Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class UrdfJoint:
    """One joint: type, position limits (rad or m), effort limit (N·m or N), and where it sits:
    ``origin_xyz`` (m) / ``origin_rpy`` (rad) of the child frame in the parent link frame at
    zero joint position, and the motion ``axis`` in the child frame."""

    name: str
    type: str
    lower: float | None
    upper: float | None
    effort: float | None
    parent: str = ""
    child: str = ""
    origin_xyz: Vec3 = (0.0, 0.0, 0.0)
    origin_rpy: Vec3 = (0.0, 0.0, 0.0)
    axis: Vec3 = (1.0, 0.0, 0.0)

    @property
    def movable(self) -> bool:
        return self.type in ("revolute", "prismatic", "continuous")


@dataclass(frozen=True)
class UrdfInertial:
    """A link's mass (kg), centre of mass (m, link frame) and inertia (kg·m², about the COM,
    in the inertial frame rotated by ``com_rpy``)."""

    mass: float
    com_xyz: Vec3
    com_rpy: Vec3
    inertia: tuple[float, float, float, float, float, float]  # ixx, ixy, ixz, iyy, iyz, izz


@dataclass(frozen=True)
class UrdfInfo:
    """Links, joints and inertials of a URDF file."""

    path: Path
    links: tuple[str, ...]
    joints: dict[str, UrdfJoint]
    inertials: dict[str, UrdfInertial] | None = None
    mesh_files: tuple[Path, ...] = ()  # every mesh a visual or collision element names


def pybullet_root() -> Path:
    """pybullet_data's folder (the package's URDFs and meshes)."""
    import pybullet_data  # a data package: gives a directory, starts no physics client

    return Path(pybullet_data.getDataPath())


def resolve_urdf_path(ref: str, base_dir: Path) -> Path:
    """The file a robot spec's ``urdf`` names: relative to ``base_dir`` or in pybullet_data
    (whether it stays inside that folder is the caller's check:
    :func:`tooluse.spec.source.inside`)."""
    if ref.startswith(PYBULLET_DATA_PREFIX):
        return pybullet_root() / ref[len(PYBULLET_DATA_PREFIX):]
    return (base_dir / ref).resolve()


def spec_path_text(path: Path, base: Path) -> str:
    """``path`` as a spec would name it: relative to ``base`` when below it,
    ``pybullet_data:<path>`` when in that package, else absolute."""
    import pybullet_data  # a data package: gives a directory, starts no physics client

    path = Path(path).resolve()
    for root, prefix in ((Path(base).resolve(), ""),
                         (Path(pybullet_data.getDataPath()).resolve(), PYBULLET_DATA_PREFIX)):
        if path.is_relative_to(root):
            return prefix + str(path.relative_to(root))
    return str(path)


def _number(text: str, elem: ET.Element, key: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise ValueError(f"<{elem.tag}> {key}={text!r} is not a finite number")
    return v


def _float(elem: ET.Element | None, key: str) -> float | None:
    if elem is None or elem.get(key) is None:
        return None
    return _number(elem.get(key, ""), elem, key)


def _vec(elem: ET.Element | None, key: str, default: Vec3) -> Vec3:
    if elem is None or elem.get(key) is None:
        return default
    parts = elem.get(key, "").split()
    if len(parts) != 3:
        raise ValueError(f"<{elem.tag}> {key}={elem.get(key)!r}: expected three numbers")
    x, y, z = (_number(v, elem, key) for v in parts)
    return (x, y, z)


def read_urdf(path: Path) -> UrdfInfo:
    """Parse links, joints (types, limits, origins, axes) and inertials.

    Only the robot's own ``<link>`` and ``<joint>`` elements count (a ``<transmission>``'s
    ``<joint>`` names one, it is not one). Raises OSError or ET.ParseError, or ValueError for
    a number that is not a finite number (naming the element and attribute).
    """
    root = ET.parse(path).getroot()
    links = tuple(e.get("name", "") for e in root.findall("link"))
    joints: dict[str, UrdfJoint] = {}
    for e in root.findall("joint"):
        limit = e.find("limit")
        origin = e.find("origin")
        parent, child = e.find("parent"), e.find("child")
        name = e.get("name", "")
        try:
            _float(limit, "effort")
        except ValueError as exc:
            raise ValueError(f"joint {name}: {exc}") from None
        joints[name] = UrdfJoint(
            name, e.get("type", ""), _float(limit, "lower"), _float(limit, "upper"),
            _float(limit, "effort"),
            parent=parent.get("link", "") if parent is not None else "",
            child=child.get("link", "") if child is not None else "",
            origin_xyz=_vec(origin, "xyz", (0.0, 0.0, 0.0)),
            origin_rpy=_vec(origin, "rpy", (0.0, 0.0, 0.0)),
            axis=_vec(e.find("axis"), "xyz", (1.0, 0.0, 0.0)),
        )
    inertials: dict[str, UrdfInertial] = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = _float(inertial.find("mass"), "value") or 0.0
        origin = inertial.find("origin")
        I = inertial.find("inertia")  # noqa: E741
        inertials[link.get("name", "")] = UrdfInertial(
            mass,
            _vec(origin, "xyz", (0.0, 0.0, 0.0)),
            _vec(origin, "rpy", (0.0, 0.0, 0.0)),
            tuple(_float(I, k) or 0.0 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")),  # type: ignore[arg-type]
        )
    meshes = dict.fromkeys(mesh_path(e.get("filename", ""), Path(path).parent)
                           for e in root.iter("mesh"))
    return UrdfInfo(path, links, joints, inertials, tuple(meshes))


def mesh_path(filename: str, urdf_dir: Path) -> Path:
    """The file a URDF ``<mesh filename>`` names, as PyBullet finds it: ``package://`` dropped,
    relative to the URDF's directory."""
    return (urdf_dir / filename.removeprefix("package://")).resolve()


TCP_LINK = "tooluse_tcp"
"""The link tooluse adds for a robot spec's ``end_effector_offset``."""


def with_tcp(info: UrdfInfo, parent: str, xyz: Vec3, rpy: Vec3) -> UrdfInfo:
    """``info`` with one more link, :data:`TCP_LINK`, fixed to ``parent`` at ``xyz`` (m) /
    ``rpy`` (rad): the grasp frame of a URDF that has no link there. The file is unchanged
    (World loads a copy with the same link, :func:`tooluse.world.loading.robot_urdf`)."""
    joint = UrdfJoint(f"{TCP_LINK}_joint", "fixed", None, None, None, parent=parent,
                      child=TCP_LINK, origin_xyz=tuple(xyz), origin_rpy=tuple(rpy))  # type: ignore[arg-type]
    return dataclasses.replace(info, links=(*info.links, TCP_LINK),
                               joints={**info.joints, joint.name: joint})
