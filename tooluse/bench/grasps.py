"""Experiment ``grasps``: thesis Table 6.1 (which grasps satisfy C0-C3), Table 6.6 (the time to
evaluate each) and the binding sweep, on the same sampled grasps.

One trial is one grasp G drawn from the task's grasp set with the trial's seed. Tool start
poses T are drawn from the same seed, up to the task's ``n_tool_poses`` (thesis §6.1: "we
sample up to 10 tool starting positions T and state that the kinematic and force constraints
are satisfied if the heuristic succeeds for any T"); C0, which reads T here as in the
engines, is judged the same way. C0, C1 and C2 are evaluated pose after pose until each has
held once (or the poses run out); C3 reads G only. Each check goes through
:func:`~tooluse.constraints.base.evaluate`, the engines' one way to run a constraint, which
times it; C1 and C2 share the pair's IK table, so their times are reported together
("C1 and C2", as Table 6.6 does). Table 6.1 is at the reference level (``hard``). Beside C0
under the robot's grasp model, ``C0_by_model`` says whether C0 would hold (for some T) under
each grasp model (:data:`~tooluse.constraints.stability.MODELS`), so that the table can show
the thesis's eq. 4.1 (``one_pad``) next to ours.

The binding sweep scales the task wrench of the reference level (``hard``) by each of
``scales`` and asks, on the same grasp, tool poses and IK solutions, whether C0 and C2 still
hold for some T (:meth:`WaypointTable.under` recomputes the torques without solving IK again),
and whether all four do: where each force constraint starts to bind for this robot and
gripper.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from tooluse.bench.experiment import Context, Draft, Experiment, Outcome, Selection, Sized
from tooluse.bench.record import Result, TrialSpec
from tooluse.constraints.base import evaluate
from tooluse.constraints.feasibility import c2_from_table
from tooluse.constraints.stability import MODELS, c0_stable, c0_values
from tooluse.constraints.table import WaypointTable, ik_table
from tooluse.model.action import ActionReference, action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.samplers import sample_grasp, sample_tool_start
from tooluse.model.values import ToolPose
from tooluse.spec.resolve import LoadedTask

__all__ = ["EXPERIMENT", "SCALES", "Binding", "GraspSeconds", "GraspsExperiment", "GraspsResult",
           "scaled_levels"]

SCALES = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
"""Multiples of the reference level's wrench in the binding sweep (issue 11: 0 to 16 x hard)."""

_GRASP_STREAM, _TOOL_POSE_STREAM = 0, 1


def scaled_levels(loaded: LoadedTask, reference: str,
                  scales: tuple[float, ...]) -> tuple[LoadedTask, list[str]]:
    """A copy of ``loaded`` with one more wrench level per scale: ``reference``'s wrench
    times the scale, named ``x<scale>``; and those names in the order of ``scales``."""
    spec = loaded.task.wrench
    ref = spec.levels[reference]
    names = [f"x{s:g}" for s in scales]
    levels = dict(spec.levels)
    for name, s in zip(names, scales, strict=True):
        levels[name] = ref.model_copy(update={"wrench": tuple(s * float(v) for v in ref.wrench)})
    task = loaded.task.model_copy(update={"wrench": spec.model_copy(update={"levels": levels})})
    return dataclasses.replace(loaded, task=task), names


class GraspSeconds(Result):
    """Time to evaluate each grasp constraint (s), as Table 6.6 groups them."""

    C0: float = Field(ge=0)
    C1C2: float = Field(ge=0, description="C1 and C2 together (they share the IK table)")
    C3: float = Field(ge=0)


class Binding(Result):
    """The binding sweep of one grasp: per scale of the reference level's wrench, whether C0,
    C2 and all four constraints hold (for any of the tool poses)."""

    reference_level: str
    scales: list[float]
    C0: list[bool]
    C2: list[bool]
    All: list[bool]

    @model_validator(mode="after")
    def _one_per_scale(self) -> Binding:
        if not len(self.C0) == len(self.C2) == len(self.All) == len(self.scales):
            raise ValueError("C0, C2 and All need one value per scale")
        return self


class GraspsResult(Result):
    """One grasp G: which constraints it satisfies (C1 and C2 for any of up to
    ``n_tool_poses`` tool poses, thesis §6.1), C0 under each grasp model, the times and the
    reasons of those that fail ("" when it holds)."""

    grasp: str = Field(description="the grasp family's name")
    tool_poses_tried: int = Field(ge=1)
    C0: bool
    C1: bool
    C2: bool
    C3: bool
    C0_by_model: dict[str, bool] = Field(description="C0 (for any T) under each grasp model")
    seconds: GraspSeconds
    reasons: dict[str, str]
    binding: Binding


