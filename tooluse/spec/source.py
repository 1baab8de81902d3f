"""Reading YAML while remembering where every value came from (line and column).

PyYAML composes a node tree with marks; we construct the Python data from the same tree and
record, for every path of keys and indices, the 1-based line and column of its node, so a
validation error on ``("tool_start", "chain", 0, "Bw")`` can point at the line of ``Bw``.
"""

from __future__ import annotations

import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tooluse.spec.findings import Finding, format_field

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "Located", "file_problem", "inside",
           "read_yaml"]

SPECIAL_ROOTS = ("/proc/", "/sys/", "/dev/")
"""Where files are the kernel's, not data (``/proc/self/mem`` is a 'regular' file of size 0
that reads the process's memory): refused wherever a file is read."""


def file_problem(path: Path, expected: str) -> str | None:
    """Why ``path`` is not a file to read as ``expected`` (e.g. "a YAML file"), or None: not
    there, unreadable (a symlink loop, a name too long), not a regular file (a directory,
    FIFO or device, followed through symlinks), or a file of /proc, /sys or /dev."""
    try:
        st = Path(path).stat()
    except FileNotFoundError:
        return f"file not found: expected {expected} at {path}"
    except (OSError, RuntimeError) as exc:
        return f"cannot read {path}: {getattr(exc, 'strerror', None) or exc}"
    try:
        real = str(Path(path).resolve())
    except (OSError, RuntimeError) as exc:
        return f"cannot read {path}: {exc}"
    if not stat.S_ISREG(st.st_mode) or real.startswith(SPECIAL_ROOTS) or \
            real.rstrip("/") in ("/proc", "/sys", "/dev"):
        return (f"not a regular file (a directory, FIFO, device or a file of /proc, /sys or "
                f"/dev): {path}; expected {expected}")
    return None


def inside(path: Path, root: Path) -> bool:
    """``path`` resolved lies within ``root`` resolved (a ``pybullet_data:`` or ``tooluse:``
    name may not climb out of its package's folder with ``..``)."""
    try:
        return Path(path).resolve().is_relative_to(Path(root).resolve())
    except (OSError, RuntimeError):
        return False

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

    def problem(self, loc: Loc, message: str, *, shown: Loc | None = None) -> Finding:
        """A problem at ``loc``; ``shown`` overrides the field path printed."""
        line, col, _ = self.locate(loc)
        return Finding(self.file, line, col, format_field(shown if shown is not None else loc),
                       message)


MAX_BYTES = 1_000_000
"""The largest spec file read, bytes (the built-in ones are under 10 kB)."""
MAX_NODES = 100_000
"""The most YAML nodes a spec may have with its aliases expanded (a billion-laughs file has
billions)."""
MAX_DEPTH = 64
"""The deepest nesting of mappings and sequences a spec may have."""


def read_yaml(path: Path) -> tuple[Located | None, list[Finding]]:
    """Parse ``path``; return the located data, or None and the problems that stopped it.
    Refuses what is not a regular file, files over :data:`MAX_BYTES`, NUL and other
    characters YAML forbids, nesting deeper than :data:`MAX_DEPTH`, aliases that contain
    themselves and aliases that expand past :data:`MAX_NODES` nodes."""
    def stop(message: str, field: str = "(file)", line: int = 0,
             col: int = 0) -> tuple[None, list[Finding]]:  # line 0: the file as a whole
        return None, [Finding(path, line, col, field, message)]

    try:
        st = path.stat()
    except FileNotFoundError:
        return stop("file not found")
    except OSError as exc:  # a symlink loop, a permission, a name too long
        return stop(f"cannot read file: {exc.strerror or exc}")
    if not stat.S_ISREG(st.st_mode) or file_problem(path, "") is not None:
        return stop("not a regular file (a directory, FIFO or device): expected a YAML file")
    if st.st_size > MAX_BYTES:
        return stop(f"file too large: {st.st_size:,} bytes; a spec file has at most "
                    f"{MAX_BYTES:,}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return stop(f"cannot read file: {exc}")
    loader: yaml.SafeLoader | None = None
    try:
        loader = yaml.SafeLoader(text)
        node = loader.get_single_node()
        if node is None:
            return stop("expected a mapping, got an empty file", "(top level)")
        shape = _check_shape(node)
        if shape is not None:
            line, col, message = shape
            return stop(message, "(yaml)", line, col)
        problems = _duplicate_keys(node, (), path)
        data = loader.construct_document(node)  # flattens merge keys (<<) in place
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = " ".join(s for s in (exc.context, exc.problem) if s)
        return stop(f"malformed YAML: {what}", "(yaml)", line, col)
    except yaml.YAMLError as exc:  # the reader's errors (NUL, control characters) too
        return stop(f"malformed YAML: {exc}".replace("\n", " "), "(yaml)")
    except RecursionError:
        return stop(f"nested too deeply: a spec nests at most {MAX_DEPTH} levels", "(yaml)")
    finally:
        if loader is not None:
            loader.dispose()
    located = Located(path, data)
    _record(node, (), located)
    if not isinstance(data, dict):
        problems.append(Finding(path, 1, 1, "(top level)",
                                f"expected a mapping of fields, got {type(data).__name__}"))
    return (None if problems else located), problems


def _check_shape(root: yaml.Node) -> tuple[int, int, str] | None:
    """(line, column, message) of the first node that breaks the limits, or None: nesting
    deeper than :data:`MAX_DEPTH`, an alias to a node that contains it, more than
    :data:`MAX_NODES` nodes counting every alias expanded."""
    count = 0
    stack: list[tuple[yaml.Node, int, frozenset[int]]] = [(root, 0, frozenset())]
    while stack:
        node, depth, above = stack.pop()
        count += 1
        mark = node.start_mark
        where = (mark.line + 1, mark.column + 1)
        if count > MAX_NODES:
            return (*where, f"too many nodes: over {MAX_NODES:,} with its aliases expanded "
                    "(an alias bomb?)")
        if depth > MAX_DEPTH:
            return (*where, f"nested too deeply: a spec nests at most {MAX_DEPTH} levels")
        if id(node) in above:
            return (*where, "an alias refers to a node that contains it (a cycle)")
        if isinstance(node, yaml.MappingNode):
            inner = above | {id(node)}
            for k, v in node.value:
                stack.append((k, depth + 1, inner))
                stack.append((v, depth + 1, inner))
        elif isinstance(node, yaml.SequenceNode):
            inner = above | {id(node)}
            stack.extend((item, depth + 1, inner) for item in node.value)
    return None


def _duplicate_keys(node: yaml.Node, loc: Loc, file: Path) -> list[Finding]:
    """Keys given twice in one mapping (PyYAML would silently keep the last)."""
    problems: list[Finding] = []
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node)
            line = key_node.start_mark.line + 1
            if key in seen and key != "<<":
                problems.append(Finding(file, line, key_node.start_mark.column + 1,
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
