"""The task spec: grasp set, tool start TSR, tool path, wrench levels, plan skeleton
(:mod:`tooluse.spec.skeleton`), planner parameters."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import (
    Field,
    NonNegativeFloat,
    PositiveFloat,
    PositiveInt,
    field_validator,
    model_validator,
)

from tooluse.geometry.paths import arc_path, line_path, roll_contacts, roll_path, screw_path
from tooluse.spec.base import TSR, Identifier, Pose, StrictModel, Vec3, require_distinct
from tooluse.spec.reaction import ReactionSpec
from tooluse.spec.skeleton import (
    CONFIGURATIONS,
    CONSTRAINTS_BY_KIND,
    PATH_ENDS,
    Skeleton,
    Stage,
    Variable,
)

__all__ = [
    "CONFIGURATIONS",
    "CONSTRAINTS_BY_KIND",
    "PATH_ENDS",
    "ArcPath",
    "GraspTSR",
    "LinePath",
    "PlannerParams",
    "RollPath",
    "ScrewPath",
    "Skeleton",
    "Stage",
    "TaskSpec",
    "ToolStart",
    "Variable",
    "WaypointsPath",
    "WrenchLevel",
    "WrenchSpec",
]


class GraspTSR(StrictModel):
    """One family of grasps: a TSR chain from the handle frame to the end-effector frame."""

    name: Identifier = Field(description="name of this family, e.g. face_px_up")
    chain: list[TSR] = Field(min_length=1, description="TSR chain; reference frame: the handle "
                             "frame; end frame: the robot's end-effector (contact) frame")


class ToolStart(StrictModel):
    """The set of tool start poses T (thesis §3.2) as a TSR chain on an action frame."""

    relative_to: str = Field(description="fixture name, or '<fixture>.<frame>' for a named frame")
    action_frame: Identifier = Field(description="the tool action frame the chain places")
    chain: list[TSR] = Field(min_length=1, description="TSR chain whose end frame is the action "
                             "frame at the start of the tool path")


MAX_STEPS = 1000
"""The most increments a tool path may have (each waypoint is a layer of the path-following
graph; 1000 take minutes to follow)."""


def _nonzero(v: tuple[float, float, float], what: str) -> tuple[float, float, float]:
    if float(np.linalg.norm(v)) < 1e-9:
        raise ValueError(f"expected a nonzero {what} vector, got {list(v)}")
    return v


class _Steps(StrictModel):
    steps: PositiveInt = Field(10, le=MAX_STEPS,
                               description="number of increments; waypoints = steps + 1")


class WaypointsPath(StrictModel):
    """Explicit waypoints of the action frame relative to its start pose."""

    type: Literal["waypoints"]
    waypoints: list[Pose] = Field(min_length=2, description="poses relative to the start pose; "
                                  "the first is normally the identity")

    def poses(self) -> np.ndarray:
        """Waypoints as an array (n, 4, 4) in the start frame."""
        return np.stack([p.matrix() for p in self.waypoints])


class ArcPath(_Steps):
    """Rotation of the action frame about a fixed pivot line (e.g. a hammer prying a nail)."""

    type: Literal["arc"]
    axis: Vec3 = Field(description="rotation axis in the start frame (normalised on use)")
    point: Vec3 = Field(description="a point on the pivot line in the start frame, m")
    angle_rad: float = Field(description="signed rotation angle (right-hand rule), rad")

    _axis = field_validator("axis")(classmethod(lambda cls, v: _nonzero(v, "axis")))

    def poses(self) -> np.ndarray:
        return arc_path(self.axis, self.point, self.angle_rad, self.steps)


class LinePath(_Steps):
    """Straight translation of the action frame (e.g. a knife slicing across a block)."""

    type: Literal["line"]
    direction: Vec3 = Field(description="direction in the start frame (normalised on use)")
    length_m: PositiveFloat = Field(le=2.0, description="distance travelled, m (at most 2 m: "
                                    "an arm's reach)")

    _direction = field_validator("direction")(classmethod(
        lambda cls, v: _nonzero(v, "direction")))

    def poses(self) -> np.ndarray:
        return line_path(self.direction, self.length_m, self.steps)


class ScrewPath(_Steps):
    """Rotation about an axis with advance along it (a screwdriver or a nut on its thread)."""

    type: Literal["screw"]
    axis: Vec3 = Field(description="screw axis in the start frame (normalised on use)")
    point: Vec3 = Field((0.0, 0.0, 0.0), description="a point on the axis, start frame, m")
    angle_rad: float = Field(description="signed rotation angle (right-hand rule), rad")
    pitch_m: float = Field(description="advance along the axis per full turn (2*pi rad), m; "
                           "signed")

    _axis = field_validator("axis")(classmethod(lambda cls, v: _nonzero(v, "axis")))

    def poses(self) -> np.ndarray:
        advance = self.pitch_m * self.angle_rad / (2.0 * np.pi)
        return screw_path(self.axis, self.point, self.angle_rad, advance, self.steps)


class RollPath(_Steps):
    """A circular profile of the tool rolling without slipping on the part (a claw hammer's
    curved back rocking on the block as it pries a nail)."""

    type: Literal["roll"]
    axis: Vec3 = Field(description="rolling axis in the start frame (normalised on use)")
    center: Vec3 = Field(description="centre of the circular profile in the start frame, m")
    contact: Vec3 = Field(description="point of the profile touching the part at the start, "
                          "start frame, m")
    angle_rad: float = Field(description="signed rolling angle about the axis, rad")

    _axis = field_validator("axis")(classmethod(lambda cls, v: _nonzero(v, "axis")))

    def poses(self) -> np.ndarray:
        return roll_path(self.axis, self.center, self.contact, self.angle_rad, self.steps)

    def contacts(self) -> np.ndarray:
        """The point touching the part at each waypoint, start frame (m), (steps + 1, 3)."""
        return roll_contacts(self.axis, self.center, self.contact, self.angle_rad, self.steps)


ToolPath = Annotated[
    WaypointsPath | ArcPath | LinePath | ScrewPath | RollPath, Field(discriminator="type")
]


class WrenchLevel(StrictModel):
    """One reference wrench bound, with the physics behind the numbers."""

    wrench: tuple[float, float, float, float, float, float] = Field(
        description="[f_x, f_y, f_z, m_x, m_y, m_z] that the part exerts on the tool at the "
        "action frame origin, N and N·m: with a reaction, the work (what the part resists "
        "the motion with); with reaction: none, everything the hand holds besides the tool's "
        "weight"
    )
    profile: list[NonNegativeFloat] | None = Field(
        None, min_length=2, description="a factor per waypoint of the tool path on the wrench "
        "(a nail's pull falling as it comes out); default: 1 at every waypoint")
    source: str = Field(min_length=1, description="source or calculation of the numbers")


class WrenchSpec(StrictModel):
    """Task wrench bounds with named levels (thesis §6.2: none, easy, hard)."""

    expressed_in: Literal["start", "action"] = Field(
        "start",
        description="start: axes of the action frame at the start pose (fixed to the part); "
        "action: axes of the moving action frame",
    )
    levels: dict[Identifier, WrenchLevel] = Field(min_length=1, description="named levels")
    default: Identifier = Field(description="the level planned for unless another is chosen")
    reaction: ReactionSpec | None = Field(
        None, description="what the part and its fixture can push back with "
        "(tooluse.spec.reaction): bilateral axes and contacts with friction; none: the hand "
        "holds the whole wrench (the thesis's model)")

    @field_validator("reaction", mode="before")
    @classmethod
    def _none(cls, v: object) -> object:
        return None if v == "none" else v

    @model_validator(mode="after")
    def _default_known(self) -> WrenchSpec:
        if self.default not in self.levels:
            raise ValueError(
                f"default: expected one of the levels ({', '.join(sorted(self.levels))}), "
                f"got '{self.default}'"
            )
        return self


class PlannerParams(StrictModel):
    """Planner parameters; the defaults are the thesis's values where it states them."""

    n_tool_poses: PositiveInt = Field(10, le=1000, description="tool poses T drawn per grasp: the "
                                      "constraints that read T hold for a grasp when they "
                                      "hold for one of them (thesis §6.1: 'for up to 10 "
                                      "samples of T'); T is that one")
    ik_solutions_per_layer: PositiveInt = Field(10, le=1000, description="IK solutions per "
                                                "layer of the path-following graph (§6.2)")
    birrt_timeout_s: PositiveFloat = Field(10.0, le=3600.0, description="BiRRT planning "
                                           "budget, s (thesis §6.5)")
    birrt_max_iterations: PositiveInt = Field(
        1000, le=1_000_000, description="BiRRT iterations (Algorithm 1's loop) before it "
        "gives up, whichever of this and birrt_timeout_s comes first: a budget that ends "
        "the same way on any machine (tooluse bench birrt reports the iterations its "
        "problems take)")
    shortcut_timeout_s: NonNegativeFloat = Field(1.0, le=3600.0,
                                                 description="shortcutting budget, s")
    birrt_step_rad: float = Field(0.05, ge=1e-3, le=1.0, description="BiRRT Extend step, "
                                  "rad (1 mrad to 1 rad)")
    goal_sample_probability: float = Field(0.1, ge=0.0, le=1.0,
                                           description="P_sample of Algorithm 1")
    clearance_m: PositiveFloat = Field(
        1e-4, le=0.05, description="the least distance (m) a path keeps between bodies that "
        "may not touch (collision geometry; a pair that both move, robot links or the held "
        "tool and the arm, twice this); every edge is certified to keep it "
        "(docs/architecture.md, 'certified edges')")
    frechet_tolerance_m: PositiveFloat = Field(0.01, le=0.5, description="largest accepted "
                                               "discrete Fréchet deviation of the tool's "
                                               "action frame along xi_a from the tool path, "
                                               "sampled at joint steps of at most 0.005 rad, m")
    grasp_approach_m: NonNegativeFloat = Field(0.05, le=0.5, description="the hand approaches and "
                                               "leaves a grasp along its approach axis (z) over "
                                               "this distance, m")
    tool_approach_m: NonNegativeFloat = Field(0.02, le=0.5, description="the tool approaches T and "
                                              "leaves the action's end along the action frame's "
                                              "z (out of the part) over this distance, m")
    include_arm_gravity: bool = Field(True, description="C2 adds the arm's own gravity g(q) "
                                      "to J^T w (false: the thesis's J^T w alone)")
    dynamic_margin: bool = Field(True, description="the action's torque constraint keeps in "
                                 "reserve the torques the execution's motion adds, "
                                 "|M(q) qdd + C(q, qd) qd| over the timing law's accelerations "
                                 "and velocities, also at each segment's midpoint, within the "
                                 "simulators' saturation ratio of the limits less a reserve "
                                 "for the model's error (tooluse.model.timing: "
                                 "SATURATION_RATIO, MODEL_RESERVE); the engine then "
                                 "checks each action it draws (false: the static torques "
                                 "at the waypoints within the limits, as the thesis)")
    max_samples: PositiveInt = Field(500, le=1_000_000,
                                     description="largest number of (G, T) samples per plan")
    time_budget_s: PositiveFloat = Field(60.0, le=86_400.0,
                                         description="wall-time budget of one plan, s")


