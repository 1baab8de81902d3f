"""The task spec: grasp set, tool start TSR, tool path, wrench levels, plan skeleton, planner.

The plan skeleton follows thesis Fig. 3.2: decision variables (grasp G, tool start pose T, and
the paths xi_g, xi_m, xi_a, xi_p), their dependencies, the constraints guarding each, and the
stages that group them with the contacts allowed in each stage.
"""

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

from tooluse.geometry.paths import arc_path, line_path, roll_path, screw_path
from tooluse.spec.base import TSR, Identifier, Pose, StrictModel, Vec3, require_distinct
from tooluse.spec.vocabulary import BUILTIN_CONSTRAINTS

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


class _Steps(StrictModel):
    steps: PositiveInt = Field(10, description="number of increments; waypoints = steps + 1")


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

    def poses(self) -> np.ndarray:
        return arc_path(self.axis, self.point, self.angle_rad, self.steps)


class LinePath(_Steps):
    """Straight translation of the action frame (e.g. a knife slicing across a block)."""

    type: Literal["line"]
    direction: Vec3 = Field(description="direction in the start frame (normalised on use)")
    length_m: PositiveFloat = Field(description="distance travelled, m")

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

    def poses(self) -> np.ndarray:
        return roll_path(self.axis, self.center, self.contact, self.angle_rad, self.steps)


ToolPath = Annotated[
    WaypointsPath | ArcPath | LinePath | ScrewPath | RollPath, Field(discriminator="type")
]


class WrenchLevel(StrictModel):
    """One reference wrench bound, with the physics behind the numbers."""

    wrench: tuple[float, float, float, float, float, float] = Field(
        description="[f_x, f_y, f_z, m_x, m_y, m_z] that the part exerts on the tool at the "
        "action frame origin, N and N·m"
    )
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

    @model_validator(mode="after")
    def _default_known(self) -> WrenchSpec:
        if self.default not in self.levels:
            raise ValueError(
                f"default: expected one of the levels ({', '.join(sorted(self.levels))}), "
                f"got '{self.default}'"
            )
        return self


VariableKind = Literal["grasp", "tool_pose", "transit", "transfer", "action"]
Configuration = Literal["start", "grasp", "action_start", "action_end"]

#: Named robot configurations a path variable may start or end at.
CONFIGURATIONS: dict[str, str] = {
    "start": "the robot's start configuration (robot spec)",
    "grasp": "the hand at the grasp G on the tool resting in its holder: a collision-free IK "
             "solution (hand open, the grasp stage's contacts allowed) whose straight retreat "
             "of grasp_approach_m along the hand's -z is collision-free",
    "action_start": "the first configuration of the action path (the tool at T)",
    "action_end": "the last configuration of the action path",
}

#: The named configurations a path of each kind may run between (the hand is empty on a
#: transit, so the tool rests in its holder; it holds the tool on a transfer).
PATH_ENDS: dict[str, tuple[str, ...]] = {
    "transit": ("start", "grasp"),
    "transfer": ("grasp", "action_start", "action_end"),
}

#: Which built-in constraints may guard which kind of variable (entry-point constraints
#: declare their own; see :mod:`tooluse.spec.vocabulary`).
CONSTRAINTS_BY_KIND: dict[str, tuple[str, ...]] = {
    kind: tuple(c.name for c in BUILTIN_CONSTRAINTS.values() if kind in c.guards)
    for kind in ("grasp", "tool_pose", "action", "transit", "transfer")
}


