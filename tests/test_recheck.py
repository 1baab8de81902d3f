"""The re-check refuses what the spec does not allow (issue 10).

Each test takes a solved plan, changes one path the way issue 10's independent referee found
plans wrong, and re-checks it (:func:`tooluse.engine.recheck.recheck`):

- a transfer whose free stretch grazes the holder by 0.2 mm between two checks 0.02 rad apart
  (the old edge step): the certified edge check finds it;
- an action path exact at its waypoints that strays from the tool path between them: the
  deviation is measured at the action frame, between waypoints;
- a transfer that crosses the part away from where the tool acts, and the same path claiming
  the stage's contacts for its free stretch: both refused.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from tooluse.engine.compile import Compiled, Plan, compile_task
from tooluse.engine.recheck import Recheck, recheck
from tooluse.engine.solve import solve_task
from tooluse.model.action import action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.values import JointPath, Segment
from tooluse.spec import load_task
from tooluse.world import World

from .conftest import SPECS

OLD_STEP_RAD = 0.02


@dataclasses.dataclass
class Solved:
    world: World
    compiled: Compiled
    plan: Plan


def _solved(task: str, seed: int) -> Iterator[Solved]:
    path = SPECS / f"{task}.yaml"
    world = World(load_task(path))
    outcome = solve_task(Path(path), seed=seed, world=world)
    assert outcome.plan.status == "solved" and not outcome.problems
    yield Solved(world, compile_task(world.loaded, world), outcome.plan)
    world.close()


@pytest.fixture(scope="module")
def knife() -> Iterator[Solved]:
    yield from _solved("knife_cutting", 0)


@pytest.fixture(scope="module")
def screw() -> Iterator[Solved]:
    yield from _solved("screw_driving", 2)


def with_path(s: Solved, variable: str, path: JointPath) -> Recheck:
    """Re-check the plan with ``variable`` replaced by ``path``."""
    assert s.plan.assignment is not None
    values = {**s.plan.assignment.values, variable: path}
    plan = dataclasses.replace(s.plan, assignment=Assignment(s.compiled.problem.graph, values))
    return recheck(s.compiled, plan)


def insert_into_free(path: JointPath, at: int, extra: np.ndarray,
                     free_allowed: tuple[tuple[str, str], ...] | None = None) -> JointPath:
    """``path`` with configurations ``extra`` (k, n) inserted after configuration ``at`` of
    its free segment (indices of the later segments shifted); ``free_allowed`` replaces the
    free segment's allowed contacts."""
    k = len(extra)
    q = np.vstack([path.q[: at + 1], extra, path.q[at + 1:]])
    segs = []
    for seg in path.segments:
        if seg.kind == "free":
            allowed = seg.allowed if free_allowed is None else free_allowed
            segs.append(dataclasses.replace(seg, end=seg.end + k, allowed=allowed))
        elif seg.start >= at + 1:
            segs.append(dataclasses.replace(seg, start=seg.start + k, end=seg.end + k))
        else:
            segs.append(seg)
    return JointPath(q, tuple(segs), path.start, path.end)


def free_segment(path: JointPath) -> Segment:
    return next(seg for seg in path.segments if seg.kind == "free")


def test_the_recheck_accepts_the_plans_as_planned(knife: Solved, screw: Solved) -> None:
    for s in (knife, screw):
        assert s.plan.assignment is not None
        assert with_path(s, "xi_m", s.plan.assignment["xi_m"]).ok


def _edge_min(world: World, qa: np.ndarray, qb: np.ndarray, cls: int) -> tuple[float, float]:
    """The smallest clearance (m) of class ``cls`` along the edge and where (s in [0, 1]):
    400 samples, then 400 more around the smallest."""
    s = np.linspace(0.0, 1.0, 401)
    d = np.array([world.clearance(qa + t * (qb - qa))[cls] for t in s])
    i = int(np.argmin(d))
    fine = np.linspace(s[max(i - 1, 0)], s[min(i + 1, 400)], 401)
    dd = np.array([world.clearance(qa + t * (qb - qa))[cls] for t in fine])
    return float(dd.min()), float(fine[int(np.argmin(dd))])


def test_a_transfer_grazing_the_holder_by_0_2_mm_between_coarse_checks_fails(
        knife: Solved) -> None:
    """From the top of the lift, the blade tip swung out over the holder's edge and back:
    an excursion 0.2 mm deep into the holder, 2-3 mrad wide, between the old checks."""
    world, compiled = knife.world, knife.compiled
    problem = compiled.problem
    a = knife.plan.assignment
    assert a is not None
    xi_m: JointPath = a["xi_m"]
    free = free_segment(xi_m)
    q_top = xi_m.q[free.start]  # the end of the lift
    with world.holding(a.grasp.T_ee_tool):
        cls = world._clearance.tool_class
        T_top = world.fk(q_top)
        found = None
        for z in (-0.03, -0.029, -0.031, -0.028, -0.032):
            def out_to(x: float, z: float = z) -> np.ndarray:
                T = T_top.copy()
                T[:3, 3] += [0.0, -x, z]  # away from the holder's centre along -y, and down
                sol = problem.ik.solve(T, np.random.default_rng(0), seed=q_top,
                                       max_solutions=1).solutions
                assert len(sol)
                return sol[0]

            lo, hi = 0.03, 0.2  # too close: deep in the holder; far: clear of it
            for _ in range(30):
                x = 0.5 * (lo + hi)
                depth = _edge_min(world, q_top, out_to(x), cls)[0]
                lo, hi = (x, hi) if depth < -2e-4 else (lo, x)
            q_out = out_to(hi)
            depth, where = _edge_min(world, q_top, q_out, cls)
            n = int(np.ceil(np.max(np.abs(q_out - q_top)) / OLD_STEP_RAD))
            coarse = [q_top + t * (q_out - q_top) for t in np.linspace(0.0, 1.0, n + 1)]
            if not any(world.in_collision(q) for q in coarse):
                found = q_out
                break
        assert found is not None, "every excursion tried was caught by a 0.02 rad check"
        assert depth == pytest.approx(-2e-4, abs=2e-5)
        hits = world.contacts(q_top + where * (found - q_top))
        assert [(h.a, h.b) for h in hits] == [("holder", "tool")]
        assert float(np.min(world.clearance(found))) > 0.0  # the end is clear
    result = with_path(knife, "xi_m", insert_into_free(xi_m, free.start, np.stack([found, q_top])))
    assert not result.ok and result.failed_constraint == "collision_free"
    [problem_text] = [p for p in result.problems if "collision_free" in p]
    assert "holder x tool" in problem_text and "'free space'" in problem_text


