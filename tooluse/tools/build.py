"""Build every printable part, export binary STLs (mm) and compute mass properties (SI).

Parts are the four tools (tool frame), one holder per tool (holder frame), the part rigs (rig
frame) and the nut and sheet (own centred frames); see :mod:`tooluse.tools.models` for the
frame definitions. :func:`features` gives the key points, directions and poses of every part in
millimetres, in that part's own frame.
"""

from __future__ import annotations

import functools
from pathlib import Path

import manifold3d as mf
import numpy as np
import trimesh

from tooluse.atomic import write_atomic
from tooluse.tools import models
from tooluse.tools.checks import vertical_gap

TOOL_NAMES: tuple[str, ...] = ("hammer", "screwdriver", "wrench", "knife")
HOLDER_NAMES: tuple[str, ...] = tuple(f"holder_{t}" for t in TOOL_NAMES)
RIG_NAMES: tuple[str, ...] = (
    "nail_block",
    "screw_block",
    "bolt_base",
    "nut",
    "cutting_block",
    "sheet",
)
#: Stem of every generated STL file.
PART_NAMES: tuple[str, ...] = TOOL_NAMES + HOLDER_NAMES + RIG_NAMES


def _tool_models() -> dict[str, models.ToolModel]:
    return {
        "hammer": models.hammer(),
        "screwdriver": models.screwdriver(),
        "wrench": models.wrench(),
        "knife": models.knife(),
    }


def _build() -> tuple[dict[str, mf.Manifold], dict[str, dict[str, object]]]:
    solids: dict[str, mf.Manifold] = {}
    features: dict[str, dict[str, object]] = {}
    tools = _tool_models()
    for name, tool in tools.items():
        solids[name] = tool.solid
        features[name] = dict(tool.features)
    for name, tool in tools.items():
        solid, T = models.holder(tool)
        solids[f"holder_{name}"] = solid
        # where the tool comes to rest when lowered from T into its pocket (on the floor)
        placed = models.to_trimesh(tool.solid).apply_transform(T)
        rest = np.array(T, dtype=float)
        rest[2, 3] -= vertical_gap(placed, models.to_trimesh(solid))
        features[f"holder_{name}"] = {
            "tool": name,
            "T_holder_tool": [[round(float(c), 9) + 0.0 for c in row] for row in T],
            "T_holder_tool_rest": [[round(float(c), 9) + 0.0 for c in row] for row in rest],
        }
    rigs = {
        "nail_block": models.hole_block(models.NAIL_BLOCK),
        "screw_block": models.hole_block(models.SCREW_BLOCK),
        "bolt_base": models.bolt_base(),
        "nut": models.nut(),
        "cutting_block": models.cutting_block(),
        "sheet": models.sheet(),
    }
    for name, (solid, feats) in rigs.items():
        solids[name] = solid
        features[name] = feats
    return solids, features


def build_meshes() -> dict[str, trimesh.Trimesh]:
    """Build every part as a :class:`trimesh.Trimesh` in millimetres, keyed by STL stem."""
    solids, _ = _build()
    return {name: models.to_trimesh(solids[name]) for name in PART_NAMES}


def build_all(out_dir: Path) -> list[Path]:
    """Write ``<name>.stl`` (binary, mm) for every part into ``out_dir``; return the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, data in stl_bytes().items():
        path = out_dir / f"{name}.stl"
        write_atomic(path, data)  # an interrupted build never leaves a truncated STL
        paths.append(path)
    return paths


def stl_bytes(meshes: dict[str, trimesh.Trimesh] | None = None) -> dict[str, bytes]:
    """Binary STL contents of every part, keyed by STL stem (built unless ``meshes`` given)."""
    meshes = build_meshes() if meshes is None else meshes
    return {name: trimesh.exchange.stl.export_stl(m) for name, m in meshes.items()}


def compare_with(out_dir: Path, meshes: dict[str, trimesh.Trimesh] | None = None) -> list[str]:
    """Names of the parts whose STL in ``out_dir`` is missing or differs from a fresh build."""
    return [name for name, data in stl_bytes(meshes).items()
            if not (out_dir / f"{name}.stl").is_file()
            or (out_dir / f"{name}.stl").read_bytes() != data]


@functools.cache
def features() -> dict[str, dict[str, object]]:
    """Key points / directions / poses of every part, mm, in each part's own frame."""
    return _build()[1]


if __name__ == "__main__":  # pragma: no cover
    import sys

    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("tools_stl")
    for p in build_all(target):
        print(p)
