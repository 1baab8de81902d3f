"""Typed values of the decision variables: grasp G, tool pose T, joint paths.

Frames: ``T_tool_ee`` is the pose of the end-effector (contact) frame in the tool frame, so the
hand that holds the tool at ``T_world_tool`` is at ``T_world_tool @ T_tool_ee``; its inverse
``T_ee_tool`` is the grasp the World holds the tool by. ``ToolPose.T_world_tool`` is the tool
frame at the start of the action: the tool start pose T of thesis §3.2. Joint values in rad.

Every value has a ``key``: a digest of its content (:func:`~tooluse.model.seeds.content_key`),
by which derived results (IK tables, grasp configurations, planned paths) are memoised and
seeded, so a value found again is never worked on twice and gives the same results anywhere.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tooluse.geometry.se3 import invert
from tooluse.model.seeds import content_key

__all__ = ["SEGMENT_KINDS", "Grasp", "JointPath", "Segment", "ToolPose"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Grasp:
    """A grasp G: the grasp-set family it came from and the hand's pose on the tool."""

    family: str
    T_tool_ee: Array  # (4, 4)

    @cached_property
    def T_ee_tool(self) -> Array:
        """The tool frame in the end-effector frame (4x4)."""
        return invert(self.T_tool_ee)

    @cached_property
    def key(self) -> bytes:
        return content_key("grasp", self.family, self.T_tool_ee)


@dataclass(frozen=True, eq=False)
class ToolPose:
    """A tool start pose T: the tool frame in the world at the start of the action.

    ``candidate`` is its index among the tool poses drawn for the grasp (0-based; thesis §6.1:
    up to ``n_tool_poses`` per grasp)."""

    T_world_tool: Array  # (4, 4)
    candidate: int = 0

    @cached_property
    def key(self) -> bytes:
        return content_key("tool_pose", self.T_world_tool)


SEGMENT_KINDS: dict[str, str] = {
    "straight": "a straight task-space motion (approach, retreat, lift, off the part)",
    "free": "a collision-free joint-space path (BiRRT and shortcutting)",
    "action": "the force-aware path following of the tool path (one configuration per "
              "waypoint)",
}


@dataclass(frozen=True)
class Segment:
    """A stretch ``q[start..end]`` (inclusive) of a :class:`JointPath` planned one way.

    ``held``: the tool is in the hand (at the plan's grasp); otherwise it rests in its holder
    and the hand is open. ``allowed``: contacts allowed on this stretch beyond the robot's own
    allowed pairs (and the fingers on a held handle), as pairs of body names. ``label`` says
    what the stretch does, e.g. ``"lift out of the holder"``."""

    kind: str  # one of SEGMENT_KINDS
    start: int
    end: int
    held: bool
    allowed: tuple[tuple[str, str], ...]
    label: str

    def record(self) -> dict[str, Any]:
        """The segment as JSON-ready data."""
        return {"kind": self.kind, "start": self.start, "end": self.end, "held": self.held,
                "allowed_contacts": [list(p) for p in self.allowed], "label": self.label}


@dataclass(frozen=True, eq=False)
class JointPath:
    """A joint path ``q`` (k, n) between two named configurations (``start``, ``end``; None
    for the action), cut into consecutive :class:`Segment` s that share their end points.

    For the action: ``frechet_m`` is the discrete Fréchet distance (m) of the tool's action
    frame from the tool path, both sampled at joint steps of at most 0.005 rad
    (:mod:`tooluse.engine.action`), ``layers_kept`` the IK
    solutions kept per layer of the path-following graph."""

    q: Array
    segments: tuple[Segment, ...]
    start: str | None = None
    end: str | None = None
    frechet_m: float | None = None
    layers_kept: tuple[int, ...] = field(default=())

    def __post_init__(self) -> None:
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2 or not len(q):
            raise ValueError(f"q: expected a (k, n) array with k >= 1, got shape {q.shape}")
        object.__setattr__(self, "q", q)
        if not self.segments or self.segments[0].start != 0 or \
                self.segments[-1].end != len(q) - 1 or any(
                    a.end != b.start for a, b in itertools.pairwise(self.segments)):
            raise ValueError("segments: expected consecutive stretches covering the path")

    def __len__(self) -> int:
        return len(self.q)

    @property
    def first(self) -> Array:
        return self.q[0]

    @property
    def last(self) -> Array:
        return self.q[-1]

    def length(self) -> float:
        """Joint-space length (rad, sum of Euclidean steps)."""
        return float(np.sum(np.linalg.norm(np.diff(self.q, axis=0), axis=1)))

    def stretch(self, segment: Segment) -> Array:
        """The configurations of ``segment`` (j, n)."""
        return self.q[segment.start: segment.end + 1]

    @staticmethod
    def join(pieces: list[tuple[Array, str, bool, tuple[tuple[str, str], ...], str]],
             start: str | None = None, end: str | None = None) -> JointPath:
        """A path from consecutive pieces ``(q (j, n), kind, held, allowed, label)`` whose ends
        meet (each piece starts where the last ended); pieces of one configuration add no
        segment."""
        qs: list[Array] = []
        segments: list[Segment] = []
        n = 0  # configurations so far
        for q, kind, held, allowed, label in pieces:
            q = np.asarray(q, dtype=float)
            if n and float(np.max(np.abs(q[0] - qs[-1][-1]))) > 1e-12:
                raise ValueError(f"piece {label!r} does not start where the last ended")
            begin = max(n - 1, 0)
            if len(q) >= 2:
                segments.append(Segment(kind, begin, begin + len(q) - 1, held, tuple(allowed),
                                        label))
            new = q[1:] if n else q
            qs.append(new)
            n += len(new)
        if not segments:  # a path of one configuration
            _, kind, held, allowed, label = pieces[0]
            segments = [Segment(kind, 0, 0, held, tuple(allowed), label)]
        return JointPath(np.vstack(qs), tuple(segments), start, end)