def test_a_transfer_crossing_the_part_away_from_the_action_fails(knife: Solved) -> None:
    """The tool dipped 5 mm into the sheet 3 cm beside the cut, on the way to it: refused in
    free space; and refused too when the free stretch claims the stage's contacts."""
    world, problem = knife.world, knife.compiled.problem
    a = knife.plan.assignment
    assert a is not None
    xi_m: JointPath = a["xi_m"]
    free = free_segment(xi_m)
    action = action_reference(problem, a)
    with world.holding(a.grasp.T_ee_tool):
        T = action.reference[0].copy()
        across = action.actions[0][:3, 1]  # the action frame's y: across the cut
        T[:3, 3] += 0.03 * across - np.array([0.0, 0.0, 0.005])
        q_in = problem.ik.solve(T, np.random.default_rng(0), seed=xi_m.q[-1],
                                max_solutions=1).solutions[0]
        hits = world.contacts(q_in)
        assert hits and {hits[0].a, hits[0].b} == {"sheet", "tool"}
        assert hits[0].distance < -0.004
    detour = insert_into_free(xi_m, free.end - 1, np.stack([q_in]))
    result = with_path(knife, "xi_m", detour)
    assert not result.ok and result.failed_constraint == "collision_free"
    text = next(p for p in result.problems if "collision_free" in p)
    assert "sheet x tool" in text and "'free space'" in text
    stage = problem.graph["xi_m"].allowed
    assert ("tool", "sheet") in stage  # what the old rule allowed on the whole transfer
    claimed = with_path(knife, "xi_m", insert_into_free(xi_m, free.end - 1, np.stack([q_in]),
                                                        free_allowed=stage))
    assert not claimed.ok
    assert any("segments are not what the spec makes" in p for p in claimed.problems)


def test_the_action_deviation_is_measured_at_the_action_frame_between_waypoints(
        screw: Solved) -> None:
    """One waypoint of the screw's action path moved to another IK solution of the same
    hand pose: exact at every waypoint, the tip strays from the screw axis between them."""
    world, problem = screw.world, screw.compiled.problem
    a = screw.plan.assignment
    assert a is not None
    xi_a: JointPath = a["xi_a"]
    action = action_reference(problem, a)
    tol = problem.params.frechet_tolerance_m
    ref = action.actions[:, :3, 3]

    def off_polyline(P: np.ndarray) -> float:
        """The largest distance (m) of the points P (k, 3) from the tool path's polyline: a
        lower bound of any Fréchet distance between the two curves."""
        a_, b_ = ref[:-1][None], ref[1:][None]
        ab = b_ - a_
        t = np.clip(np.einsum("kij,kij->ki", P[:, None] - a_, np.broadcast_to(ab, (len(P),
                    *ab.shape[1:]))) / np.maximum(np.einsum("kij,kij->ki", ab, ab), 1e-18),
                    0.0, 1.0)
        return float(np.max(np.min(np.linalg.norm(a_ + t[..., None] * ab - P[:, None],
                                                  axis=2), axis=1)))

    def strays(q: np.ndarray, k: int) -> float:
        """How far the action frame gets from the tool path on the edges into and out of
        waypoint k, sampled every 1 mrad."""
        far = 0.0
        for i in (k - 1, k):
            n = int(np.ceil(np.max(np.abs(q[i + 1] - q[i])) / 1e-3))
            Q = q[i] + np.linspace(0.0, 1.0, n + 1)[:, None] * (q[i + 1] - q[i])
            far = max(far, off_polyline((world.fk(Q) @ action.T_ee_action)[:, :3, 3]))
        return far

    k = len(xi_a) // 2
    sols = problem.ik.solve(action.reference[k], np.random.default_rng(0),
                            max_solutions=16).solutions
    steps = np.max(np.abs(sols - xi_a.q[k]), axis=1)
    q, far = None, 0.0
    for i in np.argsort(steps):
        if steps[i] < 0.1:
            continue
        trial = xi_a.q.copy()
        trial[k] = sols[i]
        far = strays(trial, k)
        if far > 1.5 * tol:
            q = trial
            break
    assert q is not None, "no other IK solution strays more than 1.5 times the tolerance"
    moved = JointPath(q, xi_a.segments, xi_a.start, xi_a.end)
    at_waypoints = world.fk(q) @ action.T_ee_action
    np.testing.assert_allclose(at_waypoints[:, :3, 3], ref, atol=1e-6)  # exact there

    result = with_path(screw, "xi_a", moved)
    assert not result.ok
    assert any("its action frame deviates" in p for p in result.problems)
    measured = result.frechet_m_at_action_frame
    assert measured is not None and measured > tol
    assert measured >= far - 1e-3  # sampled at 5 mrad: within a millimetre of the bound
    assert with_path(screw, "xi_a", xi_a).ok
