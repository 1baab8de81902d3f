"""Experiment ``grasps``: thesis Table 6.1 (which grasps satisfy C0-C3), Table 6.6 (the time to
evaluate each) and every grasp's critical load scales (issue 20), on the same sampled grasps.

One trial is one grasp G drawn from the task's grasp set with the trial's seed. Tool start
poses T are drawn from the same seed, up to the task's ``n_tool_poses`` (thesis §6.1: "we
sample up to 10 tool starting positions T and state that the kinematic and force constraints
are satisfied if the heuristic succeeds for any T"); C0, which reads T here as in the
engines, is judged the same way. C0, C1 and C2 are evaluated pose after pose until each has
held once (or the poses run out); C3 reads G only. Each check goes through
:func:`~tooluse.constraints.base.evaluate`, the engines' one way to run a constraint, which
times it; C1 and C2 share the pair's IK table, so their times are reported together
("C1 and C2", as Table 6.6 does). The verdicts are at the reference level (``hard``) under
the task's loads.

The critical load scales replace a sweep over a grid of scales: for every tool pose (all
``n_tool_poses``) the force problem's ``s*`` (:mod:`tooluse.constraints.forces`, x the
reference level's work wrench) of C0 (the grasp alone, at the reference poses), C2 (the
torques alone: at each waypoint the best of the IK table's solutions) and both jointly; a
grasp's ``s*`` is the best over its tool poses, the least over the waypoints. Under both load
models: ``statics`` (the task's reaction) and ``thesis`` (``reaction: none``), and C0 under
every grasp model with the thesis's loads. A grasp holds a level whose work is ``c`` x the
reference's when its ``s* >= c``: Table 6.1 at every level, and the fraction of grasps
holding at every scale, are read off these.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import numpy as np
from pydantic import Field

from tooluse.bench.experiment import Context, Draft, Experiment, Outcome, Selection, Sized
from tooluse.bench.record import Params, Result, TrialSpec
from tooluse.constraints.base import evaluate
from tooluse.constraints.forces import LOAD_MODELS, grasp_scales, torque_scales, without_reaction
from tooluse.constraints.stability import MODELS
from tooluse.constraints.table import WaypointTable, ik_table
from tooluse.model.action import ActionReference
from tooluse.model.assignment import Assignment
from tooluse.model.problem import Problem
from tooluse.model.samplers import sample_grasp, sample_tool_start
from tooluse.model.values import Grasp, ToolPose
from tooluse.spec.resolve import LoadedTask

__all__ = ["EXPERIMENT", "GraspSeconds", "GraspsExperiment", "GraspsResult", "Scales",
           "level_scales", "scaled_levels"]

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


def level_scales(loaded: LoadedTask, reference: str) -> dict[str, float]:
    """Each level whose work wrench (and profile) is a multiple ``c >= 0`` of ``reference``'s:
    ``c`` (to 1e-6 relative), so that a grasp holds it when its ``s* >= c``."""
    levels = loaded.task.wrench.levels
    ref = levels[reference]
    r = np.asarray(ref.wrench, dtype=float)
    out = {}
    for name, lv in levels.items():
        w = np.asarray(lv.wrench, dtype=float)
        c = float(w @ r / (r @ r)) if r @ r > 0 else 0.0
        same_profile = (lv.profile or None) == (ref.profile or None) or not np.any(w)
        if c >= 0 and same_profile and np.allclose(w, c * r, rtol=1e-6, atol=1e-9):
            out[name] = round(c, 9)
    return out


class GraspSeconds(Result):
    """Time to evaluate each grasp constraint (s), as Table 6.6 groups them."""

    C0: float = Field(ge=0)
    C1C2: float = Field(ge=0, description="C1 and C2 together (they share the IK table)")
    C3: float = Field(ge=0)


class Scales(Result):
    """A grasp's critical load scales (x the reference level's work wrench; the best over its
    tool poses): C0 (the grasp alone), C2 (the torques alone), ``joint`` (one distribution for
    both) and ``All`` (``joint`` where C1 and C3 hold, else 0)."""

    C0: float = Field(ge=0)
    C2: float = Field(ge=0)
    joint: float = Field(ge=0)
    All: float = Field(ge=0)


class GraspsParams(Params):
    """A grasps trial's parameters: grasps drawn, tool poses tried per grasp (absent in
    stores made before it was a parameter: the experiment's default) and the reference
    level."""

    n_grasps: int = Field(ge=1)
    n_tool_poses: int | None = Field(None, ge=1)
    reference_level: str


class GraspsResult(Result):
    """One grasp G: which constraints it satisfies (C1 and C2 for any of up to
    ``n_tool_poses`` tool poses, thesis §6.1) at the reference level, the times and the
    reasons of those that fail ("" when it holds), and its critical load scales."""

    grasp: str = Field(description="the grasp family's name")
    tool_poses_tried: int = Field(ge=1)
    C0: bool
    C1: bool
    C2: bool
    C3: bool
    seconds: GraspSeconds
    reasons: dict[str, str]
    reference_level: str = Field(description="the level the verdicts and scales refer to")
    level_scales: dict[str, float] = Field(description="each level whose work is a multiple "
                                           "of the reference level's: that multiple")
    scales: dict[Literal["statics", "thesis"], Scales] = Field(
        description="the critical load scales by load model")
    C0_scale_by_model: dict[str, float] = Field(
        description="C0's critical load scale under each grasp model, the thesis's loads")


class GraspsExperiment(Experiment):
    name = "grasps"
    description = ("Table 6.1 and 6.6, critical load scales: per task, grasps sampled from the "
                   "grasp set; which satisfy C0-C3, how long each check takes, and the largest "
                   "multiple of the work wrench each holds (C0, C2, both; statics and the "
                   "thesis's loads)")
    Result = GraspsResult
    Params = GraspsParams
    time_limit_s = 120.0
    size = Sized(full=500, quick=3)
    aliases = ("timing", "binding", "scales")

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        out = []
        for task_file in sel.tasks:
            params: dict[str, Any] = {"n_grasps": n, "reference_level": "hard"}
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

        grasp = sample_grasp(loaded, np.random.default_rng([spec.seed, _GRASP_STREAM]))
        memo: dict[Any, Any] = {}
        held = {"C0": False, "C1": False, "C2": False}
        seconds = {"C0": 0.0, "C1C2": 0.0, "C3": 0.0}
        reasons = {"C0": "", "C1": "", "C2": "", "C3": ""}
        pairs: list[Assignment] = []
        for i in range(n_poses):
            T = ToolPose(sample_tool_start(
                loaded, np.random.default_rng([spec.seed, _TOOL_POSE_STREAM, i])), i)
            a = Assignment(graph, memo=memo).assign(g_name, grasp).assign(t_name, T)
            pairs.append(a)
            for name in ("C0", "C1", "C2"):
                if held[name]:
                    continue
                v, _ = evaluate(problem, constraints, a, t_name, name)
                seconds["C1C2" if name != "C0" else "C0"] += v.seconds
                held[name] = v.ok
                reasons[name] = "" if v.ok else v.reason
            if all(held.values()):
                break
        a0 = pairs[0]
        v3, _ = evaluate(problem, constraints, a0, g_name, "C3")
        seconds["C3"] = v3.seconds
        reasons["C3"] = "" if v3.ok else v3.reason

        poses = [a.tool_pose for a in pairs]
        for i in range(len(poses), n_poses):
            poses.append(ToolPose(sample_tool_start(
                loaded, np.random.default_rng([spec.seed, _TOOL_POSE_STREAM, i])), i))
        tables = [ik_table(problem, Assignment(graph, memo=memo).assign(g_name, grasp)
                           .assign(t_name, T)) for T in poses]
        kinematic = held["C1"] and v3.ok
        scales, by_model = _scales(problem, grasp, poses, tables, kinematic)
        return Outcome(GraspsResult(
            grasp=grasp.family, tool_poses_tried=len(pairs), C0=held["C0"], C1=held["C1"],
            C2=held["C2"], C3=v3.ok, seconds=GraspSeconds(**seconds), reasons=reasons,
            reference_level=reference, level_scales=level_scales(loaded, reference),
            scales=scales, C0_scale_by_model=by_model))


def _scales(problem: Problem, grasp: Grasp, poses: list[ToolPose],
            tables: list[WaypointTable], kinematic: bool
            ) -> tuple[dict[str, Scales], dict[str, float]]:
    """The grasp's critical load scales under both load models (the best over the tool
    poses of ``tables``, the IK tables of C1 and C2) and C0's under every grasp model with
    the thesis's loads."""
    thesis = Problem(without_reaction(problem.loaded), problem.world, problem.graph,
                     problem.ik, problem.level)
    best: dict[str, dict[str, float]] = {m: dict.fromkeys(("C0", "C2", "joint"), 0.0)
                                         for m in LOAD_MODELS}
    by_model = dict.fromkeys((*MODELS, "patches"), 0.0)
    for T, table in zip(poses, tables, strict=True):
        with problem.world.holding(grasp.T_ee_tool):
            rows = table.fill()
        Q = np.concatenate([r.solutions for r in rows])
        wp = np.concatenate([np.full(len(r.solutions), i) for i, r in enumerate(rows)])
        for model, p in (("statics", problem), ("thesis", thesis)):
            action = ActionReference(p.loaded, grasp.T_ee_tool, T.T_world_tool, p.level)
            c0 = float(np.min(grasp_scales(p.loaded, action, action.reference)))
            out = {"C0": c0}
            for key, cones in (("C2", False), ("joint", True)):
                s = torque_scales(p, grasp, action, Q, wp, cones) if len(Q) else np.zeros(0)
                out[key] = _min_max(s, wp, len(rows))
            for key, v in out.items():
                best[model][key] = max(best[model][key], v)
            if model == "thesis":
                for m in by_model:
                    by_model[m] = max(by_model[m], float(np.min(grasp_scales(
                        p.loaded, action, action.reference, m))))
    scales = {m: Scales(**{k: round(v, 9) for k, v in b.items()},
                        All=round(b["joint"], 9) if kinematic else 0.0)
              for m, b in best.items()}
    return scales, {m: round(v, 9) for m, v in by_model.items()}


def _min_max(s: np.ndarray, wp: np.ndarray, n: int) -> float:
    """The least over the ``n`` waypoints of the best of their solutions' ``s`` (K,) (0 at
    a waypoint without one)."""
    return min(float(np.max(s[wp == i])) if np.any(wp == i) else 0.0 for i in range(n))


EXPERIMENT = GraspsExperiment()
