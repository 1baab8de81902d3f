"""The robot spec: URDF, arm, end effector, gripper and its friction model (§4.1)."""

from __future__ import annotations

from typing import Annotated, Literal, get_args

import numpy as np
from pydantic import Field, PositiveFloat, field_validator, model_validator

from tooluse.spec.base import IDENTITY, Identifier, Pose, StrictModel, require_distinct

__all__ = ["GRASP_MODELS", "GraspModel", "GripperSpec", "OpeningRow", "PrismaticOpening",
           "RobotSpec", "TableOpening"]

GraspModel = Literal["one_pad", "two_pads", "soft_fingers", "patches"]
GRASP_MODELS: tuple[GraspModel, ...] = get_args(GraspModel)
"""The grasp models a gripper's ``friction_model`` names (thesis §4.1): ``one_pad``, eq. 4.1 with
the grip force N; ``two_pads``, eq. 4.1 with 2N; ``soft_fingers``, two patch contacts bounding
all six wrench components with the torsion split by the normal forces (the limit surfaces of
:mod:`tooluse.constraints.stability`); ``patches``, two patch contacts as contact wrench cones
(soft-finger friction and torsion, the centre of pressure inside each patch, the split free:
:class:`tooluse.statics.socp.Hand`, issue 20)."""


class PrismaticOpening(StrictModel):
    """Prismatic fingers that share the opening: each finger joint at ``opening / n`` (m) for
    ``n`` finger joints (the Franka Hand: two fingers, each travelling half the opening)."""

    kind: Literal["prismatic"] = Field(description="which map: 'prismatic'")

    def joint_values(self, opening_m: float, n: int) -> list[float]:
        """The ``n`` finger joint values (m) for a distance ``opening_m`` between the pads."""
        return [opening_m / n] * n


class OpeningRow(StrictModel):
    """One row of an opening table: the finger joint values that put the pads a distance
    apart."""

    opening_m: float = Field(ge=0.0, le=1.0, description="distance between the pads, m")
    positions: list[float] = Field(min_length=1, description="one value per finger joint, in "
                                   "the order of finger_joints (rad or m)")


class TableOpening(StrictModel):
    """Finger joints moved by a linkage: a table of openings and the joint values that give
    them, interpolated linearly (a four-bar gripper such as the xArm Gripper, whose six joints
    PyBullet does not couple: URDF ``<mimic>`` is ignored)."""

    kind: Literal["table"] = Field(description="which map: 'table'")
    rows: list[OpeningRow] = Field(min_length=2, description="rows in increasing opening_m")
    source: str = Field(min_length=1, description="how the table was obtained (FK of the pad "
                        "faces, measurement)")

    @model_validator(mode="after")
    def _increasing(self) -> TableOpening:
        widths = [r.opening_m for r in self.rows]
        for i in range(1, len(widths)):
            if widths[i] <= widths[i - 1]:
                raise ValueError(f"rows[{i}].opening_m: expected more than rows[{i - 1}]'s "
                                 f"{widths[i - 1]} m (rows in increasing opening), got "
                                 f"{widths[i]} m")
        sizes = {len(r.positions) for r in self.rows}
        if len(sizes) > 1:
            raise ValueError("rows: expected the same number of positions in every row, got "
                             f"{', '.join(str(len(r.positions)) for r in self.rows)}")
        return self

    def joint_values(self, opening_m: float, n: int) -> list[float]:
        """The ``n`` finger joint values for a distance ``opening_m`` between the pads:
        linear between the rows around it, the first or last row outside the table."""
        widths = np.array([r.opening_m for r in self.rows])
        table = np.array([r.positions for r in self.rows], dtype=float)
        return [float(np.interp(opening_m, widths, table[:, k])) for k in range(n)]


Opening = Annotated[PrismaticOpening | TableOpening, Field(discriminator="kind")]


