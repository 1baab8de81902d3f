"""plan.json: the complete record of a plan, its format as pydantic models, its JSON Schema.

:func:`plan_record` builds the record of a plan and validates it against :class:`PlanFile`;
:func:`plan_json_schema` is the JSON Schema the tests validate every written plan against,
:func:`plan_markdown` the reference ``docs/plan-format.md`` (``tooluse schema --plan``).

Frames and units: poses are world-frame unless named otherwise (``T_a_b``: frame b in frame
a, 4x4 row-major lists); ``*_xyz_qxyzw`` rows are ``[x, y, z, qx, qy, qz, qw]`` (m, unit
quaternion); joint values in rad in the order of ``arm_joints``; lengths in m, times in s.

Why one module over 400 lines: the format is one thing, its models, the record built to fit
them and the reading back (the task, the planned action) change together.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, TypeAdapter

from tooluse.constraints.forces import load_model, without_reaction
from tooluse.engine.compile import Compiled, Plan, as_jsonable
from tooluse.engine.recheck import Recheck
from tooluse.geometry.se3 import invert, matrix_to_quat_xyzw
from tooluse.model.action import ActionReference
from tooluse.model.values import Grasp, JointPath, Segment, ToolPose
from tooluse.provenance import provenance
from tooluse.spec.resolve import LoadedTask, load_task
from tooluse.spec.schema import model_tables
from tooluse.spec.urdf import spec_path_text

__all__ = [
    "PLAN_FORMAT",
    "PlanFile",
    "PlannedAction",
    "file_sha256",
    "input_files",
    "plan_json_schema",
    "plan_markdown",
    "plan_record",
    "plan_task",
    "planned_action",
    "spec_hash",
]

PLAN_FORMAT = "tooluse.plan/2"
"""The format tag of plan.json; changes when a field changes meaning or goes."""

Row4 = Annotated[list[float], Field(min_length=4, max_length=4)]
Matrix4 = Annotated[list[Row4], Field(min_length=4, max_length=4,
                                      description="4x4 homogeneous transform, rows")]
PoseRow = Annotated[list[float], Field(min_length=7, max_length=7)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True, allow_inf_nan=False)


class InputFile(_Model):
    """A file the plan depends on, with its SHA-256."""

    role: str = Field(description="task, robot, tool, scene, urdf, urdf_mesh, tool_mesh or "
                      "fixture_mesh:<fixture>")
    path: str = Field(description="the file: relative to the task file's directory when it "
                      "is below it, pybullet_data:<path> in that package, else absolute")
    sha256: str = Field(pattern="^[0-9a-f]{64}$")


class AllowedContacts(_Model):
    """Contacts allowed everywhere, beyond each segment's own."""

    robot_self: list[list[str]] = Field(description="pairs of robot links that may touch "
                                        "(the robot spec's allowed_collisions)")
    fingers_on_held_tool: list[list[str]] = Field(description="pairs allowed while the tool "
                                                  "is held: the finger links on the tool")


class Gripper(_Model):
    """The gripper along a segment."""

    state: Literal["open", "closed"]
    opening_m: float = Field(ge=0, description="distance between the pads, m")
    grasp: str | None = Field(description="the grasp variable the tool is held at (closed), "
                              "else null")


class SegmentRecord(_Model):
    """A stretch ``joint_path[start..end]`` (inclusive) of a path, planned one way."""

    kind: Literal["straight", "free", "action"] = Field(description="straight: a straight "
        "task-space motion (approach, retreat, lift, onto/off the part); free: BiRRT with "
        "shortcutting; action: path following of the tool path")
    start: int = Field(ge=0)
    end: int = Field(ge=0)
    held: bool = Field(description="the tool is in the hand at the plan's grasp")
    gripper: Gripper
    allowed_contacts: list[list[str]] = Field(description="pairs of bodies that may touch on "
        "this segment besides contacts_always_allowed (the spec's, by segment: see "
        "docs/architecture.md)")
    label: str = Field(description="what the segment does, e.g. 'lift out of the holder'")


class GraspValue(_Model):
    """The grasp G."""

    kind: Literal["grasp"]
    family: str = Field(description="the grasp set family it was drawn from")
    T_tool_ee: Matrix4 = Field(description="the end-effector frame in the tool frame")


class ToolPoseValue(_Model):
    """The tool start pose T."""

    kind: Literal["tool_pose"]
    T_world_tool: Matrix4
    candidate: int = Field(ge=0, description="which tool_start candidate it was drawn from "
                           "(0-based)")


