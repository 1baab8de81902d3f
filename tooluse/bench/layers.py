"""Experiment ``layers``: thesis Table 6.3, the IK solutions per layer of the path follower's
layered graph that pass the torque check at each wrench level.

One trial is one (G, T) pair with feasible IK along the tool path (drawn from the trial's seed
until every waypoint has an IK solution passing the action's filters at the task's default
level: :func:`tooluse.bench.follow.feasible_pair`, the pairs the path follower is given). The
layered graph has up to ``ik_solutions_per_layer`` IK solutions per waypoint (thesis §6.2:
ten); at each of the task's wrench levels (none, easy, hard), a solution passes when every
joint's static torque ``|g(q) - J^T w| / tau_lim <= 1`` (the torque check of C2 and of the
action's ``torque`` constraint, :meth:`Problem.torque_ratios`), the IK solutions being the same
at every level (:meth:`WaypointTable.under`).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, NonNegativeInt, model_validator

from tooluse.bench.experiment import (
    Context,
    Draft,
    Experiment,
    Outcome,
    Selection,
    Sized,
    TrialFailed,
)
from tooluse.bench.follow import feasible_pair
from tooluse.bench.record import Params, Result, TrialSpec
from tooluse.constraints.table import WaypointTable
from tooluse.errors import ToolUseError
from tooluse.model.action import ActionReference
from tooluse.model.seeds import content_seed
from tooluse.spec.resolve import load_task

__all__ = ["EXPERIMENT", "LayersExperiment", "LayersResult"]


class LayersParams(Params):
    """A layers trial's parameters: (G, T) pairs, IK solutions per layer, the levels."""

    pairs: int = Field(ge=1)
    ik_solutions_per_layer: int = Field(ge=1)
    levels: list[str] = Field(min_length=1)


class LayersResult(Result):
    """One (G, T) pair: the IK solutions found per layer (waypoint), and per wrench level how
    many of them pass the torque check."""

    grasp: str = Field(description="the grasp family's name")
    tool_pose_index: int = Field(ge=0, description="the tool pose's index among those drawn")
    waypoints: int = Field(ge=0)
    ik_solutions: list[NonNegativeInt] = Field(description="IK solutions found per layer, up to "
                                    "ik_solutions_per_layer")
    levels: list[str]
    passing: dict[str, list[NonNegativeInt]] = Field(
        description="level -> solutions per layer passing the torque check")

    @model_validator(mode="after")
    def _counts_agree(self) -> LayersResult:
        """A layer per waypoint; no more solutions pass at a level than were found; a count
        for every level."""
        n = len(self.ik_solutions)
        if n != self.waypoints:
            raise ValueError(f"ik_solutions has {n} layers for {self.waypoints} waypoints")
        if sorted(self.passing) != sorted(self.levels):
            raise ValueError(f"passing is given for {sorted(self.passing)}, the levels are "
                             f"{self.levels}")
        for level, row in self.passing.items():
            if len(row) != n or any(p > k for p, k in zip(row, self.ik_solutions, strict=True)):
                raise ValueError(f"passing[{level!r}]: expected {n} counts, each at most the "
                                 "layer's ik_solutions")
        return self


class LayersExperiment(Experiment):
    name = "layers"
    description = ("Table 6.3: per task, (G, T) pairs with feasible IK; IK solutions per layer "
                   "passing the torque check at each wrench level")
    Result = LayersResult
    Params = LayersParams
    time_limit_s = 120.0
    size = Sized(full=10, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        out = []
        for t in sel.tasks:
            task = load_task(t, robot=sel.robot).task
            params = {"pairs": n, "ik_solutions_per_layer": task.planner.ik_solutions_per_layer,
                      "levels": list(task.wrench.levels)}
            out += [Draft(str(t), "", i, params) for i in range(n)]
        return out

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        compiled = ctx.compiled(spec.task_file, robot=spec.robot)
        problem = compiled.problem
        loaded = problem.loaded
        try:
            a = feasible_pair(compiled, np.random.default_rng(spec.seed))
        except ToolUseError as exc:
            raise TrialFailed(str(exc), "C2") from None
        G, T = a.grasp, a.tool_pose
        k = int(spec.params.get("ik_solutions_per_layer", problem.params.ik_solutions_per_layer))
        levels = list(spec.params.get("levels", loaded.task.wrench.levels))
        base = WaypointTable(problem, G, ActionReference(loaded, G.T_ee_tool, T.T_world_tool,
                                                       levels[0]),
                             content_seed("layers", G.key, T.key), max_solutions=k)
        m = len(base)
        found = [len(base.row(i).solutions) for i in range(m)]
        passing = {}
        for level in levels:
            table = base.under(ActionReference(loaded, G.T_ee_tool, T.T_world_tool, level))
            passing[level] = [int(np.sum(table.row(i).ratio <= 1.0)) for i in range(m)]
        return Outcome(LayersResult(grasp=G.family, tool_pose_index=T.candidate, waypoints=m,
                                    ik_solutions=found, levels=levels, passing=passing))


EXPERIMENT = LayersExperiment()
