"""Shared solid primitives, the common tool handle and the :class:`ToolModel` container.

Everything in this module is in **millimetres**. Solids are built from convex primitives
(boxes, regular-polygon cylinders, extruded polygons, convex hulls of point sets) combined with
manifold3d booleans, so every result is a closed, consistently wound 2-manifold. The primitives
work in whatever frame their coordinates are given in; see :mod:`tooluse.tools.models` for the
part frames.

Frames
------
Tool frame (the common handle, :class:`HandleDims`):
    origin at the centre of the common handle, +z along the handle axis toward the working end.
    The handle is the box ``x ∈ [-15, 15], y ∈ [-10, 10], z ∈ [-60, 60]``; nothing else of the
    tool is inside ``|x| ≤ 23, |y| ≤ 18, z ∈ [-60, 60]`` (8 mm finger clearance around the four
    long faces). All working-end geometry is at ``z ≥ 60``.

Only numpy, manifold3d and trimesh are used; nothing is random, so builds are deterministic.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import manifold3d as mf
import numpy as np
import trimesh

__all__ = [
    "HANDLE",
    "SEGMENTS",
    "HandleDims",
    "ToolModel",
    "Vec3",
    "box",
    "ccw",
    "convex_slabs",
    "cylinder_z",
    "handle_solid",
    "hull",
    "prism_x",
    "prism_y",
    "prism_z",
    "regular_polygon",
    "to_trimesh",
    "union",
    "vertices",
]

#: Number of segments used for every circle (cylinders, holes, discs).
SEGMENTS = 48

Vec3 = tuple[float, float, float]

# --------------------------------------------------------------------------------------------
# Primitive helpers (all mm)
# --------------------------------------------------------------------------------------------


def box(lo: Sequence[float], hi: Sequence[float]) -> mf.Manifold:
    """Axis-aligned box with corners ``lo`` and ``hi`` (mm)."""
    lo_a = np.asarray(lo, dtype=float)
    hi_a = np.asarray(hi, dtype=float)
    size = hi_a - lo_a
    if np.any(size <= 0):
        raise ValueError(f"degenerate box {lo} .. {hi}")
    return mf.Manifold.cube(tuple(float(s) for s in size)).translate(tuple(float(v) for v in lo_a))


def hull(points: np.ndarray) -> mf.Manifold:
    """Convex hull of an ``(n, 3)`` point set (mm)."""
    return mf.Manifold.hull_points(np.ascontiguousarray(points, dtype=float))


def ccw(poly: np.ndarray) -> np.ndarray:
    """Return the 2D polygon ``(n, 2)`` in counter-clockwise order."""
    p = np.asarray(poly, dtype=float)
    x, y = p[:, 0], p[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return p if area2 > 0 else p[::-1].copy()


def regular_polygon(
    radius: float,
    n: int = SEGMENTS,
    center: Sequence[float] = (0.0, 0.0),
    phase_deg: float = 0.0,
) -> np.ndarray:
    """Counter-clockwise regular ``n``-gon inscribed in a circle of ``radius`` (mm), ``(n, 2)``."""
    ang = np.deg2rad(phase_deg) + 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([center[0] + radius * np.cos(ang), center[1] + radius * np.sin(ang)])


def cross_section(poly: np.ndarray) -> mf.CrossSection:
    """A 2D cross-section of one counter-clockwise polygon ``(n, 2)`` (mm), Positive fill rule.

    manifold3d < 4 takes the fill rule as an argument; 4.0 removed ``FillRule`` and always
    fills Positive, which gives the same region for one counter-clockwise contour.
    """
    fill_rule = getattr(mf, "FillRule", None)
    if fill_rule is None:
        return mf.CrossSection([ccw(poly)])
    return mf.CrossSection([ccw(poly)], fill_rule.Positive)


def _extrude(poly: np.ndarray, height: float) -> mf.Manifold:
    return cross_section(poly).extrude(float(height))


def prism_z(poly_xy: np.ndarray, z0: float, z1: float) -> mf.Manifold:
    """Extrude a polygon given in the x–y plane over ``z ∈ [z0, z1]`` (mm)."""
    return _extrude(poly_xy, z1 - z0).translate((0.0, 0.0, float(z0)))


def prism_y(poly_xz: np.ndarray, y0: float, y1: float) -> mf.Manifold:
    """Extrude a polygon given in the x–z plane (columns x, z) over ``y ∈ [y0, y1]`` (mm)."""
    # (u, v, w) -> (x = u, y = y1 - w, z = v): a proper rotation (det = +1).
    m = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, float(y1)], [0.0, 1.0, 0.0, 0.0]]
    return _extrude(poly_xz, y1 - y0).transform(m)


def prism_x(poly_yz: np.ndarray, x0: float, x1: float) -> mf.Manifold:
    """Extrude a polygon given in the y–z plane (columns y, z) over ``x ∈ [x0, x1]`` (mm)."""
    # (u, v, w) -> (x = x0 + w, y = u, z = v): a cyclic permutation (det = +1).
    m = [[0.0, 0.0, 1.0, float(x0)], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]
    return _extrude(poly_yz, x1 - x0).transform(m)


def cylinder_z(
    radius: float, z0: float, z1: float, center: Sequence[float] = (0.0, 0.0)
) -> mf.Manifold:
    """Cylinder (``SEGMENTS``-gon) along z over ``[z0, z1]`` (mm)."""
    return prism_z(regular_polygon(radius, center=center), z0, z1)


def union(parts: Sequence[mf.Manifold]) -> mf.Manifold:
    """Boolean union of ``parts``."""
    return mf.Manifold.batch_boolean(list(parts), mf.OpType.Add)


def convex_slabs(solid: mf.Manifold, z_breaks: Sequence[float]) -> list[mf.Manifold]:
    """Convex hulls of ``solid`` cut into z-slabs at ``z_breaks`` (mm).

    Each slab of ``solid`` must itself be convex for the hull to equal it; the hulls are used
    as convex covers of the solid (e.g. to cut holder pockets).
    """
    lo, hi = solid.bounding_box()[:3], solid.bounding_box()[3:]
    big_lo = tuple(float(v) - 1.0 for v in lo[:2])
    big_hi = tuple(float(v) + 1.0 for v in hi[:2])
    out = []
    for z0, z1 in itertools.pairwise(z_breaks):
        part = solid ^ box((*big_lo, z0), (*big_hi, z1))
        out.append(hull(vertices(part)))
    return out


def vertices(m: mf.Manifold) -> np.ndarray:
    """Vertex positions ``(n, 3)`` of a manifold (mm, float64)."""
    return np.asarray(m.to_mesh64().vert_properties, dtype=float)[:, :3]


def to_trimesh(m: mf.Manifold) -> trimesh.Trimesh:
    """Convert a manifold to a processed :class:`trimesh.Trimesh` (same units, mm)."""
    mesh = m.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    out = trimesh.Trimesh(vertices=verts, faces=faces, process=True)
    if len(out.vertices) != len(verts) or not out.is_volume:
        # Coincident but topologically distinct vertices: solids that only touch.
        raise ValueError("manifold result has touching (non-merged) shells")
    return out


def _pt(x: float, y: float, z: float) -> Vec3:
    """Round a point/vector to 1e-9 (mm) so reported features are clean, stable floats."""
    return (round(float(x), 9) + 0.0, round(float(y), 9) + 0.0, round(float(z), 9) + 0.0)


def _mat(T: np.ndarray) -> list[list[float]]:
    return [[round(float(c), 9) + 0.0 for c in row] for row in np.asarray(T)]


# --------------------------------------------------------------------------------------------
# Common handle
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HandleDims:
    """The rectangular handle shared by all tools (tool frame, mm)."""

    half_x: float = 15.0
    half_y: float = 10.0
    half_z: float = 60.0
    finger_clearance: float = 8.0

    @property
    def lo(self) -> Vec3:
        return (-self.half_x, -self.half_y, -self.half_z)

    @property
    def hi(self) -> Vec3:
        return (self.half_x, self.half_y, self.half_z)


HANDLE = HandleDims()


def handle_solid(h: HandleDims = HANDLE) -> mf.Manifold:
    """The handle box ``x ∈ [-15, 15], y ∈ [-10, 10], z ∈ [-60, 60]`` (tool frame, mm)."""
    return box(h.lo, h.hi)


@dataclass
class ToolModel:
    """A tool: its solid, the convex pieces of its working end and its key features (mm)."""

    solid: mf.Manifold
    #: Convex solids whose union contains the working end (used to cut holder pockets).
    pieces: list[mf.Manifold]
    features: dict[str, object]