class Variable(StrictModel):
    """A decision variable of the plan skeleton."""

    name: Identifier = Field(description="variable name, e.g. G, T, xi_g")
    kind: VariableKind = Field(
        description="grasp (sampled from grasp_set), tool_pose (sampled from tool_start), "
        "transit (BiRRT, hand empty), transfer (BiRRT, tool held), action (force-aware path "
        "following of the tool path)"
    )
    depends_on: list[Identifier] = Field(default_factory=list, description="variables this one "
                                         "is conditioned on")
    constraints: list[Identifier] = Field(
        default_factory=list, description="constraints guarding this variable: built-in C0, "
        "C1, C2, C3 (grasp; C0-C2 also tool_pose), collision_free (action, transit, "
        "transfer), torque, stable (action), or one registered in the tooluse.constraints "
        "entry-point group; see 'Constraints' below. Only these run, and the re-check checks "
        "the same", json_schema_extra={"examples": [list(BUILTIN_CONSTRAINTS)]})
    from_: Configuration | None = Field(None, alias="from", description="start configuration of a "
                                        "transit or transfer path")
    to: Configuration | None = Field(None, description="end configuration of a transit or "
                                     "transfer path")

    @field_validator("constraints", "depends_on")
    @classmethod
    def _distinct(cls, names: list[str]) -> list[str]:
        require_distinct(names)
        return names

    @model_validator(mode="after")
    def _fits_kind(self) -> Variable:
        ends = PATH_ENDS.get(self.kind)
        if ends is not None:
            if self.from_ is None or self.to is None:
                raise ValueError(f"a {self.kind} variable needs both 'from' and 'to' (one of "
                                 f"{', '.join(ends)})")
            for what, end in (("from", self.from_), ("to", self.to)):
                if end not in ends:
                    raise ValueError(f"{what}: a {self.kind} path runs between "
                                     f"{', '.join(ends)}, got '{end}'")
            if self.from_ == self.to:
                raise ValueError(f"from and to: expected two different configurations, got "
                                 f"'{self.to}' twice")
        elif self.from_ is not None or self.to is not None:
            raise ValueError(f"a {self.kind} variable takes no 'from' or 'to'")
        return self


class Stage(StrictModel):
    """A stage of the plan: the variables solved in it and the contacts allowed during it."""

    name: Identifier
    variables: list[Identifier] = Field(min_length=1, description="variables of this stage")
    allowed_contacts: list[tuple[str, str]] = Field(
        default_factory=list,
        description="pairs of bodies that may touch in this stage: 'tool', 'robot', "
        "'robot.<link>', or a fixture name",
    )


class Skeleton(StrictModel):
    """The plan skeleton: variables, their dependencies and constraints, and the stages."""

    variables: list[Variable] = Field(min_length=1)
    stages: list[Stage] = Field(min_length=1)

    @field_validator("variables")
    @classmethod
    def _unique_names(cls, variables: list[Variable]) -> list[Variable]:
        require_distinct([v.name for v in variables])
        return variables

    @model_validator(mode="after")
    def _consistent(self) -> Skeleton:
        names = [v.name for v in self.variables]
        known = set(names)
        for v in self.variables:
            for d in v.depends_on:
                if d not in known:
                    raise ValueError(f"variable '{v.name}': depends_on names '{d}'; "
                                     f"valid: {', '.join(names)}")
        self._check_acyclic()
        for kind in ("grasp", "tool_pose", "action"):
            n = sum(v.kind == kind for v in self.variables)
            if n != 1:
                raise ValueError(f"variables: expected exactly one variable of kind {kind}, "
                                 f"got {n}")
        self._check_dependencies()
        staged: dict[str, str] = {}
        for s in self.stages:
            for name in s.variables:
                if name not in known:
                    raise ValueError(f"stage '{s.name}': unknown variable '{name}'; "
                                     f"valid: {', '.join(names)}")
                if name in staged:
                    raise ValueError(f"variable '{name}' is in stages '{staged[name]}' and "
                                     f"'{s.name}'; expected exactly one stage")
                staged[name] = s.name
        missing = [n for n in names if n not in staged]
        if missing:
            raise ValueError(f"variables {', '.join(missing)} are in no stage")
        return self

    def _check_acyclic(self) -> None:
        deps = {v.name: v.depends_on for v in self.variables}
        state: dict[str, int] = {}

        def visit(n: str, trail: list[str]) -> None:
            if state.get(n) == 2:
                return
            if state.get(n) == 1:
                cycle = [*trail[trail.index(n):], n]
                raise ValueError(f"dependencies form a cycle: {' -> '.join(cycle)}")
            state[n] = 1
            for d in deps[n]:
                visit(d, [*trail, n])
            state[n] = 2

        for n in deps:
            visit(n, [])

    def ancestors(self, name: str) -> set[str]:
        """Every variable ``name`` depends on, directly or not (the graph is acyclic)."""
        deps = {v.name: v.depends_on for v in self.variables}
        out: set[str] = set()
        todo = list(deps[name])
        while todo:
            d = todo.pop()
            if d not in out:
                out.add(d)
                todo += deps[d]
        return out

    def _check_dependencies(self) -> None:
        """What each kind needs to be assigned before it: the grasp is the root; the tool pose
        follows nothing but the grasp; the action needs the grasp and the tool pose; a path
        needs the variables its ends are configurations of (the grasp for ``grasp`` and for
        every transfer, which holds the tool; the action for ``action_start``/``action_end``)."""
        name_of = {v.kind: v.name for v in self.variables}
        for v in self.variables:
            up = self.ancestors(v.name)
            if v.kind == "grasp" and v.depends_on:
                raise ValueError(f"variable '{v.name}': the grasp is the root of the graph and "
                                 f"depends on nothing; got depends_on {v.depends_on}")
            if v.kind == "tool_pose" and set(v.depends_on) - {name_of["grasp"]}:
                raise ValueError(f"variable '{v.name}': a tool pose depends on nothing or on "
                                 f"the grasp '{name_of['grasp']}'; got depends_on "
                                 f"{v.depends_on}")
            need: dict[str, str] = {}
            if v.kind == "action":
                need = {"grasp": "it holds the tool at the grasp",
                        "tool_pose": "its tool path starts at the tool pose"}
            elif v.kind == "transfer":
                need = {"grasp": "it holds the tool at the grasp"}
            if v.from_ == "grasp" or v.to == "grasp":
                need["grasp"] = "it runs to or from the grasp configuration"
            if {v.from_, v.to} & {"action_start", "action_end"}:
                need["action"] = "it runs to or from an end of the action path"
            for kind, why in need.items():
                if name_of[kind] not in up:
                    raise ValueError(f"variable '{v.name}': expected it to depend on "
                                     f"'{name_of[kind]}' (kind {kind}), since {why}; add it "
                                     f"to depends_on")

    def variable(self, name: str) -> Variable:
        """The variable called ``name``."""
        return next(v for v in self.variables if v.name == name)


