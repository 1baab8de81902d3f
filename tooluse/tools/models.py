"""Parametric models of the printable tools, tool holders and part rigs.

This module gathers the public entry points of the three modules that build the parts:

- :mod:`tooluse.tools.primitives`: shared solid primitives, the common handle, :class:`ToolModel`,
- :mod:`tooluse.tools.handtools`: the four tools (hammer, screwdriver, wrench, knife),
- :mod:`tooluse.tools.fixtures`: the tool holders and the part rigs.

Everything is in **millimetres**. Solids are built from convex primitives (boxes,
regular-polygon cylinders, extruded polygons, convex hulls of point sets) combined with
manifold3d booleans, so every result is a closed, consistently wound 2-manifold.

Frames: the tool frame (origin at the centre of the common handle, +z toward the working end)
is described in :mod:`tooluse.tools.handtools`, the holder, rig, nut and sheet frames in
:mod:`tooluse.tools.fixtures`.

Only numpy, manifold3d and trimesh are used; nothing is random, so builds are deterministic.
"""

from __future__ import annotations

from tooluse.tools.fixtures import (
    CUTTING_BLOCK,
    NAIL_BLOCK,
    NUT,
    SCREW_BLOCK,
    BoltBaseDims,
    CuttingBlockDims,
    HolderDims,
    HoleBlockDims,
    NutDims,
    bolt_base,
    cutting_block,
    hexagon,
    holder,
    hole_block,
    nut,
    sheet,
)
from tooluse.tools.handtools import (
    HammerDims,
    KnifeDims,
    ScrewdriverDims,
    WrenchDims,
    hammer,
    knife,
    screwdriver,
    wrench,
)
from tooluse.tools.primitives import (
    HANDLE,
    SEGMENTS,
    HandleDims,
    ToolModel,
    Vec3,
    box,
    ccw,
    convex_slabs,
    cylinder_z,
    handle_solid,
    hull,
    prism_x,
    prism_y,
    prism_z,
    regular_polygon,
    to_trimesh,
    union,
    vertices,
)

__all__ = [
    "CUTTING_BLOCK",
    "HANDLE",
    "NAIL_BLOCK",
    "NUT",
    "SCREW_BLOCK",
    "SEGMENTS",
    "BoltBaseDims",
    "CuttingBlockDims",
    "HammerDims",
    "HandleDims",
    "HolderDims",
    "HoleBlockDims",
    "KnifeDims",
    "NutDims",
    "ScrewdriverDims",
    "ToolModel",
    "Vec3",
    "WrenchDims",
    "bolt_base",
    "box",
    "ccw",
    "convex_slabs",
    "cutting_block",
    "cylinder_z",
    "hammer",
    "handle_solid",
    "hexagon",
    "holder",
    "hole_block",
    "hull",
    "knife",
    "nut",
    "prism_x",
    "prism_y",
    "prism_z",
    "regular_polygon",
    "screwdriver",
    "sheet",
    "to_trimesh",
    "union",
    "vertices",
    "wrench",
]