class TaskSpec(StrictModel):
    """A tool-use task (``kind: task``)."""

    kind: Literal["task"] = Field(description="file kind; always 'task' here")
    name: Identifier = Field(description="task name, e.g. hammer_pulling")
    description: str = Field("", description="free text")
    robot: str = Field(description="robot name (a file robots/<name>.yaml next to the task) or "
                       "a path to a robot file")
    tool: str = Field(description="tool name (tools/<name>.yaml) or a path to a tool file")
    scene: str = Field(description="scene name (scenes/<name>.yaml) or a path to a scene file")
    grasp_set: list[GraspTSR] = Field(min_length=1, description="the grasp set G: a union of TSR "
                                      "chains on the handle (§5: grasps along each face)")
    tool_start: ToolStart
    tool_path: ToolPath = Field(description="the tool path xi_T relative to T: "
                                "{type: waypoints|arc|line|screw|roll, ...}")
    wrench: WrenchSpec
    skeleton: Skeleton
    planner: PlannerParams = Field(default_factory=PlannerParams)

    @field_validator("grasp_set")
    @classmethod
    def _unique_grasp_names(cls, grasp_set: list[GraspTSR]) -> list[GraspTSR]:
        require_distinct([g.name for g in grasp_set])
        return grasp_set

    def waypoint_count(self) -> int:
        """The number of waypoints of the tool path."""
        path = self.tool_path
        return len(path.waypoints) if isinstance(path, WaypointsPath) else path.steps + 1
