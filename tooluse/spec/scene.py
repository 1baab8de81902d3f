"""The scene spec: fixed bodies (table, tool holder, part rig) and where the tool rests."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, NonNegativeFloat, PositiveFloat, field_validator, model_validator

from tooluse.spec.base import (
    IDENTITY,
    Identifier,
    MeshRef,
    Pose,
    StrictModel,
    Vec3,
    require_distinct,
)

__all__ = ["BoxShape", "CylinderShape", "Fixture", "MeshShape", "SceneSpec", "ToolRest"]


class MeshShape(StrictModel):
    """A fixture shaped by a mesh file (STL), e.g. a printed holder or part rig."""

    type: Literal["mesh"]
    mesh: MeshRef = Field(description="mesh file (.stl or .obj) relative to the scene file, "
                          "or tooluse:<name> for a built-in mesh (e.g. "
                          "tooluse:holder_screwdriver.stl)")
    scale: PositiveFloat = Field(0.001, description="metres per mesh unit (0.001 for mm)")
    collision: Literal["exact", "convex_hull"] = Field(
        "exact", description="collision geometry: exact (the triangle mesh, concavities and "
        "all; a distance query near it costs ~1 ms) or convex_hull (its convex hull: "
        "conservative, nothing that is outside the hull touches the mesh, and fast; use it "
        "when nothing needs to enter the part's concavities, or only what may touch it)")


class BoxShape(StrictModel):
    """A box centred on the fixture frame."""

    type: Literal["box"]
    size_m: Vec3 = Field(description="edge lengths [x, y, z], m")

    @model_validator(mode="after")
    def _positive(self) -> BoxShape:
        if min(self.size_m) <= 0:
            raise ValueError(f"size_m: expected three positive lengths, got {list(self.size_m)}")
        return self


class CylinderShape(StrictModel):
    """A cylinder centred on the fixture frame, axis along its z."""

    type: Literal["cylinder"]
    radius_m: PositiveFloat = Field(description="radius, m")
    length_m: PositiveFloat = Field(description="length along z, m")


Shape = Annotated[MeshShape | BoxShape | CylinderShape, Field(discriminator="type")]


class Fixture(StrictModel):
    """A body fixed in the world."""

    name: Identifier = Field(description="name used by tasks (TSR references, allowed contacts)")
    pose: Pose = Field(IDENTITY, description="pose of the fixture frame in the world")
    shape: Shape = Field(description="geometry: {type: mesh|box|cylinder, ...}")
    frames: dict[Identifier, Pose] = Field(
        default_factory=dict,
        description="named frames on the fixture, in the fixture frame (e.g. the nail head); "
        "tasks refer to them as '<fixture>.<frame>'",
    )


class ToolRest(StrictModel):
    """Where the tool waits before it is grasped and where it is put back."""

    fixture: Identifier = Field(description="the fixture (holder) the tool rests in")
    pose: Pose = Field(description="pose of the tool frame in that fixture's frame")
    lift_m: NonNegativeFloat = Field(0.0, description="how far the tool rises straight up "
                                     "(world z) to leave its holder, and sinks to enter it, m; "
                                     "planners move it along this line")


class SceneSpec(StrictModel):
    """The robot's workcell (``kind: scene``)."""

    kind: Literal["scene"] = Field(description="file kind; always 'scene' here")
    name: Identifier = Field(description="the name tasks use to refer to this scene")
    description: str = Field("", description="free text")
    fixtures: list[Fixture] = Field(min_length=1, description="fixed bodies")
    tool_rest: ToolRest

    @field_validator("fixtures")
    @classmethod
    def _unique_names(cls, fixtures: list[Fixture]) -> list[Fixture]:
        require_distinct([f.name for f in fixtures])
        return fixtures

    @model_validator(mode="after")
    def _rest_on_a_fixture(self) -> SceneSpec:
        seen = {f.name for f in self.fixtures}
        if self.tool_rest.fixture not in seen:
            raise ValueError(
                f"tool_rest.fixture: expected one of the fixtures ({', '.join(sorted(seen))}), "
                f"got '{self.tool_rest.fixture}'"
            )
        return self

    def frame_pose(self, ref: str) -> np.ndarray:
        """World pose (4x4) of fixture ``<fixture>`` or of its named frame ``<fixture>.<frame>``."""
        name, _, frame = ref.partition(".")
        fixture = next(f for f in self.fixtures if f.name == name)
        T = fixture.pose.matrix()
        return T @ fixture.frames[frame].matrix() if frame else T
