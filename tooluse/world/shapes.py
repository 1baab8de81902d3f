"""Collision geometry from meshes: convex decomposition (CoACD) with an on-disk cache.

PyBullet collides moving bodies as convex hulls, so a concave tool (a hammer's claw, a
wrench's jaw, a screwdriver's taper) needs a compound of convex parts to be faithful. We run
CoACD (Wei et al., SIGGRAPH 2022) once per mesh and parameter set and cache the result as an OBJ
(one ``o`` object per convex part) under ``$TOOLUSE_CACHE`` (default ``~/.cache/tooluse``), keyed
by the mesh bytes and the parameters. PyBullet's built-in VHACD was tried first: it merges the
screwdriver's taper and shaft into one hull that overreaches the mesh by 6 mm; CoACD at
threshold 0.02 stays within 1.5 mm on every built-in tool (1.25 mm at the hammer's claw; a
test checks it). Static fixtures
need no decomposition: they are loaded as exact triangle meshes.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

__all__ = ["DecompositionParams", "cache_dir", "convex_decomposition", "read_obj_parts"]


@dataclass(frozen=True)
class DecompositionParams:
    """CoACD settings: concavity ``threshold`` (relative to the mesh size) and ``seed``."""

    threshold: float = 0.02
    seed: int = 0


def cache_dir() -> Path:
    """Where generated collision geometry is cached (not part of the repository)."""
    return Path(os.environ.get("TOOLUSE_CACHE", Path.home() / ".cache" / "tooluse"))


def convex_decomposition(mesh_file: Path, params: DecompositionParams | None = None) -> Path:
    """An OBJ file of convex parts covering ``mesh_file`` (same units as the mesh)."""
    import coacd
    import trimesh  # when used: reading a store needs no mesh library

    params = params or DecompositionParams()
    data = Path(mesh_file).read_bytes()
    key = hashlib.sha256(data + json.dumps(asdict(params), sort_keys=True).encode()).hexdigest()
    out = cache_dir() / "coacd" / f"{key[:32]}.obj"
    if out.is_file():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    mesh = trimesh.load_mesh(mesh_file)
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(mesh.vertices, mesh.faces), threshold=params.threshold,
                            seed=params.seed)
    if not parts:
        raise RuntimeError(f"convex decomposition produced no parts for {mesh_file}")
    lines, offset = [], 1
    for i, (verts, faces) in enumerate(parts):
        lines.append(f"o part_{i}")
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in verts]
        lines += [f"f {a + offset} {b + offset} {c + offset}" for a, b, c in faces]
        offset += len(verts)
    tmp_out = out.with_name(out.name + f".{os.getpid()}.tmp")
    tmp_out.write_text("\n".join(lines) + "\n")
    tmp_out.replace(out)  # atomic, so parallel workers never read half a file
    return out


def read_obj_parts(path: Path) -> list[np.ndarray]:
    """The vertex arrays (k_i, 3) of each object (``o`` line) of an OBJ file."""
    verts: list[list[float]] = []
    parts: list[list[int]] = []
    for line in Path(path).read_text().splitlines():
        if line.startswith("o "):
            parts.append([])
        elif line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f ") and parts:
            parts[-1].extend(int(t.split("/")[0]) - 1 for t in line.split()[1:])
    V = np.asarray(verts, dtype=float)
    return [V[sorted(set(p))] for p in parts if p]