class GripperSpec(StrictModel):
    """A parallel-jaw gripper with flat, circular-patch finger pads (thesis §4.1).

    The limit surface of one patch contact bounds ``[f_x, f_z, m_y]`` in the contact frame by
    ``mu N`` and ``k mu N`` with ``k = 0.6 r``. ``friction_model`` says how the two pads add up:
    ``one_pad`` uses ``N`` as in thesis eq. 4.1; ``two_pads`` uses ``2 N``, since each of the two
    pads presses on the handle with the grip force ``N``; ``soft_fingers`` bounds all six
    components: two such patches the handle's width apart, each carrying its share of the
    wrench (see :func:`tooluse.constraints.stability.limit_surface_value`).
    """

    finger_joints: list[str] = Field(
        min_length=1, description="URDF names of the finger joints (kept open/closed, not planned)"
    )
    opening: Opening = Field(
        PrismaticOpening(kind="prismatic"),
        description="how a distance between the pads maps to the finger joints: 'prismatic' "
        "(each finger joint at opening / n) or 'table' (rows of opening and joint values)")
    pad_links: list[str] | None = Field(
        None, min_length=1, description="URDF links that touch a held tool (the pads); default: "
        "the child links of the finger joints")
    max_grip_force_n: PositiveFloat = Field(le=10_000.0, description="largest grip force the "
                                            "gripper holds, N")
    grip_force_n: PositiveFloat = Field(description="commanded grip force N of eq. 4.1, N")
    max_opening_m: PositiveFloat = Field(le=1.0, description="largest distance between the "
                                         "pads, m")
    pad_radius_m: PositiveFloat = Field(le=0.1, description="radius r of the circular pad "
                                        "patch, m")
    friction_coefficient: PositiveFloat = Field(
        le=2.0, description="pad-to-tool friction coefficient mu, used unless the tool gives "
        "its own (at most 2: dry rubber on smooth solids is 0.5-1.5)"
    )
    friction_model: GraspModel = Field(
        description="one_pad: N of eq. 4.1 as in the thesis; two_pads: 2N (both pads carry N); "
        "soft_fingers: two patch contacts the handle's width apart, all six components bounded; "
        "patches: the two patches as contact wrench cones, the split between them free (the "
        "only model that shares a load with the part's reaction besides one_pad and two_pads)"
    )
    source: str = Field(
        min_length=1, description="where the numbers come from (datasheet, measurement, reasoning)"
    )

    @field_validator("finger_joints")
    @classmethod
    def _distinct_fingers(cls, names: list[str]) -> list[str]:
        require_distinct(names)
        return names

    @model_validator(mode="after")
    def _table_matches(self) -> GripperSpec:
        if isinstance(self.opening, TableOpening):
            n, got = len(self.finger_joints), len(self.opening.rows[0].positions)
            if got != n:
                raise ValueError(f"opening.rows: expected {n} positions per row (one per finger "
                                 f"joint), got {got}")
            widest = self.opening.rows[-1].opening_m
            if self.max_opening_m > widest + 1e-9:
                raise ValueError(f"max_opening_m: the opening table reaches {widest} m, got "
                                 f"{self.max_opening_m} m")
        return self

    def joint_values(self, opening_m: float) -> list[float]:
        """The finger joint values (rad or m, order of ``finger_joints``) that put the pads
        ``opening_m`` apart (before the URDF's joint limits)."""
        return self.opening.joint_values(opening_m, len(self.finger_joints))

    @model_validator(mode="after")
    def _force_within_max(self) -> GripperSpec:
        if self.grip_force_n > self.max_grip_force_n:
            raise ValueError(
                f"grip_force_n: expected at most max_grip_force_n = {self.max_grip_force_n} N, "
                f"got {self.grip_force_n} N"
            )
        return self


class RobotSpec(StrictModel):
    """A fixed-base manipulator with a parallel-jaw gripper (``kind: robot``)."""

    kind: Literal["robot"] = Field(description="file kind; always 'robot' here")
    name: Identifier = Field(description="the name tasks use to refer to this robot")
    description: str = Field("", description="free text")
    urdf: str = Field(
        description=(
            "URDF path relative to this file, or 'pybullet_data:<path>' for a file shipped "
            "with PyBullet (e.g. pybullet_data:franka_panda/panda.urdf)"
        )
    )
    base_pose: Pose = Field(IDENTITY, description="pose of the robot base in the world")
    arm_joints: list[str] = Field(min_length=1, description="URDF names of the planned joints")
    end_effector_link: str = Field(
        description="URDF link whose frame is the grasp (contact) frame: origin between the pads, "
        "y along the closing direction, z the approach direction"
    )
    end_effector_offset: Pose | None = Field(
        None, description="the grasp (contact) frame as a pose in end_effector_link, when the "
        "URDF has no link there (a TCP offset): origin between the pads, y along the closing "
        "direction, z the approach direction; tooluse adds it as a fixed link (tooluse_tcp)")
    gripper: GripperSpec
    torque_limits_nm: dict[str, PositiveFloat] = Field(
        default_factory=dict,
        description="per arm joint torque limit overrides, N·m; others come from the URDF effort",
    )
    start_configuration: list[float] = Field(
        description="arm joint positions at the start, rad (one per arm joint)"
    )
    allowed_collisions: list[tuple[str, str]] = Field(
        default_factory=list,
        description="pairs of URDF link names allowed to touch (the stock Panda has pairs "
        "in contact at q = 0)",
    )

    @model_validator(mode="after")
    def _sizes(self) -> RobotSpec:
        if len(self.start_configuration) != len(self.arm_joints):
            raise ValueError(
                f"start_configuration: expected {len(self.arm_joints)} values (one per arm "
                f"joint), got {len(self.start_configuration)}"
            )
        return self

    @field_validator("arm_joints")
    @classmethod
    def _distinct_joints(cls, arm_joints: list[str]) -> list[str]:
        require_distinct(arm_joints)
        return arm_joints

    @model_validator(mode="after")
    def _fingers_apart_from_the_arm(self) -> RobotSpec:
        both = [j for j in self.gripper.finger_joints if j in self.arm_joints]
        if both:
            raise ValueError(f"gripper.finger_joints: {', '.join(both)} is also an arm joint; "
                             "a joint is planned (arm_joints) or opens the gripper, not both")
        return self
