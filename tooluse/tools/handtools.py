"""Parametric models of the four printable tools: hammer, screwdriver, wrench and knife.

Everything in this module is in **millimetres**; solids are built with the primitives of
:mod:`tooluse.tools.primitives` (manifold3d booleans), so every result is a closed, consistently
wound 2-manifold.

Frames
------
Tool frame (``hammer``, ``screwdriver``, ``wrench``, ``knife``):
    origin at the centre of the common handle, +z along the handle axis toward the working end.
    The handle is the box ``x ∈ [-15, 15], y ∈ [-10, 10], z ∈ [-60, 60]``; nothing else of the
    tool is inside ``|x| ≤ 23, |y| ≤ 18, z ∈ [-60, 60]`` (8 mm finger clearance around the four
    long faces). All working-end geometry is at ``z ≥ 60``.

Nothing is random, so builds are deterministic.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from tooluse.tools.primitives import (
    HANDLE,
    SEGMENTS,
    HandleDims,
    ToolModel,
    _mat,
    _pt,
    box,
    convex_slabs,
    cross_section,
    handle_solid,
    hull,
    prism_y,
    prism_z,
    regular_polygon,
    union,
)

__all__ = [
    "HammerDims",
    "KnifeDims",
    "ScrewdriverDims",
    "WrenchDims",
    "hammer",
    "knife",
    "screwdriver",
    "wrench",
]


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
    body = cross_section(profile_rz).revolve(SEGMENTS)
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
