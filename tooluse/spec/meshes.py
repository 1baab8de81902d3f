"""Mesh files checked for content at validate time: they load, are not empty, have finite
vertices and (for a tool) close a volume whose mass properties are the spec's when it says
``source: mesh``. Failures are messages, never exceptions (a mesh that is a text file must be
refused here, before PyBullet or CoACD are handed it)."""

from __future__ import annotations

import functools
import stat
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from tooluse.geometry.mass import MassProperties, mass_properties

if TYPE_CHECKING:
    import trimesh

__all__ = ["MASS_TOLERANCE", "MAX_MESH_BYTES", "MeshCheck", "check_mesh", "mass_mismatch"]

MAX_MESH_BYTES = 200_000_000
"""The largest mesh file read, bytes."""
MASS_TOLERANCE = (0.02, 0.001, 0.05)
"""``source: mesh`` mass properties must agree with the mesh: mass within 2 %, the centre of
mass within 1 mm, the inertia within 5 % (Frobenius norm)."""


class MeshCheck:
    """The outcome of reading a mesh: ``mesh`` (None when unusable) and ``problem``."""

    def __init__(self, mesh: trimesh.Trimesh | None, problem: str) -> None:
        self.mesh, self.problem = mesh, problem


def check_mesh(path: Path, closed: bool) -> MeshCheck:
    """Read the mesh at ``path``: a regular file under :data:`MAX_MESH_BYTES` that trimesh
    loads as one mesh with faces and finite vertices; with ``closed``, also watertight and a
    consistently wound volume (a tool's convex decomposition and mass need one). Memoised by
    the file's path, size and modification time."""
    try:
        st = Path(path).stat()
    except OSError as exc:
        return MeshCheck(None, f"cannot read mesh {path}: {exc.strerror or exc}")
    from tooluse.spec.source import file_problem

    if not stat.S_ISREG(st.st_mode) or file_problem(Path(path), "a mesh") is not None:
        return MeshCheck(None, f"not a mesh: {path} is not a regular file (a directory, FIFO, "
                         "device or a file of /proc, /sys or /dev)")
    if st.st_size > MAX_MESH_BYTES:
        return MeshCheck(None, f"mesh too large: {path} is {st.st_size:,} bytes; at most "
                         f"{MAX_MESH_BYTES:,}")
    return _check(str(Path(path).resolve()), st.st_size, st.st_mtime_ns, closed)


@functools.lru_cache(maxsize=64)
def _check(path: str, size: int, mtime_ns: int, closed: bool) -> MeshCheck:
    import trimesh  # here, not at import: reading a results store needs no mesh library

    if size == 0:
        return MeshCheck(None, f"not a mesh: {path} is empty")
    try:
        mesh = trimesh.load_mesh(path, process=True)
    except Exception as exc:  # trimesh raises what its parsers raise: refuse, never crash
        return MeshCheck(None, f"not a mesh: trimesh cannot read {path} "
                         f"({type(exc).__name__}: {str(exc)[:120]})")
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        return MeshCheck(None, f"not a mesh: {path} holds no triangles")
    if not np.all(np.isfinite(mesh.vertices)):
        return MeshCheck(None, f"not a mesh: {path} has non-finite vertex coordinates")
    if closed and not (mesh.is_watertight and mesh.is_volume):
        return MeshCheck(None, f"mesh {path} is not watertight (a closed, consistently wound "
                         "volume): a tool's mass and collision parts need one")
    return MeshCheck(mesh, "")


def mass_mismatch(mesh: trimesh.Trimesh, scale_m: float, density: float, infill: float,
                  mass_kg: float, com_m: np.ndarray, inertia: np.ndarray) -> str:
    """What of the given mass properties disagrees with the mesh's (beyond
    :data:`MASS_TOLERANCE`), or ``""``."""
    mp: MassProperties = mass_properties(mesh, density, infill, scale_m)
    m_tol, c_tol, i_tol = MASS_TOLERANCE
    if abs(mass_kg - mp.mass_kg) > m_tol * mp.mass_kg:
        return (f"mass_kg {mass_kg:g} kg disagrees with the mesh: its volume "
                f"{mp.volume_m3:.4g} m^3 x density {density:g} kg/m^3 x infill {infill:g} = "
                f"{mp.mass_kg:.5g} kg (source: mesh; within {m_tol:.0%})")
    if float(np.linalg.norm(np.asarray(com_m) - mp.com_m)) > c_tol:
        return (f"com_m {list(com_m)} disagrees with the mesh's centre of mass "
                f"{np.round(mp.com_m, 6).tolist()} m (source: mesh; within {c_tol * 1e3:g} mm)")
    ref = np.asarray(mp.inertia_kg_m2)
    if float(np.linalg.norm(np.asarray(inertia) - ref)) > i_tol * float(np.linalg.norm(ref)):
        return (f"inertia_kg_m2 disagrees with the mesh's {np.round(ref, 9).tolist()} kg·m^2 "
                f"(source: mesh; within {i_tol:.0%})")
    return ""