class GraspsExperiment(Experiment):
    name = "grasps"
    description = ("Table 6.1 and 6.6, binding sweep: per task, grasps sampled from the grasp "
                   "set; which satisfy C0-C3, how long each check takes, and C0/C2/All as the "
                   "wrench is scaled")
    Result = GraspsResult
    time_limit_s = 120.0
    size = Sized(full=500, quick=3)
    aliases = ("timing", "binding")

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        out = []
        for task_file in sel.tasks:
            params: dict[str, Any] = {"n_grasps": n, "scales": list(SCALES),
                                      "reference_level": "hard"}
            if sel.quick:
                params["n_tool_poses"] = 2
            out += [Draft(str(task_file), "", i, params) for i in range(n)]
        return out

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        levels = ctx.loaded(spec.task_file, spec.robot).task.wrench
        reference = str(spec.params.get("reference_level", "hard"))
        if reference not in levels.levels:
            reference = levels.default
        # Table 6.1 at the reference level
        compiled = ctx.compiled(spec.task_file, reference, spec.robot)
        problem, constraints = compiled.problem, compiled.constraints
        loaded = problem.loaded
        graph = problem.graph
        g_name, t_name = graph.the("grasp").name, graph.the("tool_pose").name
        n_poses = int(spec.params.get("n_tool_poses", problem.params.n_tool_poses))
        scales = tuple(float(s) for s in spec.params.get("scales", SCALES))

        grasp = sample_grasp(loaded, np.random.default_rng([spec.seed, _GRASP_STREAM]))
        memo: dict[Any, Any] = {}
        held = {"C0": False, "C1": False, "C2": False}
        c0_by_model = dict.fromkeys(MODELS, False)
        seconds = {"C0": 0.0, "C1C2": 0.0, "C3": 0.0}
        reasons = {"C0": "", "C1": "", "C2": "", "C3": ""}
        pairs: list[Assignment] = []
        for i in range(n_poses):
            T = ToolPose(sample_tool_start(
                loaded, np.random.default_rng([spec.seed, _TOOL_POSE_STREAM, i])), i)
            a = Assignment(graph, memo=memo).assign(g_name, grasp).assign(t_name, T)
            pairs.append(a)
            values = c0_values(loaded, action_reference(problem, a), MODELS)  # C0's, memoised
            c0_by_model = {m: c0_by_model[m] or values[m] < 1.0 for m in MODELS}
            for name in ("C0", "C1", "C2"):
                if held[name]:
                    continue
                v, _ = evaluate(problem, constraints, a, t_name, name)
                seconds["C1C2" if name != "C0" else "C0"] += v.seconds
                held[name] = v.ok
                reasons[name] = "" if v.ok else v.reason
            if all(held.values()) and all(c0_by_model.values()):
                break
        a0 = pairs[0]
        v3, _ = evaluate(problem, constraints, a0, g_name, "C3")
        seconds["C3"] = v3.seconds
        reasons["C3"] = "" if v3.ok else v3.reason

        binding = self._binding(problem, loaded, reference, scales, grasp, pairs, n_poses,
                                spec, held["C1"] and v3.ok)
        return Outcome(GraspsResult(
            grasp=grasp.family, tool_poses_tried=len(pairs), C0=held["C0"], C1=held["C1"],
            C2=held["C2"], C3=v3.ok, C0_by_model=c0_by_model, seconds=GraspSeconds(**seconds),
            reasons=reasons, binding=binding))

    @staticmethod
    def _binding(problem: Any, loaded: LoadedTask, reference: str, scales: tuple[float, ...],
                 grasp: Any, pairs: list[Assignment], n_poses: int, spec: TrialSpec,
                 kinematic: bool) -> Binding:
        """C0, C2 and All at each scale of the reference wrench, for any of the tool poses
        (those tried above first, then the rest of the ``n_poses``)."""
        scaled, names = scaled_levels(loaded, reference, scales)
        graph = problem.graph
        g_name, t_name = graph.the("grasp").name, graph.the("tool_pose").name
        poses = [a.tool_pose for a in pairs]
        for i in range(len(poses), n_poses):
            poses.append(ToolPose(sample_tool_start(
                loaded, np.random.default_rng([spec.seed, _TOOL_POSE_STREAM, i])), i))
        memo: dict[Any, Any] = pairs[0].memo if pairs else {}

        def base(k: int) -> WaypointTable:
            a = Assignment(graph, memo=memo).assign(g_name, grasp).assign(t_name, poses[k])
            return ik_table(problem, a)  # memoised: the table C1 and C2 used

        c0, c2 = [], []
        for name in names:
            ok0 = ok2 = False
            for k, T in enumerate(poses):
                action = ActionReference(scaled, grasp.T_ee_tool, T.T_world_tool, name)
                ok0 = ok0 or c0_stable(scaled, action).ok
                ok2 = ok2 or c2_from_table(base(k).under(action)).ok
                if ok0 and ok2:
                    break
            c0.append(ok0)
            c2.append(ok2)
        return Binding(reference_level=reference, scales=list(scales), C0=c0, C2=c2,
                       All=[a and b and kinematic for a, b in zip(c0, c2, strict=True)])


EXPERIMENT = GraspsExperiment()
