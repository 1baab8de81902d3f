"""The planners on the Panda: BiRRT with the tool held, force-aware path following."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from tooluse.bench.birrt import build_problems
from tooluse.bench.follow import feasible_pair
from tooluse.constraints.forces import without_reaction
from tooluse.engine.action import follow_action
from tooluse.engine.compile import Compiled, compile_task
from tooluse.model.action import ActionReference, action_reference
from tooluse.model.assignment import Assignment
from tooluse.planners.birrt import birrt
from tooluse.spec import load_task
from tooluse.spec.resolve import LoadedTask
from tooluse.world import World
from tooluse.world.spaces import configuration_space

from .conftest import SPECS


@pytest.fixture(scope="module")
def knife() -> Iterator[tuple[LoadedTask, World, Compiled]]:
    """The knife with the thesis's loads (reaction: none), so that a test can set the task
    wrench of a waypoint by hand (ActionReference.wrenches)."""
    loaded = without_reaction(load_task(SPECS / "knife_cutting.yaml"))
    with World(loaded) as world:
        yield loaded, world, compile_task(loaded, world)


def test_birrt_plans_the_transfer_with_the_tool_held_and_every_edge_is_free(knife) -> None:
    loaded, world, _ = knife
    problems = build_problems(loaded, world, np.random.default_rng(0))
    transfer = next(p for p in problems if p.name.endswith("/transfer"))
    world.set_configuration(transfer.start)
    with world.holding(transfer.T_ee_tool):
        space = configuration_space(world, transfer.allowed, resolution=0.02)
        r = birrt(transfer.start, space, np.random.default_rng(1), goals=[transfer.goal],
                  timeout_s=10.0, shortcut_s=0.3)
        assert r.ok, r.reason
        dense = space.interpolate(r.path)
        assert np.allclose(dense[0], transfer.start) and np.allclose(dense[-1], transfer.goal)
        for q in dense:  # re-check at the resolution, with the tool following the hand
            assert not world.in_collision(q, transfer.allowed)
            np.testing.assert_allclose(world.tool_pose(), world.fk(q) @ transfer.T_ee_tool,
                                       atol=1e-9)
    assert world.T_ee_tool is None  # the tool is back in its holder


def _follow(compiled: Compiled, a: Assignment, seed: int):  # type: ignore[no-untyped-def]
    act = compiled.problem.graph.the("action").name
    return follow_action(compiled.problem, compiled.constraints, a, act,
                         np.random.default_rng(seed))


def test_path_following_keeps_the_tool_on_its_path_within_torque_limits(knife) -> None:
    loaded, world, compiled = knife
    a = feasible_pair(compiled, np.random.default_rng(2))
    action = action_reference(compiled.problem, a)
    d = _follow(compiled, a, 3)
    assert d.ok, d.reason
    path = d.value
    assert path.frechet_m <= loaded.task.planner.frechet_tolerance_m
    assert len(path) == len(action.reference) and [s.kind for s in path.segments] == ["action"]
    ratios = compiled.problem.torque_ratios(a.grasp, path.q, action.actions[:, :3, 3],
                                            action.wrenches)
    assert np.all(ratios <= 1.0)
    poses = world.fk(path.q)
    assert np.abs(poses[:, :3, 3] - action.reference[:, :3, 3]).max() < 1e-6


def test_a_wrench_beyond_the_wrist_limits_empties_a_layer_and_says_which(knife) -> None:
    loaded, _, compiled = knife
    problem = compiled.problem
    a = feasible_pair(compiled, np.random.default_rng(2))
    heavy = ActionReference(loaded, a.grasp.T_ee_tool, a.tool_pose.T_world_tool, problem.level)
    heavy.wrenches = heavy.wrenches * 0.0
    heavy.wrenches[4] = [0.0, 0.0, 400.0, 0.0, 0.0, 0.0]  # 400 N on waypoint 4 only
    b = Assignment(problem.graph, a.values)  # a memo of its own, holding the heavy action
    b.memo[("action", a.grasp.key, a.tool_pose.key, problem.level)] = heavy
    d = _follow(compiled, b, 3)
    assert not d.ok and "layer 4" in d.reason and "torque" in d.reason
