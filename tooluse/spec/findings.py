"""Findings: what is wrong in spec files (each located by line and field), and the error that
carries them to the user."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tooluse.errors import ToolUseError

__all__ = ["Finding", "SpecError", "format_field"]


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
    """One thing wrong with one spec file, located by line and field path."""

    file: Path
    line: int
    column: int
    field: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.field}: {self.message}"


class SpecError(ToolUseError):
    """One or more problems in spec files; ``str()`` lists one per line."""

    def __init__(self, problems: list[Finding]) -> None:
        self.problems = sorted(set(problems))
        super().__init__("\n".join(str(p) for p in self.problems))
