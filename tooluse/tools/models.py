"""Parametric models of the printable tools, tool holders and part rigs.

Everything in this module is in **millimetres**. Solids are built from convex primitives
(boxes, regular-polygon cylinders, extruded polygons, convex hulls of point sets) combined with
manifold3d booleans, so every result is a closed, consistently wound 2-manifold.

Frames
------
Tool frame (``hammer``, ``screwdriver``, ``wrench``, ``knife``):
    origin at the centre of the common handle, +z along the handle axis toward the working end.
    The handle is the box ``x ∈ [-15, 15], y ∈ [-10, 10], z ∈ [-60, 60]``; nothing else of the
    tool is inside ``|x| ≤ 23, |y| ≤ 18, z ∈ [-60, 60]`` (8 mm finger clearance around the four
    long faces). All working-end geometry is at ``z ≥ 60``.
Holder / rig frame (``holder_*``, ``nail_block``, ``screw_block``, ``bolt_base``,
``cutting_block``):
    origin at the centre of the flat bottom face, which lies on ``z = 0``; +z up.
Nut and sheet frames:
    origin at the part's centre; the nut axis is +z (flats perpendicular to x).

Only numpy, manifold3d and trimesh are used; nothing is random, so builds are deterministic.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import manifold3d as mf
import numpy as np
import trimesh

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


def _extrude(poly: np.ndarray, height: float) -> mf.Manifold:
    section = mf.CrossSection([ccw(poly)], mf.FillRule.Positive)
    return section.extrude(float(height))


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


# --------------------------------------------------------------------------------------------
# Hammer
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HammerDims:
    """Claw hammer (tool frame, mm). The claw is an arc band in the x–z plane, on the -x side."""

    neck_half_x: float = 10.0
    neck_half_y: float = 8.0
    head_x0: float = -25.0
    head_x1: float = 35.0  # striking face at +x
    head_half_y: float = 11.0
    head_z0: float = 80.0
    head_z1: float = 104.0
    claw_half_y: float = 9.0
    claw_radius: float = 38.0  # radius of the band centreline at the root (head), mm
    claw_sweep_deg: float = 65.0  # arc angle from the head to the tip
    claw_step_deg: float = 5.0
    claw_tip_width: float = 6.0  # band thickness at the tip (root thickness = head height)
    slot_width: float = 3.0  # along y, centred on y = 0
    slot_length: float = 20.0  # along the claw centreline, from the tip
    nail_inset: float = 8.0  # nail position, along the centreline from the tip
    pivot_deg: float = 20.0  # arc angle of the reported pivot point on the outer curve

    @property
    def claw_center(self) -> tuple[float, float]:
        """Centre of curvature of the claw centreline, (x, z)."""
        zmid = 0.5 * (self.head_z0 + self.head_z1)
        return self.head_x0, zmid - self.claw_radius

    @property
    def claw_outer_radius(self) -> float:
        """Radius of the circular claw back (the rolling surface), mm."""
        return self.claw_radius + 0.5 * (self.head_z1 - self.head_z0)

    def claw_band_mid(self, phi_deg: float) -> float:
        """Distance from the claw centre to the middle of the band at ``phi_deg``, mm."""
        return self.claw_outer_radius - 0.5 * self.claw_width(phi_deg)

    def claw_width(self, phi_deg: float) -> float:
        w0 = self.head_z1 - self.head_z0
        return w0 + (self.claw_tip_width - w0) * phi_deg / self.claw_sweep_deg

    def claw_point(self, phi_deg: float, radius: float) -> tuple[float, float]:
        """Point (x, z) at arc angle ``phi_deg`` and distance ``radius`` from the claw centre."""
        cx, cz = self.claw_center
        p = math.radians(phi_deg)
        return cx - radius * math.sin(p), cz + radius * math.cos(p)


def _claw_angles(d: HammerDims) -> np.ndarray:
    n = round(d.claw_sweep_deg / d.claw_step_deg)
    return np.linspace(0.0, d.claw_sweep_deg, n + 1)


def _claw_rings(d: HammerDims) -> tuple[np.ndarray, np.ndarray]:
    """Outer and inner boundary points (x, z) of the claw band, root to tip.

    The outer (convex) back is a circular arc of radius ``d.claw_outer_radius`` about the claw
    centre, so the hammer rolls on it without slipping when it pries a nail; the band thins
    toward the tip by moving the inner curve.
    """
    outer, inner = [], []
    for phi in _claw_angles(d):
        w = d.claw_width(float(phi))
        outer.append(d.claw_point(float(phi), d.claw_outer_radius))
        inner.append(d.claw_point(float(phi), d.claw_outer_radius - w))
    return np.array(outer), np.array(inner)


def hammer(d: HammerDims = HammerDims(), h: HandleDims = HANDLE) -> ToolModel:
    """Claw hammer: handle, neck, box head (striking face +x) and a curved, slotted claw (-x)."""
    neck = box(
        (-d.neck_half_x, -d.neck_half_y, h.half_z - 1.0),
        (d.neck_half_x, d.neck_half_y, d.head_z0 + 1.0),
    )
    head = box((d.head_x0, -d.head_half_y, d.head_z0), (d.head_x1, d.head_half_y, d.head_z1))
    outer, inner = _claw_rings(d)
    overlap = 2.0  # the claw band starts inside the head
    root = np.array([[d.head_x0 + overlap, d.head_z1], [d.head_x0 + overlap, d.head_z0]])
    claw_poly = np.vstack([root[:1], outer, inner[::-1], root[1:]])
    claw = prism_y(claw_poly, -d.claw_half_y, d.claw_half_y)

    # Slot: annular sector around y = 0 over the last ``slot_length`` of the claw (and past the
    # tip), wide enough radially to cut through the whole band.
    phi_s = d.claw_sweep_deg - math.degrees(d.slot_length / d.claw_radius)
    phi_e = d.claw_sweep_deg + 10.0
    ang = np.linspace(phi_s, phi_e, 9)
    r_in, r_out = d.claw_radius - 14.0, d.claw_radius + 14.0
    sector = [d.claw_point(float(a), r_out) for a in ang]
    sector += [d.claw_point(float(a), r_in) for a in ang[::-1]]
    half_slot = 0.5 * d.slot_width
    slot = prism_y(np.array(sector), -half_slot, half_slot)

    solid = union([handle_solid(h), neck, head, claw]) - slot

    pieces = [neck, head]
    quad_y = (-d.claw_half_y, d.claw_half_y)
    rings = list(zip(np.vstack([root[:1], outer]), np.vstack([root[1:], inner]), strict=True))
    for (o0, i0), (o1, i1) in itertools.pairwise(rings):
        quad = np.array([o0, o1, i1, i0])
        pts = [(x, y, z) for x, z in quad for y in quad_y]
        pieces.append(hull(np.array(pts)))

    phi_n = d.claw_sweep_deg - math.degrees(d.nail_inset / d.claw_radius)
    nail_x, nail_z = d.claw_point(phi_n, d.claw_band_mid(phi_n))
    pn = math.radians(phi_n)
    tip_x, tip_z = d.claw_point(d.claw_sweep_deg, d.claw_band_mid(d.claw_sweep_deg))
    pivot_x, pivot_z = d.claw_point(d.pivot_deg, d.claw_outer_radius)
    pp = math.radians(d.pivot_deg)
    zmid = 0.5 * (d.head_z0 + d.head_z1)
    features: dict[str, object] = {
        # Where the nail shank sits in the claw slot (in the slot gap, on the band centreline).
        "claw": _pt(nail_x, 0.0, nail_z),
        # Nail axis at the claw point, from the nail's point toward its head (the head rests on
        # the concave, inner side of the claw).
        "claw_nail_axis": _pt(math.sin(pn), 0.0, -math.cos(pn)),
        # Direction in which the nail slides into the slot (toward the closed end).
        "claw_slot_dir": _pt(math.cos(pn), 0.0, math.sin(pn)),
        # Centre of the claw tip (in the slot gap).
        "claw_tip": _pt(tip_x, 0.0, tip_z),
        # Crown / pivot: point on the outer (convex) curve of the claw back, at y = 0.
        "pivot": _pt(pivot_x, 0.0, pivot_z),
        "pivot_normal": _pt(-math.sin(pp), 0.0, math.cos(pp)),
        "striking_face": _pt(d.head_x1, 0.0, zmid),
        "striking_normal": _pt(1.0, 0.0, 0.0),
    }
    return ToolModel(solid=solid, pieces=pieces, features=features)


# --------------------------------------------------------------------------------------------
# Screwdriver
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScrewdriverDims:
    """Flathead screwdriver along +z (tool frame, mm); the blade edge runs along y."""

    ferrule_radius: float = 8.0
    ferrule_top_z: float = 75.0
    taper_top_z: float = 80.0
    shaft_radius: float = 4.0
    blade_start_z: float = 158.0
    tip_z: float = 170.0
    tip_thickness: float = 1.2  # along x
    blade_width: float = 7.0  # along y


def screwdriver(d: ScrewdriverDims = ScrewdriverDims(), h: HandleDims = HANDLE) -> ToolModel:
    """Screwdriver: ferrule Ø16, conical taper, Ø8 shaft and a wedge flathead tip.

    The round body is one revolved profile (no touching faces between separate solids); the
    flathead is cut by intersecting its end with a wedge prism (thin along x, 7 mm along y).
    """
    z_tip = d.tip_z
    profile_rz = np.array(
        [
            [0.0, h.half_z - 1.0],
            [d.ferrule_radius, h.half_z - 1.0],
            [d.ferrule_radius, d.ferrule_top_z],
            [d.shaft_radius, d.taper_top_z],
            [d.shaft_radius, z_tip],
            [0.0, z_tip],
        ]
    )
    body = mf.CrossSection([ccw(profile_rz)], mf.FillRule.Positive).revolve(SEGMENTS)
    r_w = d.shaft_radius + 0.5
    t = 0.5 * d.tip_thickness
    z0 = d.blade_start_z - 1.0
    wedge_xz = np.array(
        [
            [-r_w, z0],
            [r_w, z0],
            [r_w, d.blade_start_z],
            [t, z_tip],
            [-t, z_tip],
            [-r_w, d.blade_start_z],
        ]
    )
    half_w = 0.5 * d.blade_width
    big = 4.0 * d.ferrule_radius
    cutter = union(
        [
            box((-big, -big, h.half_z - 5.0), (big, big, d.blade_start_z - 0.5)),
            prism_y(wedge_xz, -half_w, half_w),
        ]
    )
    shaped = body ^ cutter
    solid = union([handle_solid(h), shaped])
    breaks = [h.half_z - 1.0, d.taper_top_z, d.blade_start_z - 0.5, z_tip]
    pieces = convex_slabs(shaped, breaks)
    features: dict[str, object] = {
        "tip": _pt(0.0, 0.0, z_tip),  # centre of the blade edge
        "tip_axis": _pt(0.0, 0.0, 1.0),
        "blade_dir": _pt(0.0, 1.0, 0.0),  # direction of the blade edge line
        "blade_width": float(d.blade_width),
        "tip_thickness": float(d.tip_thickness),
    }
    return ToolModel(solid=solid, pieces=pieces, features=features)


# --------------------------------------------------------------------------------------------
# Wrench
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WrenchDims:
    """Flat open-end wrench in the x–z plane, thickness along y (tool frame, mm)."""

    half_thickness: float = 4.0
    bar_half_width: float = 8.0
    head_radius: float = 18.0  # head Ø36
    jaw_center_z: float = 110.0
    jaw_width: float = 13.2  # for a 13 mm across-flats nut
    nut_across_flats: float = 13.0


def wrench(d: WrenchDims = WrenchDims(), h: HandleDims = HANDLE) -> ToolModel:
    """Open-end wrench: flat bar, round head Ø36 and a +z-facing jaw with a half-hex seat."""
    zc = d.jaw_center_z
    bar = box(
        (-d.bar_half_width, -d.half_thickness, h.half_z - 1.0),
        (d.bar_half_width, d.half_thickness, zc - 10.0),
    )
    head = prism_y(
        regular_polygon(d.head_radius, center=(0.0, zc)), -d.half_thickness, d.half_thickness
    )
    a = 0.5 * d.jaw_width  # half the distance between the jaw flats (along x)
    corner = d.jaw_width / math.sqrt(3.0)  # circumradius of the seat hexagon
    jaw_xz = np.array(
        [
            [0.0, zc - corner],
            [a, zc - 0.5 * corner],
            [a, zc + d.head_radius + 5.0],
            [-a, zc + d.head_radius + 5.0],
            [-a, zc - 0.5 * corner],
        ]
    )
    jaw = prism_y(jaw_xz, -d.half_thickness - 1.0, d.half_thickness + 1.0)
    solid = union([handle_solid(h), bar, head]) - jaw
    # Nut pose when engaged: nut axis (nut z) along wrench +y, nut flats (nut ±x) on the jaw faces.
    T_nut = np.eye(4)
    T_nut[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    T_nut[:3, 3] = (0.0, 0.0, zc)
    features: dict[str, object] = {
        "jaw_center": _pt(0.0, 0.0, zc),  # nut centre when engaged (in the jaw cavity)
        "nut_axis": _pt(0.0, 1.0, 0.0),
        "jaw_open_dir": _pt(0.0, 0.0, 1.0),
        "jaw_width": float(d.jaw_width),
        "T_wrench_nut": _mat(T_nut),
    }
    return ToolModel(solid=solid, pieces=[bar, head], features=features)


# --------------------------------------------------------------------------------------------
# Knife
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class KnifeDims:
    """Knife blade in the x–z plane, thickness along y, edge on the -x side (tool frame, mm)."""

    neck_half_x: float = 10.0
    neck_half_y: float = 5.0
    neck_top_z: float = 64.0
    blade_z0: float = 62.0
    blade_length: float = 110.0
    # along x, x ∈ [-20, 20]: deeper than the 30 mm handle, so the edge is the lowest point of
    # the knife when it cuts (the handle clears the sheet by 5 mm at the start of a cut)
    blade_height: float = 40.0
    spine_end_z: float = 150.0  # the spine drops from here to the point on the edge
    thickness: float = 2.5
    edge_thickness: float = 0.8
    bevel_width: float = 6.0


def knife(d: KnifeDims = KnifeDims(), h: HandleDims = HANDLE) -> ToolModel:
    """Knife: short neck and a flat blade with a single-sided bevel down to a 0.8 mm edge."""
    neck = box(
        (-d.neck_half_x, -d.neck_half_y, h.half_z - 1.0),
        (d.neck_half_x, d.neck_half_y, d.neck_top_z),
    )
    hx = 0.5 * d.blade_height
    z1 = d.blade_z0 + d.blade_length
    profile_xz = np.array([[-hx, d.blade_z0], [hx, d.blade_z0], [hx, d.spine_end_z], [-hx, z1]])
    ht, he = 0.5 * d.thickness, 0.5 * d.edge_thickness
    xb = -hx + d.bevel_width
    section_xy = np.array([[hx, -ht], [hx, ht], [xb, ht], [-hx, he], [-hx, -he], [xb, -ht]])
    blade = prism_y(profile_xz, -ht, ht) ^ prism_z(section_xy, d.blade_z0 - 1.0, z1 + 1.0)
    solid = union([handle_solid(h), neck, blade])
    features: dict[str, object] = {
        "edge_start": _pt(-hx, 0.0, d.blade_z0),
        "edge_end": _pt(-hx, 0.0, z1),
        "edge_mid": _pt(-hx, 0.0, 0.5 * (d.blade_z0 + z1)),
        "edge_normal": _pt(-1.0, 0.0, 0.0),  # the direction the edge faces
        "blade_normal": _pt(0.0, 1.0, 0.0),
    }
    return ToolModel(solid=solid, pieces=[neck, blade], features=features)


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
    at ``T_holder_tool`` (it settles ``d.clearance`` lower when it rests on the pocket floor).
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