class PathValue(_Model):
    """A joint path: an action, transit or transfer."""

    kind: Literal["action", "transit", "transfer"]
    from_: str | None = Field(alias="from", description="the named configuration it starts "
                              "at (null for the action)")
    to: str | None = Field(description="the named configuration it ends at (null for the "
                           "action)")
    joint_path: list[list[float]] = Field(description="(k, n) configurations, rad, in the "
                                          "order of arm_joints; straight joint motion between")
    segments: list[SegmentRecord]
    tool_xyz_qxyzw: list[PoseRow] = Field(description="(k, 7) the tool frame in the world at "
                                          "each configuration (in the hand when held, else "
                                          "at its rest pose)")
    frechet_m_at_action_frame: float | None = Field(None, description="the action only: "
        "discrete Fréchet distance of the action frame from the tool path, both sampled at "
        "joint steps of at most 0.005 rad, m (pose metric: position and 0.1 m/rad of "
        "rotation)")
    layers_kept: list[int] | None = Field(None, description="the action only: IK solutions "
                                          "kept per layer of the path-following graph")


class OtherValue(_Model):
    """A value of a kind this format does not know (an extension's)."""

    kind: str
    value: str = Field(description="its repr")


_VALUE_TAGS = {"grasp": "grasp", "tool_pose": "tool_pose", "action": "path",
               "transit": "path", "transfer": "path"}


def _value_tag(v: Any) -> str:
    """Which model a value is read with, by its ``kind`` (another kind: :class:`OtherValue`),
    so that an error in a path is said as the path's, not as a failed grasp."""
    kind = v.get("kind") if isinstance(v, dict) else getattr(v, "kind", None)
    return _VALUE_TAGS.get(kind, "other") if isinstance(kind, str) else "other"


Value = Annotated[Annotated[GraspValue, Tag("grasp")] | Annotated[ToolPoseValue, Tag("tool_pose")]
                  | Annotated[PathValue, Tag("path")] | Annotated[OtherValue, Tag("other")],
                  Discriminator(_value_tag)]
"""A variable's value, read by its kind."""


class VerdictRecord(_Model):
    """One constraint evaluated on one variable."""

    variable: str
    constraint: str
    ok: bool
    reason: str
    detail: dict[str, Any] = Field(description="the constraint's figures (see "
                                   "docs/spec-reference.md, Constraints)")
    seconds: float


class RecheckRecord(_Model):
    """The re-check of the plan's values (tooluse/engine/recheck.py)."""

    ok: bool
    problems: list[str]
    verdicts: list[VerdictRecord]
    frechet_m_at_action_frame: float | None = Field(description="the action's deviation "
                                                    "measured by the re-check, m")


class ExecutionStep(_Model):
    """One step of executing the plan, in order."""

    step: Literal["path", "close_gripper", "open_gripper"]
    variable: str | None = Field(description="path: the path variable; close_gripper: the "
                                 "grasp variable; open_gripper: null")
    opening_m: float | None = Field(None, description="close_gripper: the pads' distance "
                                    "on the handle, m")


class Provenance(_Model):
    """What produced the plan."""

    tooluse_version: str
    commit: str | None
    dirty: bool | None = Field(description="a tracked file outside results/ had uncommitted "
                               "changes")
    machine: dict[str, Any]
    seed: int | None
    utc: str


Six = Annotated[list[float], Field(min_length=6, max_length=6)]


class ForceScales(_Model):
    """Critical load scales at one waypoint (x the level's work wrench; >= 1 holds)."""

    C0: float = Field(ge=0, description="the grasp alone, the hand at the reference pose")
    C2: float = Field(ge=0, description="the torques alone, at the planned configuration")
    joint: float = Field(ge=0, description="one distribution for both")


class ForceReactions(_Model):
    """The part's reactions on the tool at one waypoint."""

    bilateral: list[float] = Field(description="the bilateral set's components, in the order "
                                   "of bilateral_axes (start axes at the start frame's "
                                   "origin, N or N·m)")
    contacts: dict[str, Annotated[list[float], Field(min_length=3, max_length=3)]] = Field(
        description="each contact's force on the tool, start axes, N")


