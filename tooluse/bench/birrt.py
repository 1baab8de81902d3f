"""Experiment ``birrt``: BiRRT on each task's transit and transfer problems (``tooluse bench
birrt``).

For each task, three problems in its own scene, each a start and a goal configuration found
from the task's seed: ``transit`` (the start configuration to the pre-grasp above a grasp of
the tool resting in its holder, hand empty), ``transfer`` (the tool lifted out of its holder to
the pre-action pose above T, tool held, contacts of the move stage allowed) and ``return`` (back,
place-stage contacts). The straight approach and retreat motions that join them to the grasp,
the holder and T are checked when the problems are built.
Every run has its own seed. When the ``pybullet-planning`` package is installed, its BiRRT
(RRT-Connect with restarts) runs on the same problems with the same fast collision check at the
same resolution, and its path is then certified edge by edge as ours are
(:func:`~tooluse.planners.birrt.certify`; a path that does not certify is a failure), so both
return the same guarantee; its time includes the certification, as ours includes the lazy
certification of the tree edges. The ratio of median planning times is reported.
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field

from tooluse.bench.experiment import (
    Context,
    Draft,
    Experiment,
    Outcome,
    Selection,
    Sized,
    TrialFailed,
)
from tooluse.bench.record import Params, Result, TrialSpec, trial_seed
from tooluse.constraints.motion import grasp_configuration, segment_space
from tooluse.engine.compile import compile_task
from tooluse.engine.connect import leg
from tooluse.errors import ToolUseError
from tooluse.model.action import action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.samplers import sample_grasp, sample_tool_start
from tooluse.model.values import ToolPose
from tooluse.planners.birrt import birrt, certify
from tooluse.planners.space import Space, path_length
from tooluse.spec.resolve import LoadedTask
from tooluse.world.quiet import quiet_stdout
from tooluse.world.spaces import configuration_space
from tooluse.world.world import World

__all__ = ["EXPERIMENT", "PLANNERS", "BirrtExperiment", "BirrtResult", "MotionQuery",
           "available_planners", "build_problems"]


@dataclass(frozen=True)
class MotionQuery:
    """A start and goal configuration in a task's world, with what the hand holds."""

    name: str
    start: np.ndarray
    goal: np.ndarray
    T_ee_tool: np.ndarray | None  # the grasp when the tool is held
    allowed: tuple[tuple[str, str], ...]


def build_problems(loaded: LoadedTask, world: World, rng: np.random.Generator,
                   attempts: int = 500) -> list[MotionQuery]:
    """The transit, transfer and return problems of one task (raises if none can be built).

    BiRRT plans the free-space part of each path; the straight motions at its ends are the
    engine's own: the grasp configuration and its pre-grasp 5 cm back along the hand's z
    (:func:`~tooluse.constraints.motion.grasp_configuration`, reachable from the start as C3
    asks), and :func:`tooluse.engine.connect.leg` the lift out of the holder and the approach
    onto T along the action frame's z, with the tool held (the first action configuration a
    collision-free IK solution of the tool path's first waypoint). ``transit`` goes from the
    start to the pre-grasp, ``transfer`` from the tool lifted out of its holder to the
    pre-action pose, ``return`` back (free motions: no contact allowed).
    """
    compiled = compile_task(loaded, world)
    problem = compiled.problem
    graph = problem.graph
    move = next((n for n in graph.paths() if n.kind == "transfer" and n.start == "grasp"),
                None)
    back = next((n for n in graph.paths() if n.kind == "transfer" and n.end == "grasp"), move)
    if move is None or back is None:
        raise ToolUseError(f"{loaded.task.name}: the skeleton has no transfer path from the "
                           "grasp: nothing to benchmark")
    act = graph.the("action")
    q0 = np.asarray(loaded.robot.start_configuration, dtype=float)
    for _ in range(attempts):
        a = Assignment(graph).assign(graph.the("grasp").name, sample_grasp(loaded, rng))
        if not compiled.constraints["C3"].check(problem, a, graph.the("grasp").name, rng).ok:
            continue
        gc = grasp_configuration(problem, a)
        assert gc.q is not None and gc.retreat is not None
        a = a.assign(graph.the("tool_pose").name, ToolPose(sample_tool_start(loaded, rng)))
        action = action_reference(problem, a)
        space = segment_space(problem, act.allowed)
        with world.holding(a.grasp.T_ee_tool):
            solutions = problem.ik.solve(action.reference[0], rng, max_solutions=8).solutions
            space.prefetch(solutions)
            first = [q for q in solutions if not space.collides(q)]
        if not first:
            continue
        lifted = leg(problem, a, move, "grasp", gc.q, True)[0]
        onto = leg(problem, a, move, "action_start", first[0], True)[0]
        if lifted is None or onto is None:
            continue
        name = loaded.task.name
        T_ee_tool = a.grasp.T_ee_tool
        return [
            MotionQuery(f"{name}/transit", q0, gc.retreat[-1], None, ()),
            MotionQuery(f"{name}/transfer", lifted[0][-1], onto[0][-1], T_ee_tool, ()),
            MotionQuery(f"{name}/return", onto[0][-1], lifted[0][-1], T_ee_tool, ()),
        ]
    raise ToolUseError(f"{loaded.task.name}: no grasp and tool pose with collision-free IK "
                       f"and approach motions in {attempts} samples")


