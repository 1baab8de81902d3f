"""Reading YAML while remembering where every value came from (line and column).

PyYAML composes a node tree with marks; we construct the Python data from the same tree and
record, for every path of keys and indices, the 1-based line and column of its node, so a
validation error on ``("tool_start", "chain", 0, "Bw")`` can point at the line of ``Bw``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tooluse.spec.problems import Problem, format_field

__all__ = ["Located", "read_yaml"]

Loc = tuple[str | int, ...]


@dataclass
class Located:
    """YAML data with the source position of each node."""

    file: Path
    data: Any
    positions: dict[Loc, tuple[int, int]] = field(default_factory=dict)

    def locate(self, loc: Loc) -> tuple[int, int, Loc]:
        """Line, column and YAML path of the deepest node on ``loc``.

        Elements of ``loc`` that are not YAML keys (pydantic's union tags, for example) are
        skipped, so the result is the nearest node the user wrote.
        """
        path: Loc = ()
        for part in loc:
            if (*path, part) in self.positions:
                path = (*path, part)
        line, col = self.positions.get(path, (1, 1))
        return line, col, path

    def problem(self, loc: Loc, message: str, *, shown: Loc | None = None) -> Problem:
        """A problem at ``loc``; ``shown`` overrides the field path printed."""
        line, col, _ = self.locate(loc)
        return Problem(self.file, line, col, format_field(shown if shown is not None else loc),
                       message)


def read_yaml(path: Path) -> tuple[Located | None, list[Problem]]:
    """Parse ``path``; return the located data, or None and the problems that stopped it."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None, [Problem(path, 1, 1, "(file)", "file not found")]
    except (OSError, UnicodeDecodeError) as exc:
        return None, [Problem(path, 1, 1, "(file)", f"cannot read file: {exc}")]
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, [Problem(path, 1, 1, "(top level)", "expected a mapping, got an empty "
                                  "file")]
        problems = _duplicate_keys(node, (), path)
        data = loader.construct_document(node)  # flattens merge keys (<<) in place
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = " ".join(s for s in (exc.context, exc.problem) if s)
        return None, [Problem(path, line, col, "(yaml)", f"malformed YAML: {what}")]
    except yaml.YAMLError as exc:
        return None, [Problem(path, 1, 1, "(yaml)", f"malformed YAML: {exc}")]
    finally:
        loader.dispose()
    located = Located(path, data)
    _record(node, (), located)
    if not isinstance(data, dict):
        problems.append(Problem(path, 1, 1, "(top level)",
                                f"expected a mapping of fields, got {type(data).__name__}"))
    return (None if problems else located), problems


def _duplicate_keys(node: yaml.Node, loc: Loc, file: Path) -> list[Problem]:
    """Keys given twice in one mapping (PyYAML would silently keep the last)."""
    problems: list[Problem] = []
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node)
            line = key_node.start_mark.line + 1
            if key in seen and key != "<<":
                problems.append(Problem(file, line, key_node.start_mark.column + 1,
                                        format_field((*loc, key)),
                                        f"duplicate key (first given on line {seen[key]})"))
            seen.setdefault(key, line)
            problems += _duplicate_keys(value_node, (*loc, key), file)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            problems += _duplicate_keys(item, (*loc, i), file)
    return problems


def _record(node: yaml.Node, loc: Loc, out: Located) -> None:
    """Record positions; after merge flattening the last of equal keys wins, as in the data."""
    out.positions[loc] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node)
            _record(value_node, (*loc, key), out)
            out.positions[(*loc, key)] = (key_node.start_mark.line + 1,
                                          key_node.start_mark.column + 1)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _record(item, (*loc, i), out)
