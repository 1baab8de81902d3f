"""The constraint graph of a task: the plan skeleton's variables as nodes in the order the
engines assign them.

A node is one decision variable (thesis Fig. 3.2) with its kind, the variables it depends on
(directly, and all its ancestors), the constraints its skeleton entry lists, the named
configurations a path runs between, and the stage that holds it with the contacts that stage
allows. Nothing here names a variable: code asks the graph for "the variable of kind action",
"the path variables", and gets the skeleton's own names back.

Order: dependencies first; among variables whose dependencies are all placed, the lower kind
rank (grasp, tool pose, action, paths) and then the earlier skeleton entry goes first. The
execution order (what the robot does in turn) is the stages' order, variables within a stage
in the order the stage lists them.
"""

from __future__ import annotations

from dataclasses import dataclass

from tooluse.spec.task import TaskSpec

__all__ = ["KINDS", "PATH_KINDS", "Graph", "VariableNode", "compile_graph"]

KINDS = ("grasp", "tool_pose", "action", "transit", "transfer")
"""Variable kinds in their rank order."""
PATH_KINDS = ("transit", "transfer")
"""Kinds of the collision-free paths between named configurations."""
_RANK = {"grasp": 0, "tool_pose": 1, "action": 2, "transit": 3, "transfer": 3}


@dataclass(frozen=True)
class VariableNode:
    """One decision variable of the skeleton."""

    name: str
    kind: str  # one of KINDS
    depends_on: tuple[str, ...]
    ancestors: frozenset[str]  # every variable it depends on, directly or not
    constraints: tuple[str, ...]  # as the skeleton lists them
    start: str | None  # a path's named start configuration
    end: str | None
    stage: str
    allowed: tuple[tuple[str, str], ...]  # the contacts its stage allows

    @property
    def is_path(self) -> bool:
        """A transit or transfer path."""
        return self.kind in PATH_KINDS


class Graph:
    """The nodes of a skeleton in assignment order, with lookups by name and kind."""

    def __init__(self, nodes: list[VariableNode], execution: list[str]) -> None:
        self.order: tuple[VariableNode, ...] = tuple(nodes)
        self._by_name = {n.name: n for n in nodes}
        self.execution: tuple[str, ...] = tuple(execution)
        """Names of the action and path variables in the order the robot executes them."""

    def __getitem__(self, name: str) -> VariableNode:
        return self._by_name[name]

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(self.order)

    def __len__(self) -> int:
        return len(self.order)

    def of_kind(self, *kinds: str) -> list[VariableNode]:
        """The nodes of these kinds, in assignment order."""
        return [n for n in self.order if n.kind in kinds]

    def the(self, kind: str) -> VariableNode:
        """The node of ``kind`` (grasp, tool_pose and action are unique in a skeleton)."""
        found = self.of_kind(kind)
        if len(found) != 1:
            raise KeyError(f"expected exactly one variable of kind {kind!r}, got {len(found)}")
        return found[0]

    def paths(self) -> list[VariableNode]:
        """The transit and transfer nodes, in assignment order."""
        return self.of_kind(*PATH_KINDS)

    def position(self, name: str) -> int:
        """Index of ``name`` in the assignment order."""
        return next(i for i, n in enumerate(self.order) if n.name == name)


def compile_graph(task: TaskSpec) -> Graph:
    """The graph of ``task``'s skeleton (validated: names known, acyclic, every variable in
    one stage)."""
    sk = task.skeleton
    entries = {v.name: v for v in sk.variables}
    listed = {v.name: i for i, v in enumerate(sk.variables)}
    stage_of = {name: st for st in sk.stages for name in st.variables}

    ancestors: dict[str, frozenset[str]] = {}

    def up(name: str) -> frozenset[str]:
        if name not in ancestors:
            deps = entries[name].depends_on
            ancestors[name] = frozenset(deps).union(*(up(d) for d in deps))
        return ancestors[name]

    placed: list[str] = []
    remaining = set(entries)
    while remaining:
        ready = [n for n in remaining if all(d in placed for d in entries[n].depends_on)]
        nxt = min(ready, key=lambda n: (_RANK[entries[n].kind], listed[n]))
        placed.append(nxt)
        remaining.remove(nxt)
    nodes = []
    for name in placed:
        v = entries[name]
        stage = stage_of[name]
        nodes.append(VariableNode(
            name=name, kind=v.kind, depends_on=tuple(v.depends_on), ancestors=up(name),
            constraints=tuple(v.constraints), start=v.from_, end=v.to, stage=stage.name,
            allowed=tuple((a, b) for a, b in stage.allowed_contacts)))
    execution = [name for st in sk.stages for name in st.variables
                 if entries[name].kind in ("action", *PATH_KINDS)]
    return Graph(nodes, execution)
