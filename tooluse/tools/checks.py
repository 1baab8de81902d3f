"""Printability checks and small geometric queries on meshes (units are whatever the mesh uses;
for the generated parts that is millimetres).

The queries (:func:`surface_distance`, :func:`contains`) are brute force in numpy, so they work
without optional trimesh dependencies (rtree, embree) and are fine for the few-thousand-face
meshes of this package.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

BED_MM: tuple[float, float, float] = (220.0, 220.0, 250.0)


def check_printable(mesh: trimesh.Trimesh, bed_mm: Sequence[float] = BED_MM) -> list[str]:
    """Return human-readable problems preventing ``mesh`` (mm) from printing; empty if fine.

    Checks: non-empty, finite vertices, watertight, consistent winding, a proper volume with
    positive (outward-facing) volume, and that the extents fit the bed in some axis assignment
    (sorted extents ≤ sorted bed dimensions).
    """
    problems: list[str] = []
    if len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        return ["mesh is empty"]
    if not np.all(np.isfinite(mesh.vertices)):
        problems.append("mesh has non-finite vertex coordinates")
        return problems
    if not mesh.is_watertight:
        problems.append("mesh is not watertight")
    if not mesh.is_winding_consistent:
        problems.append("mesh winding is not consistent")
    if not mesh.is_volume:
        problems.append("mesh is not a valid volume")
    volume = float(mesh.volume)
    if not volume > 0.0:
        problems.append(f"mesh volume is not positive ({volume:.6g})")
    extents = np.sort(np.asarray(mesh.extents, dtype=float))
    bed = np.sort(np.asarray(bed_mm, dtype=float))
    if np.any(extents > bed + 1e-9):
        problems.append(
            "mesh does not fit the bed: extents "
            f"{tuple(round(float(e), 3) for e in extents)} > bed {tuple(float(b) for b in bed)}"
        )
    return problems


def surface_distance(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """Unsigned distance from each point ``(n, 3)`` to the surface of ``mesh`` (brute force)."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    tris = mesh.triangles
    out = np.empty(len(pts))
    for i, p in enumerate(pts):
        closest = trimesh.triangles.closest_point(tris, np.tile(p, (len(tris), 1)))
        out[i] = float(np.min(np.linalg.norm(closest - p, axis=1)))
    return out


def winding_number(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """Generalised winding number of a closed mesh at each point (≈1 inside, ≈0 outside)."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    tris = mesh.triangles
    out = np.empty(len(pts))
    for i, p in enumerate(pts):
        a, b, c = (tris[:, k, :] - p for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ij,ij->i", a, b) * lc
            + np.einsum("ij,ij->i", b, c) * la
            + np.einsum("ij,ij->i", c, a) * lb
        )
        out[i] = float(np.sum(2.0 * np.arctan2(det, den)) / (4.0 * np.pi))
    return out


def contains(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """Boolean array: is each point strictly inside the closed ``mesh`` (winding number > 1/2)?"""
    return winding_number(mesh, points) > 0.5


def vertical_gap(upper: trimesh.Trimesh, lower: trimesh.Trimesh, chunk: int = 256) -> float:
    """How far ``upper`` can move straight down (-z) before it touches ``lower`` (both in one
    frame, same units): the least vertical distance from a vertex of either mesh to a face of
    the other above or below it (vertex-face contacts, which is how a flat-bottomed part meets
    a floor; an edge-edge first contact is not looked for). ``inf`` when nothing is below.
    Gaps down to -1e-4 (binary STL files round vertices to float32) count as touching and are
    returned as they are; a vertex deeper behind a face is not a contact from above."""

    def gaps(points: np.ndarray, mesh: trimesh.Trimesh, down: bool) -> float:
        tri = mesh.triangles
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        e0, e1 = c[:, :2] - a[:, :2], b[:, :2] - a[:, :2]
        d00, d01, d11 = (e0 * e0).sum(1), (e0 * e1).sum(1), (e1 * e1).sum(1)
        den = d00 * d11 - d01 * d01
        # a face seen edge-on from above (a wall) does not stop a vertical drop: its edges
        # belong to the faces around it
        flat = (np.abs(mesh.face_normals[:, 2]) > 1e-6) & (np.abs(den) > 1e-12)
        best = np.inf
        for P in np.array_split(points, max(1, len(points) // chunk)):
            v2 = P[:, None, :2] - a[None, :, :2]
            d20, d21 = (v2 * e0).sum(-1), (v2 * e1).sum(-1)
            with np.errstate(divide="ignore", invalid="ignore"):
                u = np.where(flat, (d11 * d20 - d01 * d21) / den, -1.0)
                v = np.where(flat, (d00 * d21 - d01 * d20) / den, -1.0)
            inside = (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1.0 + 1e-9)
            z = a[None, :, 2] + u * (c[None, :, 2] - a[None, :, 2]) + v * (b[None, :, 2]
                                                                           - a[None, :, 2])
            gap = (P[:, None, 2] - z) if down else (z - P[:, None, 2])
            gap = np.where(inside & (gap >= -1e-4), gap, np.inf)
            best = min(best, float(gap.min()))
        return best

    return min(gaps(np.asarray(upper.vertices), lower, down=True),
               gaps(np.asarray(lower.vertices), upper, down=False))
