"""Findings: what is wrong in spec files (each located by line and field), and the error that
carries them to the user; :class:`OptionError`, a value a core function cannot take, which a
command says with its flag (:func:`option_flags`)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from tooluse.errors import ToolUseError, safe_name

__all__ = ["Finding", "OptionError", "SpecError", "format_field", "option_flags"]


def format_field(loc: tuple[str | int, ...]) -> str:
    """A field path as users write it: ``tool_start.chain[0].Bw``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


@dataclass(frozen=True, order=True)
class Finding:
    """One thing wrong with one spec file, located by line and field path (``line`` 0: the
    file as a whole, which has no position: missing, unreadable, not a file)."""

    file: Path
    line: int
    column: int
    field: str
    message: str

    def __str__(self) -> str:
        file = safe_name(self.file)  # a newline or escape in a name stays on its line
        if self.line == 0:
            return f"{file}: {self.message}"
        return f"{file}:{self.line}:{self.column}: {self.field}: {self.message}"


class SpecError(ToolUseError):
    """One or more problems in spec files; ``str()`` lists one per line."""

    def __init__(self, problems: list[Finding]) -> None:
        self.problems = sorted(set(problems))
        super().__init__("\n".join(str(p) for p in self.problems))


class OptionError(ToolUseError):
    """A value a core function cannot take: ``option`` its parameter, ``value`` what it was
    given (None: a switch), ``expected`` what is valid (or why this value cannot be).
    ``str()`` is ``"<option> <value>: <expected>"``; a command says it with its flag instead
    (:func:`option_flags`)."""

    def __init__(self, option: str, value: object, expected: str) -> None:
        self.option, self.value, self.expected = option, value, expected
        super().__init__(self.said_as(option))

    def said_as(self, name: str) -> str:
        """The message with the option called ``name`` (a parameter or a flag)."""
        value = "" if self.value is None else f" {self.value}"
        return f"{name}{value}: {self.expected}"


@contextlib.contextmanager
def option_flags(flags: dict[str, str]) -> Iterator[None]:
    """Within the block, an :class:`OptionError` of a parameter that ``flags`` maps to a
    command-line flag is said with that flag: ``--speed 7.0: expected ...``."""
    try:
        yield
    except OptionError as exc:
        if exc.option not in flags:
            raise
        raise ToolUseError(exc.said_as(flags[exc.option])) from None