def _setup(world: World, problem: MotionQuery, clearance: float) -> Space:
    """The problem's space (edges certified), the arm at its start (the caller holds the tool
    as the problem says)."""
    world.set_configuration(problem.start)
    return configuration_space(world, problem.allowed, min_clearance=clearance)


def _ours(world: World, loaded: LoadedTask, problem: MotionQuery,
          rng: np.random.Generator) -> dict[str, Any]:
    p = loaded.task.planner
    space = _setup(world, problem, p.clearance_m)
    r = birrt(problem.start, space, rng, goals=[problem.goal], step=p.birrt_step_rad,
              timeout_s=p.birrt_timeout_s, shortcut_s=p.shortcut_timeout_s,
              goal_sample_probability=p.goal_sample_probability,
              max_iterations=p.birrt_max_iterations)
    return {"ok": r.ok, "seconds": r.plan_seconds + r.shortcut_seconds,  # the whole query
            "shortcut_seconds": r.shortcut_seconds,
            "iterations": r.iterations, "nodes": int(r.nodes),
            "length_before": r.length_before, "length_after": r.length_after,
            "collision_checks": r.collision_checks, "shortcut_checks": r.shortcut_checks,
            "reason": r.reason}


def _pybullet_planning(world: World, loaded: LoadedTask, problem: MotionQuery,
                       rng: np.random.Generator) -> dict[str, Any]:
    with quiet_stdout(stderr=True):  # it imports pybullet, whose banner goes to stderr
        from pybullet_planning.motion_planners import birrt as pp_birrt

    p = loaded.task.planner
    space = _setup(world, problem, p.clearance_m)
    random.seed(int(rng.integers(2**31)))  # the package draws from Python's global random

    def extend(a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
        return list(space.interpolate(np.vstack([a, b]))[1:])

    def sample() -> np.ndarray:
        return np.array([random.uniform(lo, hi) for lo, hi in zip(space.lower, space.upper,
                                                                   strict=True)])

    def collides(q: np.ndarray, **_: Any) -> bool:  # the package passes diagnosis=...
        return space.collides_fast(q)

    checks0 = space.checks
    t0 = time.perf_counter()
    path = pp_birrt(problem.start, problem.goal, space.distance, sample, extend, collides,
                    max_time=p.birrt_timeout_s, smooth=None)
    reason = "" if path else "no path within the budget"
    if path:
        certified, why = certify(np.asarray(path), space)
        if certified is None:
            path, reason = None, f"the path found does not certify: {why}"
    seconds = time.perf_counter() - t0
    length = path_length(np.asarray(path), space.distance) if path else float("nan")
    return {"ok": path is not None, "seconds": seconds, "shortcut_seconds": 0.0,
            "iterations": None, "nodes": None,
            "length_before": length, "length_after": float("nan"),
            "collision_checks": space.checks - checks0, "reason": reason}


def _ompl(world: World, loaded: LoadedTask, problem: MotionQuery,
          rng: np.random.Generator) -> dict[str, Any]:
    """OMPL's RRTConnect on the problem: our fast check (the batched bound's shortcut, then
    PyBullet) as its state validity checker, its discrete motion validator at our resolution
    (OMPL's resolution is a fraction of the space's extent, steps in the Euclidean metric,
    so it checks at least as densely as our max-norm step), its range our step, its
    simplifier (``simplifySolution``) as shortcutting in our shortcut budget, then our
    certification (:func:`~tooluse.planners.birrt.certify`) inside the timed total, as ours
    and pybullet-planning's: the same guarantee as ours. OMPL's random generator is seeded
    from the trial's."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(rng.integers(1, 2**31)))
    p = loaded.task.planner
    space = _setup(world, problem, p.clearance_m)
    n = space.n
    state_space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(space.lower[i]))
        bounds.setHigh(i, float(space.upper[i]))
    state_space.setBounds(bounds)
    ss = og.SimpleSetup(state_space)

    def valid(s: Any) -> bool:
        return not space.collisions_fast(np.array([s[i] for i in range(n)]))[0]

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(space.resolution / state_space.getMaximumExtent())

    def state(q: np.ndarray) -> Any:
        out = state_space.allocState()
        for i, v in enumerate(q):
            out[i] = float(v)
        return out

    ss.setStartAndGoalStates(state(problem.start), state(problem.goal))
    planner = og.RRTConnect(si)
    planner.setRange(p.birrt_step_rad)
    ss.setPlanner(planner)
    checks0 = space.checks
    t0 = time.perf_counter()
    solved = ss.solve(p.birrt_timeout_s)
    found = bool(solved) and str(solved) == "Exact solution"
    path = None
    reason = "" if found else f"no path within the budget ({solved})"
    t1 = time.perf_counter()
    length_before = float("nan")
    if found:
        raw = ss.getSolutionPath()
        length_before = float(raw.length())
        ss.simplifySolution(p.shortcut_timeout_s)
        sol = ss.getSolutionPath()
        path = np.array([[sol.getState(k)[i] for i in range(n)]
                         for k in range(sol.getStateCount())])
        certified, why = certify(path, space)
        if certified is None:
            path, reason = None, f"the path found does not certify: {why}"
        else:
            path = certified
    return {"ok": path is not None, "seconds": time.perf_counter() - t0,  # the whole query
            "shortcut_seconds": time.perf_counter() - t1 if found else 0.0,
            "iterations": None, "nodes": None,
            "length_before": length_before,
            "length_after": path_length(path, space.distance) if path is not None
            else float("nan"),
            "collision_checks": space.checks - checks0, "reason": reason}


PLANNERS: dict[str, Callable[..., dict[str, Any]]] = {
    "tooluse": _ours, "pybullet-planning": _pybullet_planning, "ompl": _ompl}


def available_planners() -> list[str]:
    """Planners that can run here: tooluse, and pybullet-planning and OMPL (the ``ompl``
    package) when installed."""
    out = ["tooluse"]
    try:
        with quiet_stdout(stderr=True):
            import pybullet_planning.motion_planners  # noqa: F401
        out.append("pybullet-planning")
    except ImportError:
        pass
    try:
        import ompl.geometric  # noqa: F401
        out.append("ompl")
    except ImportError:
        pass
    return out


class BirrtParams(Params):
    """A birrt trial's parameters: the planner, the problem's index and the run."""

    planner: str = Field(min_length=1)
    problem_index: int = Field(ge=0)
    run: int = Field(ge=0)


class BirrtResult(Result):
    """One planner run on one problem: found or not, the time of the whole query (s:
    planning, shortcutting and the certification), the returned path's length (rad of joint
    space, after shortcutting when the planner does; null when none), the tree's nodes and
    the iterations (null for pybullet-planning and OMPL, which do not report them) and why
    not ("" when found)."""

    planner: str
    problem: str = Field(description="'<task>/transit', '<task>/transfer' or '<task>/return'")
    ok: bool
    seconds: float = Field(ge=0)
    length_rad: float | None = Field(ge=0)
    nodes: int | None = Field(ge=0)
    iterations: int | None = Field(ge=0)
    reason: str


def _length(r: dict[str, Any]) -> float | None:
    """The returned path's joint-space length (after shortcutting when the planner does)."""
    if not r["ok"]:
        return None
    after = r["length_after"]
    return float(after if np.isfinite(after) else r["length_before"])


