"""The names a plan skeleton may list under ``constraints:``, and what each means.

The built-in names are part of the language (thesis §3.3-4.4); their implementations live in
:mod:`tooluse.constraints`, which takes every attribute but the check itself from here, so the
two cannot drift. Other packages add constraints through the ``tooluse.constraints``
entry-point group: an entry point names a class (or factory) taking no arguments whose
instances have the attributes of :class:`ConstraintInfo` and a ``check`` method (see
:mod:`tooluse.constraints.base`). The spec layer reads their attributes only, to validate
skeletons; it never runs them.

``guards``: the variable kinds whose ``constraints:`` list may name it. ``reads``: the kinds of
the variables whose values it needs (``self``: the variable it guards); it is checked as soon
as all of them are assigned. ``plans``: evaluating it plans a motion, so the thesis's engine
defers it until the variables that do not plan motions are assigned (§6.5). ``planned``: the
planner of the variable it guards keeps only what it accepts (the action's vertex and edge
filters, the paths' spaces), so the engine records it as holding without checking it and only
the re-check runs it (``collision_free``, ``torque``, ``stable``). An entry point that does not
set ``plans``, ``planned`` or ``description`` gets False, False and "".
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

__all__ = ["BUILTIN_CONSTRAINTS", "ENTRY_POINT_GROUP", "ConstraintInfo", "constraint_vocabulary",
           "entry_point_constraints"]

ENTRY_POINT_GROUP = "tooluse.constraints"


@dataclass(frozen=True)
class ConstraintInfo:
    """What a skeleton needs to know of a constraint name."""

    name: str
    guards: tuple[str, ...]
    reads: tuple[str, ...]
    plans: bool
    description: str
    planned: bool = False


_GT = ("grasp", "tool_pose")

BUILTIN_CONSTRAINTS: dict[str, ConstraintInfo] = {c.name: c for c in (
    ConstraintInfo(
        "C0", _GT, _GT, False,
        "Grasp stability (thesis §4.1, eq. 4.1): at every waypoint of the tool path from T, the "
        "tool's weight at its centre of mass and the task wrench at the action frame, moved to "
        "the contact frame, lie inside the pads' limit surface (the robot's friction_model: "
        "one_pad and two_pads, eq. 4.1's ellipsoid f_x²/(μN')² + f_z²/(μN')² + m_y²/(kμN')² "
        "< 1, k = 0.6 r, N' = N or 2N; soft_fingers, two such patches the handle's width "
        "apart, bounding all six components)."),
    ConstraintInfo(
        "C1", _GT, _GT, False,
        "Kinematic feasibility (§4.2): every waypoint of the end-effector path xi_T(T)·G has an "
        "IK solution within the joint limits."),
    ConstraintInfo(
        "C2", _GT, _GT, False,
        "Force feasibility (§4.3): every waypoint of the end-effector path has an IK solution "
        "(among up to 8) whose motor torques tau = g(q) - J^T w hold the task wrench and gravity "
        "within the torque limits, |tau_i| <= tau_lim_i."),
    ConstraintInfo(
        "C3", ("grasp",), ("grasp",), True,
        "Reachability (Table 6.1): the grasp on the tool at rest has a collision-free IK "
        "solution (hand open, the grasp stage's contacts allowed) with a collision-free "
        "straight retreat of grasp_approach_m along the hand's -z, and BiRRT connects the "
        "robot's start configuration to that pre-grasp (no contact allowed) within "
        "birrt_max_iterations and birrt_timeout_s."),
    ConstraintInfo(
        "collision_free", ("action", "transit", "transfer"), ("self",), False,
        "Every configuration of the path, and every edge between consecutive configurations "
        "(certified: nothing can pass between its checks), keeps planner.clearance_m from "
        "everything but the contacts allowed on its segment (the stage's on the action and "
        "the straight motions onto and off the part, the tool's holder while it is lifted out "
        "or lowered in, the robot's own allowed pairs, the fingers on a held handle).",
        planned=True),
    ConstraintInfo(
        "torque", ("action",), ("self", "grasp", "tool_pose"), False,
        "At every waypoint configuration of the action path the motor torques under the "
        "waypoint's task wrench and gravity are within the torque limits, "
        "|tau_i| <= tau_lim_i (§4.3-4.4; the path follower keeps only such configurations); "
        "with the planner's dynamic_margin also the torques of the execution's motion, at the "
        "waypoints and the segments' midpoints, within the simulators' saturation ratio less "
        "the model's reserve (the engine then checks each action it draws).",
        planned=True),
    ConstraintInfo(
        "stable", ("action",), ("self", "grasp", "tool_pose"), False,
        "At every configuration of the action path, with the hand where the configuration "
        "puts it, the pads' limit surface (as C0's) holds the tool's weight and the task "
        "wrench.", planned=True),
)}
"""The built-in constraints, by name."""


def _info(name: str, obj: Any) -> ConstraintInfo:
    """The :class:`ConstraintInfo` of a loaded entry-point constraint (ValueError when it lacks
    an attribute)."""
    missing = [a for a in ("guards", "reads", "check") if not hasattr(obj, a)]
    if missing:
        raise ValueError(f"constraint {name!r} from entry point group {ENTRY_POINT_GROUP} has "
                         f"no {', '.join(missing)}")
    return ConstraintInfo(name, tuple(obj.guards), tuple(obj.reads),
                          bool(getattr(obj, "plans", False)),
                          str(getattr(obj, "description", "") or ""),
                          bool(getattr(obj, "planned", False)))


def entry_point_constraints() -> dict[str, Any]:
    """Instances of the constraints other packages register (``tooluse.constraints`` entry
    points; a name already taken by a built-in is skipped)."""
    found: dict[str, Any] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in BUILTIN_CONSTRAINTS or ep.name in found:
            continue
        factory = ep.load()
        is_factory = isinstance(factory, type) or (callable(factory)
                                                   and not hasattr(factory, "check"))
        found[ep.name] = factory() if is_factory else factory
    return found


def constraint_vocabulary() -> dict[str, ConstraintInfo]:
    """Every constraint name a skeleton may list: the built-ins and the entry points'."""
    out = dict(BUILTIN_CONSTRAINTS)
    for name, obj in entry_point_constraints().items():
        out[name] = _info(name, obj)
    return out