class ForceWaypoint(_Model):
    """The load at one waypoint of the action, on the tool, in the contact axes (the
    end-effector frame) about the contact origin, N and N·m; null where no distribution at
    scale 1 exists."""

    hand_wrench: Six | None = Field(description="what the hand applies (the pads' sum)")
    pads: list[Six] | None = Field(description="patches: per pad (at +y, then -y) its "
                                   "normal force n, tangential t_x, t_z, in-plane moments "
                                   "m_x, m_z and torsion m_y about its centre, as "
                                   "[n, t_x, t_z, m_x, m_y, m_z]; null for another model "
                                   "or where the pads cannot hold the load (a plan made "
                                   "without the grasp checks)")
    reactions: ForceReactions | None = Field(description="what the part supplies")
    joint_torques: list[float] | None = Field(description="the arm's motor torques, N·m")
    weight: Six = Field(description="the tool's weight")
    work: Six = Field(description="the level's work wrench (with its profile factor)")
    critical_scale: ForceScales


class ForcePlan(_Model):
    """How the plan's action holds its load (tooluse.constraints.forces.force_plan): the
    distribution at scale 1 that loads the pads least, in their cones and with the joints
    within their limits."""

    grasp_model: str
    load_model: Literal["thesis", "statics"]
    grip_force_n: float
    mu: float
    pad_radius_m: float
    pad_width_m: float = Field(description="the handle's width between the pads, m")
    torque_limits: list[float]
    bilateral_axes: list[str] = Field(description="the bilateral set's components: "
                                      "f_<axis>, m_<axis> of the start frame")
    waypoints: list[ForceWaypoint]


class PlanFile(_Model):
    """plan.json, written by ``tooluse plan``. Every figure that is a time has ``seconds``
    in its key (with ``provenance.utc`` the only fields that differ between two runs of the
    same spec, seed and engine)."""

    format: Literal["tooluse.plan/2"] = Field(description="the format tag")
    task: str = Field(description="the task's name")
    task_file: str = Field(description="the task spec, absolute path")
    robot_file: str | None = Field(None, description="the robot spec, absolute path, when "
                                   "it replaced the task's robot (tooluse plan --robot)")
    spec_sha256: str = Field(pattern="^[0-9a-f]{64}$", description="SHA-256 over the "
                             "inputs' SHA-256s, in the order listed")
    inputs: list[InputFile] = Field(description="every file the plan depends on")
    wrench_level: str = Field(description="the task wrench level planned for")
    load_model: Literal["thesis", "statics"] = Field(
        "thesis", description="statics: the part reacts what its reaction allows; thesis: "
        "reaction none, the hand holds the whole wrench (tooluse plan --loads)")
    force_plan: ForcePlan | None = Field(None, description="the action's loads, pad forces, "
                                         "reactions and critical scales (when solved)")
    constraints_removed: list[str] = Field(default_factory=list, description="constraints "
                                           "taken out of the skeleton for this plan (tooluse "
                                           "plan --without: an ablation)")
    arm_joints: list[str] = Field(description="the URDF joints of joint_path's columns")
    execution_order: list[str] = Field(description="the path variables in the order they run")
    execution: list[ExecutionStep] = Field(description="the paths and the gripper between "
                                           "them, in order (empty when not solved)")
    contacts_always_allowed: AllowedContacts = Field(description="body pairs (robot, "
        "robot.<link>, tool, fixture names) that may touch on every segment")
    summary: dict[str, Any] = Field(description="what `tooluse plan --json` prints")
    values: dict[str, Value] = Field(
        description="every variable's value under its skeleton name (empty when not solved)")
    verdicts: list[VerdictRecord] = Field(description="the engine's verdicts on the final "
                                          "values")
    recheck: RecheckRecord = Field(description="the re-check; a plan is solved only when "
                                   "it is ok")
    provenance: Provenance = Field(description="code version, commit, machine, seed, time")


# --------------------------------------------------------------------------------------------
# inputs and their hash
# --------------------------------------------------------------------------------------------


def input_files(loaded: LoadedTask) -> list[tuple[str, Path]]:
    """Every file a plan of ``loaded`` depends on, with its role, in a fixed order: the four
    spec files, the URDF and every mesh it names, the tool mesh, the fixture meshes."""
    out = [("task", loaded.task_file), ("robot", loaded.robot_file),
           ("tool", loaded.tool_file), ("scene", loaded.scene_file),
           ("urdf", loaded.urdf_file)]
    out += [("urdf_mesh", p) for p in loaded.urdf.mesh_files]
    out.append(("tool_mesh", loaded.tool_mesh_file))
    out += [(f"fixture_mesh:{name}", p) for name, p in sorted(loaded.fixture_mesh_files.items())]
    return out


