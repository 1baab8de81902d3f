"""A small URDF reader (XML only, no PyBullet) for checking names and reading limits."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

__all__ = ["PYBULLET_DATA_PREFIX", "UrdfInfo", "UrdfJoint", "read_urdf", "resolve_urdf_path"]

PYBULLET_DATA_PREFIX = "pybullet_data:"


@dataclass(frozen=True)
class UrdfJoint:
    """One joint: its type, position limits (rad or m) and effort limit (N·m or N)."""

    name: str
    type: str
    lower: float | None
    upper: float | None
    effort: float | None

    @property
    def movable(self) -> bool:
        return self.type in ("revolute", "prismatic", "continuous")


@dataclass(frozen=True)
class UrdfInfo:
    """Links and joints of a URDF file."""

    path: Path
    links: tuple[str, ...]
    joints: dict[str, UrdfJoint]


def resolve_urdf_path(ref: str, base_dir: Path) -> Path:
    """The file a robot spec's ``urdf`` names: relative to ``base_dir`` or in pybullet_data."""
    if ref.startswith(PYBULLET_DATA_PREFIX):
        import pybullet_data  # a data package: gives a directory, starts no physics client

        return Path(pybullet_data.getDataPath()) / ref[len(PYBULLET_DATA_PREFIX):]
    return (base_dir / ref).resolve()


def _float(elem: ET.Element | None, key: str) -> float | None:
    if elem is None or elem.get(key) is None:
        return None
    return float(elem.get(key, "nan"))


def read_urdf(path: Path) -> UrdfInfo:
    """Parse link and joint names, joint types and limits. Raises OSError or ET.ParseError."""
    root = ET.parse(path).getroot()
    links = tuple(e.get("name", "") for e in root.iter("link"))
    joints: dict[str, UrdfJoint] = {}
    for e in root.iter("joint"):
        limit = e.find("limit")
        name = e.get("name", "")
        joints[name] = UrdfJoint(name, e.get("type", ""), _float(limit, "lower"),
                                 _float(limit, "upper"), _float(limit, "effort"))
    return UrdfInfo(path, links, joints)