class PlannerParams(StrictModel):
    """Planner parameters; the defaults are the thesis's values where it states them."""

    n_tool_poses: PositiveInt = Field(10, description="tool poses T drawn per grasp: the "
                                      "constraints that read T hold for a grasp when they "
                                      "hold for one of them (thesis §6.1: 'for up to 10 "
                                      "samples of T'); T is that one")
    ik_solutions_per_layer: PositiveInt = Field(10, description="IK solutions per layer of the "
                                                "path-following graph (§6.2)")
    birrt_timeout_s: PositiveFloat = Field(10.0, description="BiRRT planning budget, s")
    shortcut_timeout_s: NonNegativeFloat = Field(1.0, description="shortcutting budget, s")
    birrt_step_rad: PositiveFloat = Field(0.05, description="BiRRT Extend step, rad")
    goal_sample_probability: float = Field(0.1, ge=0.0, le=1.0,
                                           description="P_sample of Algorithm 1")
    collision_resolution_rad: PositiveFloat = Field(0.02, description="edge collision-check "
                                                    "resolution, rad")
    frechet_tolerance_m: PositiveFloat = Field(0.01, description="largest accepted discrete "
                                               "Fréchet deviation of xi_a from the reference, m")
    grasp_approach_m: NonNegativeFloat = Field(0.05, description="the hand approaches and "
                                               "leaves a grasp along its approach axis (z) over "
                                               "this distance, m")
    tool_approach_m: NonNegativeFloat = Field(0.02, description="the tool approaches T and "
                                              "leaves the action's end along the action frame's "
                                              "z (out of the part) over this distance, m")
    include_arm_gravity: bool = Field(True, description="C2 adds the arm's own gravity g(q) "
                                      "to J^T w (false: the thesis's J^T w alone)")
    max_samples: PositiveInt = Field(500, description="largest number of (G, T) samples per plan")
    time_budget_s: PositiveFloat = Field(60.0, description="wall-time budget of one plan, s")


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