def file_sha256(path: Path) -> str:
    """The SHA-256 of the file at ``path`` (hex)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def spec_hash(loaded: LoadedTask) -> str:
    """SHA-256 over the SHA-256 of every input file (:func:`input_files`), in order."""
    h = hashlib.sha256()
    for _, path in input_files(loaded):
        h.update(file_sha256(path).encode())
    return h.hexdigest()


# --------------------------------------------------------------------------------------------
# the record
# --------------------------------------------------------------------------------------------


def _pose_rows(T: np.ndarray) -> list[list[float]]:
    """(k, 4, 4) poses as (k, 7) ``[x, y, z, qx, qy, qz, qw]`` rows."""
    return [[*t[:3, 3].tolist(), *matrix_to_quat_xyzw(t[:3, :3]).tolist()] for t in T]


def _segment_record(compiled: Compiled, seg: Segment, grasp: Grasp | None,
                    grasp_name: str) -> dict[str, Any]:
    world, robot = compiled.problem.world, compiled.problem.loaded.robot
    if seg.held and grasp is not None:
        gripper = {"state": "closed", "opening_m": world.grip_width(grasp.T_ee_tool),
                   "grasp": grasp_name}
    else:
        gripper = {"state": "open", "opening_m": robot.gripper.max_opening_m, "grasp": None}
    return {**seg.record(), "gripper": gripper}


def _value_record(compiled: Compiled, value: Any, kind: str, grasp: Grasp | None,
                  grasp_name: str) -> dict[str, Any]:
    if isinstance(value, Grasp):
        return {"kind": kind, "family": value.family, "T_tool_ee": value.T_tool_ee}
    if isinstance(value, ToolPose):
        return {"kind": kind, "T_world_tool": value.T_world_tool,
                "candidate": value.candidate}
    if isinstance(value, JointPath):
        world = compiled.problem.world
        T = np.repeat(world.T_world_tool_rest[None], len(value), axis=0)
        if grasp is not None:
            for seg in value.segments:
                if seg.held:
                    sl = slice(seg.start, seg.end + 1)
                    T[sl] = world.fk(value.q[sl]) @ grasp.T_ee_tool
        out: dict[str, Any] = {
            "kind": kind, "from": value.start, "to": value.end, "joint_path": value.q,
            "segments": [_segment_record(compiled, s, grasp, grasp_name)
                         for s in value.segments],
            "tool_xyz_qxyzw": _pose_rows(T)}
        if value.frechet_m is not None:
            out.update(frechet_m_at_action_frame=value.frechet_m,
                       layers_kept=list(value.layers_kept))
        return out
    return {"kind": kind, "value": repr(value)}


def _execution(compiled: Compiled, plan: Plan) -> list[dict[str, Any]]:
    """The paths in execution order, the gripper closing and opening where the tool's state
    changes between them."""
    if plan.status != "solved" or plan.assignment is None:
        return []
    graph, world = compiled.problem.graph, compiled.problem.world
    a = plan.assignment
    G = graph.the("grasp").name
    steps: list[dict[str, Any]] = []
    held = False
    for name in graph.execution:
        path: JointPath = a[name]
        first = path.segments[0].held
        if first != held:
            steps.append({"step": "close_gripper", "variable": G,
                          "opening_m": world.grip_width(a.grasp.T_ee_tool)} if first
                         else {"step": "open_gripper", "variable": None})
        steps.append({"step": "path", "variable": name})
        held = path.segments[-1].held
    if held:
        steps.append({"step": "open_gripper", "variable": None})
    return steps


def plan_record(compiled: Compiled, plan: Plan, summary: dict[str, Any],
                checked: Recheck, seed: int, forces: dict[str, Any] | None = None
                ) -> dict[str, Any]:
    """plan.json: every variable's value under its skeleton name, the execution order with
    the gripper, every verdict, the re-check, the inputs and their hash, the provenance;
    validated against :class:`PlanFile`."""
    problem = compiled.problem
    loaded, graph = problem.loaded, problem.graph
    values: dict[str, Any] = {}
    if plan.assignment is not None and plan.status == "solved":
        grasp = plan.assignment.grasp
        G = graph.the("grasp").name
        for node in graph:
            values[node.name] = _value_record(compiled, plan.assignment[node.name], node.kind,
                                              grasp, G)
    base = Path(loaded.task_file).parent
    world = problem.world
    record = as_jsonable({
        "format": PLAN_FORMAT,
        "task": loaded.task.name, "task_file": str(loaded.task_file),
        "robot_file": str(loaded.robot_file) if loaded.robot_replaced else None,
        "spec_sha256": spec_hash(loaded),
        "inputs": [{"role": role, "path": spec_path_text(p, base), "sha256": file_sha256(p)}
                   for role, p in input_files(loaded)],
        "wrench_level": problem.level,
        "load_model": load_model(loaded),
        "force_plan": forces,
        "constraints_removed": list(loaded.removed_constraints),
        "arm_joints": list(loaded.robot.arm_joints),
        "execution_order": list(graph.execution),
        "execution": _execution(compiled, plan),
        "contacts_always_allowed": {
            "robot_self": [list(p) for p in world.self_allowed],
            "fingers_on_held_tool": [["tool", f] for f in world.finger_links]},
        "summary": summary, "values": values,
        "verdicts": [v.record(name) for name, v in plan.verdicts],
        "recheck": {"ok": checked.ok, "problems": checked.problems,
                    "verdicts": [v.record(name) for name, v in checked.verdicts],
                    "frechet_m_at_action_frame": checked.frechet_m_at_action_frame},
        "provenance": provenance(seed),
    })
    PlanFile.model_validate(record)
    return record


# --------------------------------------------------------------------------------------------
# schema and reference
# --------------------------------------------------------------------------------------------


def plan_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of plan.json."""
    schema = TypeAdapter(PlanFile).json_schema(mode="validation", by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "tooluse plan.json"
    return schema


def plan_markdown() -> str:
    """The plan.json reference (``docs/plan-format.md``), generated from the models."""
    schema = plan_json_schema()
    defs: dict[str, Any] = {**schema.get("$defs", {}), "PlanFile": schema}
    lines = [
        "# plan.json format",
        "",
        "Generated by `tooluse schema --plan --markdown` from the pydantic models in",
        "`tooluse/engine/plan_file.py`; do not edit by hand (a test checks that this file is up",
        "to date). `tooluse schema --plan` prints the JSON Schema; the tests validate every plan",
        "they write against it.",
        "",
        f"Format tag: `{PLAN_FORMAT}`. Poses are world-frame unless named otherwise (`T_a_b`:",
        "frame b in frame a, 4x4 row-major lists); `*_xyz_qxyzw` rows are",
        "`[x, y, z, qx, qy, qz, qw]`; joint values in rad in the order of `arm_joints`; SI",
        "units. A path's configurations are joined by straight joint-space motions.",
        "",
    ]
    order = ["PlanFile", *sorted(n for n in defs if n != "PlanFile")]
    return "\n".join(lines + model_tables(defs, order))


@dataclass(frozen=True)
class PlannedAction:
    """A plan file's action read back: the grasp ``T_ee_tool`` (4x4, the tool frame in the
    end-effector frame), the :class:`ActionReference` of its grasp, tool pose and wrench level
    (action-frame poses, hand reference, wrenches in world axes) and the action's joint path
    (m, n), one configuration per waypoint."""

    T_ee_tool: np.ndarray
    action: ActionReference
    joint_path: np.ndarray


def planned_action(plan: PlanFile, loaded: LoadedTask) -> PlannedAction:
    """The action of ``plan`` in ``loaded`` (the task as planned: its wrench level must be
    one of the task's)."""
    g = next(v for v in plan.values.values() if isinstance(v, GraspValue))
    t = next(v for v in plan.values.values() if isinstance(v, ToolPoseValue))
    a = next(v for v in plan.values.values() if isinstance(v, PathValue) and v.kind == "action")
    T_ee_tool = invert(np.asarray(g.T_tool_ee, dtype=float))
    action = ActionReference(loaded, T_ee_tool, np.asarray(t.T_world_tool, dtype=float),
                           plan.wrench_level)
    return PlannedAction(T_ee_tool, action, np.asarray(a.joint_path, dtype=float))


def plan_task(plan: PlanFile) -> LoadedTask:
    """The task ``plan`` was made for, loaded: its task file, with the robot that replaced the
    task's own when it was planned with ``--robot``, and its load model."""
    loaded = load_task(Path(plan.task_file), robot=plan.robot_file)
    return without_reaction(loaded) if plan.load_model == "thesis" else loaded
