"""The planners on the Panda: BiRRT with the tool held, force-aware path following."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from tooluse.bench.birrt import build_problems
from tooluse.constraints.action import ActionProblem
from tooluse.constraints.wrench import motor_torques
from tooluse.engine.action import action_problem, follow_action
from tooluse.planners.birrt import birrt
from tooluse.spec import load_task
from tooluse.spec.resolve import LoadedTask
from tooluse.world import World
from tooluse.world.spaces import configuration_space

from .conftest import SPECS


@pytest.fixture(scope="module")
def knife() -> Iterator[tuple[LoadedTask, World]]:
    loaded = load_task(SPECS / "knife_cutting.yaml")
    with World(loaded) as world:
        yield loaded, world


def test_birrt_plans_the_transfer_with_the_tool_held_and_every_edge_is_free(knife) -> None:
    loaded, world = knife
    problems = build_problems(loaded, world, np.random.default_rng(0))
    transfer = next(p for p in problems if p.name.endswith("/transfer"))
    world.place_tool(world.T_world_tool_rest)
    world.set_configuration(transfer.start)
    world.attach_tool(transfer.T_ee_tool)
    try:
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
    finally:
        world.place_tool(world.T_world_tool_rest)


def test_path_following_keeps_the_tool_on_its_path_within_torque_limits(knife) -> None:
    loaded, world = knife
    problem = action_problem(loaded, world, np.random.default_rng(2))
    try:
        r = follow_action(world, problem, np.random.default_rng(3))
        assert r.ok, r.reason
        assert r.frechet_m <= loaded.task.planner.frechet_tolerance_m
        assert len(r.path) == len(problem.reference)
        for i, q in enumerate(r.path):
            tau = motor_torques(world, q, problem.actions[i][:3, 3], problem.wrenches[i])
            assert np.all(np.abs(tau) <= world.torque_limits)
        poses = world.fk(r.path)
        assert np.abs(poses[:, :3, 3] - problem.reference[:, :3, 3]).max() < 1e-6
    finally:
        world.place_tool(world.T_world_tool_rest)


def test_a_wrench_beyond_the_wrist_limits_empties_a_layer_and_says_which(knife) -> None:
    loaded, world = knife
    feasible = action_problem(loaded, world, np.random.default_rng(2))
    problem = ActionProblem(loaded, feasible.T_ee_tool, feasible.T_world_start @ np.linalg.inv(
        loaded.tool.action_frames["edge"].pose.matrix()))
    problem.wrenches = problem.wrenches * 0.0
    problem.wrenches[4] = [0.0, 0.0, 400.0, 0.0, 0.0, 0.0]  # 400 N on waypoint 4 only
    try:
        r = follow_action(world, problem, np.random.default_rng(3))
    finally:
        world.place_tool(world.T_world_tool_rest)
    assert not r.ok and r.empty_layers == (4,)
    assert "layer 4" in r.reason and "torque" in r.reason
    assert r.layers[4].kept == 0 and r.layers[4].rejected.get("torque", 0) >= 1
    assert all(layer.kept > 0 for layer in r.layers if layer.index != 4)
