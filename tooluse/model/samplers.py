"""Samplers of the decision variables G (grasp) and T (tool start pose) of a task.

Frames as in :mod:`tooluse.model.values`. ``sample_tool_start`` returns ``T_world_tool``, the
tool frame at the start of the action (the tool start pose T of thesis §3.2).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tooluse.geometry.se3 import invert
from tooluse.geometry.tsr_chain import TsrChain, TsrUnion
from tooluse.model.values import Grasp
from tooluse.spec.resolve import LoadedTask

__all__ = [
    "grasp_set",
    "sample_grasp",
    "sample_tool_start",
    "tool_start_set",
    "tool_start_world",
]

Array = NDArray[np.float64]


_CACHE: dict[tuple[str, int], tuple[object, object]] = {}


def _cached(kind: str, task: object, build):
    """Build once per task spec object (specs are frozen, so the geometry never changes)."""
    key = (kind, id(task))
    hit = _CACHE.get(key)
    if hit is None or hit[0] is not task:  # guard against a reused id
        hit = (task, build())
        _CACHE[key] = hit
    return hit[1]


def grasp_set(loaded: LoadedTask) -> TsrUnion:
    """The task's grasp set as a union of TSR chains from the handle frame to the hand."""
    def build() -> TsrUnion:
        chains = [TsrChain(tuple(t.to_geometry() for t in g.chain))
                  for g in loaded.task.grasp_set]
        return TsrUnion(chains, names=[g.name for g in loaded.task.grasp_set])
    return _cached("grasps", loaded.task, build)


def sample_grasp(loaded: LoadedTask, rng: np.random.Generator) -> Grasp:
    """A grasp drawn from the grasp set (a family chosen uniformly, then a pose in it)."""
    union = grasp_set(loaded)
    index, T_handle_ee = union.sample(rng)
    return Grasp(union.names[index], loaded.tool.handle.pose.matrix() @ T_handle_ee)


def tool_start_set(loaded: LoadedTask) -> TsrChain:
    """The TSR chain of the action frame's start pose, relative to its reference frame."""
    return _cached("tool_start", loaded.task, lambda: TsrChain(
        tuple(t.to_geometry() for t in loaded.task.tool_start.chain)))


def tool_start_world(loaded: LoadedTask, T_ref_action: Array) -> Array:
    """``T_world_tool`` for an action-frame pose ``T_ref_action`` drawn from the tool start set."""
    ts = loaded.task.tool_start
    T_tool_action = loaded.tool.action_frames[ts.action_frame].pose.matrix()
    return loaded.scene.frame_pose(ts.relative_to) @ T_ref_action @ invert(T_tool_action)


def sample_tool_start(loaded: LoadedTask, rng: np.random.Generator) -> Array:
    """A tool start pose T as ``T_world_tool`` (4x4)."""
    return tool_start_world(loaded, tool_start_set(loaded).sample(rng))

