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
