"""What the fuzz tests share: the paths to every value of a JSON or YAML tree, values of the
wrong type or absurd size, one mutation, and the check that a command ended cleanly."""

from __future__ import annotations

from typing import Any

from hypothesis import strategies as st

__all__ = ["DELETE", "VALUES", "clean", "leaves", "mutate"]


def leaves(node: Any, at: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths to every value of a YAML tree (mappings and lists too, not only scalars)."""
    out = [at] if at else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += leaves(v, (*at, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += leaves(v, (*at, i))
    return out


VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from([0, -1, 1e-12, 1e12, 1e300, "", "nan", [], {}, [0.0, 0.0, 0.0],
                     [[0.0, 0.0]] * 6, "../../../etc/passwd", "robot", "C0"]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=7))
DELETE = object()


def mutate(tree: Any, path: tuple[Any, ...], value: Any) -> None:
    parent = tree
    for p in path[:-1]:
        parent = parent[p]
    if value is DELETE:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value


def clean(res: Any, codes: set[int]) -> None:
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception
    text = res.output
    assert "Traceback" not in text and "internal error" not in text, text[-2000:]
    assert res.exit_code in codes, text[-2000:]
