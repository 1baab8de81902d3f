"""Parametric models of the tool holders and the part rigs the tools work on.

Everything in this module is in **millimetres**; solids are built with the primitives of
:mod:`tooluse.tools.primitives` (manifold3d booleans), so every result is a closed, consistently
wound 2-manifold.

Frames
------
Holder / rig frame (``holder_*``, ``nail_block``, ``screw_block``, ``bolt_base``,
``cutting_block``):
    origin at the centre of the flat bottom face, which lies on ``z = 0``; +z up.
Nut and sheet frames:
    origin at the part's centre; the nut axis is +z (flats perpendicular to x).
A holder takes a tool in the tool frame (see :mod:`tooluse.tools.handtools`) and returns the
4×4 transform ``T_holder_tool`` (mm) from the tool frame to the holder frame.

Nothing is random, so builds are deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import manifold3d as mf
import numpy as np

from tooluse.tools.primitives import (
    ToolModel,
    _mat,
    _pt,
    box,
    cylinder_z,
    hull,
    prism_x,
    prism_z,
    regular_polygon,
    union,
    vertices,
)

__all__ = [
    "CUTTING_BLOCK",
    "NAIL_BLOCK",
    "NUT",
    "SCREW_BLOCK",
    "BoltBaseDims",
    "CuttingBlockDims",
    "HolderDims",
    "HoleBlockDims",
    "NutDims",
    "bolt_base",
    "cutting_block",
    "hexagon",
    "holder",
    "hole_block",
    "nut",
    "sheet",
]


# --------------------------------------------------------------------------------------------
# Holders
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HolderDims:
    """Tool holder block (holder frame, mm).

    The tool stands handle up, working end down: ``T_holder_tool`` rotates it by 180° about x
    (tool x → holder x, tool y → holder -y, tool z → holder -z). The holder top is at tool
    ``z = top_tool_z`` (10 mm past the handle end, i.e. beyond the 8 mm dilated handle box).
    """

    # Gap between the tool at T_holder_tool and the pocket: exactly this on faces normal to a
    # holder axis, up to ~1.4× on slanted faces (the pocket is an L∞ / box dilation).
    # 2.5 mm: a drop-in fit, and more than the ~1.1 mm by which the tools' convex collision
    # parts (VHACD) overreach the mesh, so a tool at rest does not touch its holder in PyBullet.
    clearance: float = 2.5
    wall: float = 6.0
    floor: float = 6.0
    top_tool_z: float = 70.0
    min_footprint: float = 70.0


def holder(tool: ToolModel, d: HolderDims = HolderDims()) -> tuple[mf.Manifold, np.ndarray]:
    """Block with a pocket swept straight up from the working end grown by ``d.clearance``.

    Returns ``(solid, T_holder_tool)`` with ``T_holder_tool`` a 4×4 (mm) transform. The pocket
    is the union of convex hulls of each working-end piece Minkowski-summed with the box
    ``[-c, c]² × [-c, +∞)``, so the tool can be lowered straight in and never touches the holder
    at ``T_holder_tool``; it rests on the pocket floor ``d.clearance`` lower (up to ~1.4× that
    under slanted faces; ``tooluse.tools.build.features()`` gives the resting pose as
    ``T_holder_tool_rest``), touching nothing but the floor.
    """
    c = d.clearance
    R = np.diag([1.0, -1.0, -1.0])
    zmax = max(float(vertices(p)[:, 2].max()) for p in tool.pieces)
    tz = d.floor + c + zmax
    height = tz - d.top_tool_z
    up = height + 10.0
    offsets = np.array(
        [(sx, sy, sz) for sx in (-c, c) for sy in (-c, c) for sz in (-c, up)], dtype=float
    )
    hulls, lo, hi = [], np.full(2, np.inf), np.full(2, -np.inf)
    for piece in tool.pieces:
        v = vertices(piece) @ R.T + np.array([0.0, 0.0, tz])
        pts = (v[:, None, :] + offsets[None, :, :]).reshape(-1, 3)
        hulls.append(hull(pts))
        lo = np.minimum(lo, pts[:, :2].min(axis=0))
        hi = np.maximum(hi, pts[:, :2].max(axis=0))
    blo = np.floor(lo - d.wall)
    bhi = np.ceil(hi + d.wall)
    center = 0.5 * (blo + bhi)
    half = np.maximum(0.5 * (bhi - blo), 0.5 * d.min_footprint)
    block = box((*(center - half), 0.0), (*(center + half), height))
    solid = (block - union(hulls)).translate((-float(center[0]), -float(center[1]), 0.0))
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = (-center[0], -center[1], tz)
    return solid, T


# --------------------------------------------------------------------------------------------
# Part rigs
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HoleBlockDims:
    """Block with a blind hole at the top centre (rig frame, mm)."""

    size_x: float = 80.0
    size_y: float = 80.0
    height: float = 40.0
    hole_diameter: float = 1.5
    hole_depth: float = 20.0


NAIL_BLOCK = HoleBlockDims(hole_diameter=1.5, hole_depth=20.0)
SCREW_BLOCK = HoleBlockDims(hole_diameter=3.0, hole_depth=25.0)


def hole_block(d: HoleBlockDims) -> tuple[mf.Manifold, dict[str, object]]:
    """Block ``size_x × size_y × height`` with a vertical blind hole at the top centre."""
    hx, hy = 0.5 * d.size_x, 0.5 * d.size_y
    block = box((-hx, -hy, 0.0), (hx, hy, d.height))
    hole = cylinder_z(0.5 * d.hole_diameter, d.height - d.hole_depth, d.height + 1.0)
    features: dict[str, object] = {
        "hole_top": _pt(0.0, 0.0, d.height),
        "hole_axis": _pt(0.0, 0.0, 1.0),
        "hole_diameter": float(d.hole_diameter),
        "hole_depth": float(d.hole_depth),
    }
    return block - hole, features


@dataclass(frozen=True)
class NutDims:
    """Hex nut (nut frame: origin at its centre, axis z, flats perpendicular to x; mm).

    13 mm across flats, 6.5 mm thick, Ø8.4 bore: an M8 nut (DIN 934), hence the M8 bolt.
    """

    across_flats: float = 13.0
    thickness: float = 6.5
    bore_diameter: float = 8.4


NUT = NutDims()


def hexagon(across_flats: float) -> np.ndarray:
    """Hexagon ``(6, 2)`` with flats perpendicular to x (corners on ±y)."""
    return regular_polygon(across_flats / math.sqrt(3.0), n=6, phase_deg=30.0)


def nut(d: NutDims = NUT) -> tuple[mf.Manifold, dict[str, object]]:
    """Hex nut centred at the origin, axis z."""
    t = 0.5 * d.thickness
    body = prism_z(hexagon(d.across_flats), -t, t)
    bore = cylinder_z(0.5 * d.bore_diameter, -t - 1.0, t + 1.0)
    features: dict[str, object] = {
        "center": _pt(0.0, 0.0, 0.0),
        "axis": _pt(0.0, 0.0, 1.0),
        "across_flats": float(d.across_flats),
        "thickness": float(d.thickness),
        "bore_diameter": float(d.bore_diameter),
    }
    return body - bore, features


@dataclass(frozen=True)
class BoltBaseDims:
    """Base plate with an upright plain bolt (rig frame, mm). M8 to match the 13 mm nut."""

    plate_x: float = 80.0
    plate_y: float = 80.0
    plate_thickness: float = 10.0
    bolt_diameter: float = 8.0
    bolt_length: float = 40.0


def bolt_base(
    d: BoltBaseDims = BoltBaseDims(), n: NutDims = NUT
) -> tuple[mf.Manifold, dict[str, object]]:
    """Plate ``plate_x × plate_y × plate_thickness`` with a Ø``bolt_diameter`` bolt on top."""
    hx, hy = 0.5 * d.plate_x, 0.5 * d.plate_y
    plate = box((-hx, -hy, 0.0), (hx, hy, d.plate_thickness))
    top = d.plate_thickness + d.bolt_length
    bolt = cylinder_z(0.5 * d.bolt_diameter, d.plate_thickness - 1.0, top)
    T_seated = np.eye(4)
    T_seated[2, 3] = d.plate_thickness + 0.5 * n.thickness
    features: dict[str, object] = {
        "bolt_top": _pt(0.0, 0.0, top),
        "bolt_axis": _pt(0.0, 0.0, 1.0),
        "bolt_diameter": float(d.bolt_diameter),
        # Pose of the nut frame when fully tightened down onto the plate.
        "T_base_nut_seated": _mat(T_seated),
    }
    return union([plate, bolt]), features


@dataclass(frozen=True)
class CuttingBlockDims:
    """Tray with two side walls that clamp a sheet (rig frame, mm). The cut runs along y."""

    tray_x: float = 120.0
    tray_y: float = 70.0
    base_thickness: float = 8.0
    wall_height: float = 14.0  # above the base top; below the sheet top so the knife clears
    sheet_x: float = 100.0
    sheet_y: float = 50.0
    sheet_z: float = 20.0
    clamp_gap: float = 0.2  # per side, between the sheet and each wall


CUTTING_BLOCK = CuttingBlockDims()


def cutting_block(d: CuttingBlockDims = CUTTING_BLOCK) -> tuple[mf.Manifold, dict[str, object]]:
    """U-profile tray (walls parallel to x, at ±y) extruded along x."""
    hy = 0.5 * d.tray_y
    wy = 0.5 * d.sheet_y + d.clamp_gap
    zt = d.base_thickness + d.wall_height
    zb = d.base_thickness
    u_yz = np.array(
        [[-hy, 0.0], [hy, 0.0], [hy, zt], [wy, zt], [wy, zb], [-wy, zb], [-wy, zt], [-hy, zt]]
    )
    tray = prism_x(u_yz, -0.5 * d.tray_x, 0.5 * d.tray_x)
    top = d.base_thickness + d.sheet_z
    T_sheet = np.eye(4)
    T_sheet[2, 3] = d.base_thickness + 0.5 * d.sheet_z
    sy = 0.5 * d.sheet_y
    features: dict[str, object] = {
        # The knife cuts across the sheet (along y) on its top surface, at x = 0.
        "cut_start": _pt(0.0, -sy, top),
        "cut_end": _pt(0.0, sy, top),
        "cut_mid": _pt(0.0, 0.0, top),
        "cut_dir": _pt(0.0, 1.0, 0.0),
        "cut_normal": _pt(0.0, 0.0, 1.0),
        # Pose of the sheet frame (its centre) in the cutting-block frame.
        "T_block_sheet": _mat(T_sheet),
        "sheet_size": _pt(d.sheet_x, d.sheet_y, d.sheet_z),
    }
    return tray, features


def sheet(d: CuttingBlockDims = CUTTING_BLOCK) -> tuple[mf.Manifold, dict[str, object]]:
    """The sheet of material to cut (not printed), centred at its own origin."""
    half = 0.5 * np.array([d.sheet_x, d.sheet_y, d.sheet_z])
    return box(-half, half), {"size": _pt(d.sheet_x, d.sheet_y, d.sheet_z)}