class BirrtExperiment(Experiment):
    """The BiRRT bench as trials: per task its three problems (from the master seed), one run
    per (planner, problem, run index)."""

    name = "birrt"
    description = ("BiRRT (ours and pybullet-planning when installed) on each task's transit, "
                   "transfer and return problems: success, time, length")
    Result = BirrtResult
    Params = BirrtParams
    time_limit_s = 120.0
    size = Sized(full=10, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        planners = sel.planners or tuple(available_planners())
        unknown = [p for p in planners if p not in PLANNERS]
        if unknown:
            raise ToolUseError(f"unknown planner {unknown[0]!r}; valid: {', '.join(PLANNERS)}")
        return [Draft(str(t), planner, p_index * n + r,
                      {"planner": planner, "problem_index": p_index, "run": r})
                for t in sel.tasks for planner in planners for p_index in range(3)
                for r in range(n)]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        world = ctx.world(spec.task_file, spec.robot)
        loaded = world.loaded
        seed = trial_seed(spec.master_seed, self.name, spec.task, "problems", 0)
        problems = ctx.memo(("birrt_problems", spec.task_file, spec.robot, seed),
                            lambda: build_problems(loaded, world, np.random.default_rng(seed)))
        problem = problems[int(spec.params["problem_index"])]
        planner = spec.variant
        if planner not in PLANNERS:
            raise TrialFailed(f"unknown planner {planner!r}; valid: {', '.join(PLANNERS)}")
        with world.holding(problem.T_ee_tool):
            r = PLANNERS[planner](world, loaded, problem, np.random.default_rng(spec.seed))
        result = BirrtResult(planner=planner, problem=problem.name, ok=r["ok"],
                             seconds=r["seconds"], length_rad=_length(r), nodes=r["nodes"],
                             iterations=r["iterations"], reason=r["reason"])
        if not r["ok"]:
            return Outcome(result, "failed", r["reason"])
        return Outcome(result)


EXPERIMENT = BirrtExperiment()
