"""An assignment of the constraint graph's variables, keyed by the skeleton's own names.

An :class:`Assignment` is immutable from the outside: :meth:`Assignment.assign` returns a new
one, so an engine that backtracks keeps the assignment it returns to. All the assignments of
one search share a ``memo``: derived results keyed by the content of the values they derive
from (an IK table per grasp and tool pose, the grasp configuration of a grasp, a planned free
path between two configurations), so a value met again costs nothing and a backtrack loses
nothing that is still valid.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any, TypeVar

from tooluse.model.graph import Graph
from tooluse.model.values import Grasp, JointPath, ToolPose

__all__ = ["Assignment"]

V = TypeVar("V")


class Assignment:
    """Values of some variables of ``graph`` (by name) and the memo shared by a search."""

    __slots__ = ("graph", "memo", "values")

    def __init__(self, graph: Graph, values: dict[str, Any] | None = None,
                 memo: dict[Any, Any] | None = None) -> None:
        self.graph = graph
        self.values: dict[str, Any] = dict(values or {})
        self.memo: dict[Any, Any] = {} if memo is None else memo

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def __contains__(self, name: object) -> bool:
        return name in self.values

    def __iter__(self) -> Iterator[str]:
        return iter(self.values)

    def get(self, name: str) -> Any:
        return self.values.get(name)

    def assign(self, name: str, value: Any) -> Assignment:
        """A new assignment with ``name`` set to ``value`` (same memo)."""
        if name not in self.graph:
            raise KeyError(f"no variable {name!r} in the skeleton")
        return Assignment(self.graph, {**self.values, name: value}, self.memo)

    def of_kind(self, kind: str) -> Any:
        """The value of the unique variable of ``kind`` (KeyError when unassigned)."""
        return self.values[self.graph.the(kind).name]

    @property
    def grasp(self) -> Grasp:
        return self.of_kind("grasp")

    @property
    def tool_pose(self) -> ToolPose:
        return self.of_kind("tool_pose")

    @property
    def action(self) -> JointPath:
        return self.of_kind("action")

    def memoised(self, key: Any, compute: Callable[[], V]) -> V:
        """``memo[key]``, computed once by ``compute()``."""
        try:
            return self.memo[key]
        except KeyError:
            value = self.memo[key] = compute()
            return value
