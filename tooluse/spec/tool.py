"""The tool spec: mesh, material, mass properties, the common handle and action frames."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, PositiveFloat, field_validator

from tooluse.spec.base import IDENTITY, Identifier, MeshRef, Pose, StrictModel, Vec3

__all__ = ["ActionFrame", "Handle", "MassProperties", "Material", "ToolSpec"]


class Material(StrictModel):
    """What the printed tool is made of; mass = density x infill x mesh volume."""

    name: str = Field(description="material name, e.g. PLA")
    density_kg_m3: PositiveFloat = Field(description="density of the solid material, kg/m^3")
    infill: float = Field(1.0, gt=0.0, le=1.0, description="solid fraction of the print, (0, 1]")
    source: str = Field(min_length=1, description="where the density comes from")


class MassProperties(StrictModel):
    """Mass, centre of mass and inertia of the tool, in the tool frame (SI units)."""

    mass_kg: PositiveFloat = Field(le=100.0, description="mass, kg (a hand tool: at most "
                                   "100 kg)")
    com_m: Vec3 = Field(description="centre of mass in the tool frame, m")
    inertia_kg_m2: tuple[
        tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]
    ] = Field(description="3x3 inertia about the centre of mass, tool-frame axes, kg·m^2")
    source: Literal["mesh", "measured"] = Field(
        description="mesh: computed from the mesh and the material (checked by the tests); "
        "measured: weighed and measured on the printed tool"
    )

    @field_validator("inertia_kg_m2")
    @classmethod
    def _symmetric(cls, inertia: tuple[tuple[float, ...], ...]) -> tuple[tuple[float, ...], ...]:
        I = inertia  # noqa: E741
        for i in range(3):
            for j in range(i + 1, 3):
                if abs(I[i][j] - I[j][i]) > 1e-12 + 1e-6 * abs(I[i][j]):
                    raise ValueError(f"expected a symmetric matrix, got [{i}][{j}] != [{j}][{i}]")
            if I[i][i] <= 0:
                raise ValueError(f"expected positive diagonal entries, got [{i}][{i}] = {I[i][i]}")
        # a rigid body's principal moments obey the triangle inequality (each at most the sum
        # of the other two: I_x + I_y = integral of x^2 + y^2 + 2 z^2 dm >= I_z, and so on)
        import numpy as np

        moments = np.linalg.eigvalsh(np.asarray(I, dtype=float))
        a, b, c = sorted(float(m) for m in moments)
        if a <= 0 or c > (a + b) * (1 + 1e-6):
            raise ValueError(f"not the inertia of a rigid body: principal moments {a:.4g}, "
                             f"{b:.4g}, {c:.4g} kg·m^2 break the triangle inequality (each at "
                             "most the sum of the other two) or are not all positive")
        return inertia


class Handle(StrictModel):
    """The rectangular-prism handle shared by all tools; grasps are defined on its faces."""

    pose: Pose = Field(IDENTITY, description="pose of the handle frame (box centre) in the tool "
                       "frame; the handle's long axis is its z axis")
    size_m: Vec3 = Field(description="box size [x, y, z] in the handle frame, m")

    @field_validator("size_m")
    @classmethod
    def _positive(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if min(v) <= 0:
            raise ValueError(f"expected three positive lengths, got {list(v)}")
        return v


class ActionFrame(StrictModel):
    """A frame on the tool where it acts on the part (claw, tip, jaw, edge)."""

    pose: Pose = Field(description="pose of the action frame in the tool frame")
    description: str = Field("", description="what this frame is and how its axes point")


class ToolSpec(StrictModel):
    """A hand tool with the common handle (``kind: tool``)."""

    kind: Literal["tool"] = Field(description="file kind; always 'tool' here")
    name: Identifier = Field(description="the name tasks use to refer to this tool")
    description: str = Field("", description="free text")
    mesh: MeshRef = Field(description="mesh file (STL) relative to this file, in the tool frame, "
                      "or tooluse:<name> for a built-in mesh")
    mesh_scale: PositiveFloat = Field(
        0.001, description="metres per mesh unit (0.001: the STL is in millimetres)"
    )
    material: Material
    mass: MassProperties
    handle: Handle
    action_frames: dict[Identifier, ActionFrame] = Field(
        min_length=1, description="named action frames"
    )
    finger_friction: PositiveFloat | None = Field(
        None, description="friction coefficient between this tool's handle and the finger pads; "
        "overrides the gripper's when given"
    )
