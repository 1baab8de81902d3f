"""Mass properties of a closed triangle mesh of uniform density."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import trimesh

__all__ = ["MassProperties", "mass_properties"]


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body properties in SI units, expressed in the mesh frame.

    ``inertia_kg_m2`` is the 3×3 inertia tensor about the centre of mass ``com_m``, with axes
    parallel to the mesh frame.
    """

    mass_kg: float
    com_m: np.ndarray
    inertia_kg_m2: np.ndarray
    volume_m3: float


def mass_properties(mesh: trimesh.Trimesh, density_kg_m3: float, infill: float = 1.0,
                    scale_m: float = 0.001) -> MassProperties:
    """Mass, COM and inertia of a closed mesh whose units are ``scale_m`` metres (0.001: mm).

    ``infill`` (0, 1] scales the density uniformly (a crude model of a partly filled print that
    ignores shells). ``volume_m3`` is the geometric (solid) volume. Raises ValueError for a
    mesh that is not a closed, consistently wound volume of positive volume.
    """
    import trimesh  # when used: reading a store needs no mesh library

    if density_kg_m3 <= 0.0:
        raise ValueError("density must be positive")
    if not 0.0 < infill <= 1.0:
        raise ValueError("infill must be in (0, 1]")
    if not mesh.is_volume:
        raise ValueError("mesh is not a closed, consistently wound volume")
    props = trimesh.triangles.mass_properties(mesh.triangles, density=1.0)
    volume = float(props.volume)  # mesh units^3
    if volume <= 0.0:
        raise ValueError("mesh has non-positive volume (inverted winding?)")
    rho = density_kg_m3 * infill
    inertia = np.asarray(props.inertia, dtype=float) * scale_m**5 * rho
    return MassProperties(
        mass_kg=volume * scale_m**3 * rho,
        com_m=np.asarray(props.center_mass, dtype=float) * scale_m,
        inertia_kg_m2=0.5 * (inertia + inertia.T),
        volume_m3=volume * scale_m**3,
    )
