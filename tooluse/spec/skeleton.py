"""The plan skeleton of a task: decision variables, their dependencies and guarding
constraints, and the stages that group them with the contacts allowed in each.

After thesis Fig. 3.2: the grasp G, the tool start pose T, the action xi_a and the paths (xi_g,
xi_m, xi_p in the built-in tasks), any names. What the validator refuses here is what the
engines could not execute: a variable of a kind without the variables it needs before it, a
path between configurations its kind cannot run between, a constraint listed twice. Which
constraint names exist and which kinds they guard is checked against the vocabulary
(:mod:`tooluse.spec.vocabulary`) when the task is loaded (:mod:`tooluse.spec.resolve`).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from tooluse.spec.base import Identifier, StrictModel, require_distinct
from tooluse.spec.vocabulary import BUILTIN_CONSTRAINTS

__all__ = ["CONFIGURATIONS", "CONSTRAINTS_BY_KIND", "PATH_ENDS", "Skeleton", "Stage",
           "Variable"]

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
        description="pairs of bodies that may touch in this stage ('tool', 'robot', "
        "'robot.<link>', or a fixture name), where the task needs it: along the action, on "
        "the straight motions of the stage's paths onto and off the part (at action_start "
        "and action_end), and, for the grasp's stage, at the grasp configuration and its "
        "approach and retreat; never on the free (BiRRT) part of a path",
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

    @field_validator("stages")
    @classmethod
    def _unique_stages(cls, stages: list[Stage]) -> list[Stage]:
        require_distinct([s.name for s in stages])
        return stages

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
