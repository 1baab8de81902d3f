"""``tooluse validate``: check spec files and directories, collecting every problem."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from tooluse.spec.findings import Finding
from tooluse.spec.resolve import check_file

__all__ = ["ValidationReport", "spec_files", "validate_paths"]


@dataclass
class ValidationReport:
    """Files checked and the problems found (deduplicated, sorted by file and line)."""

    files: list[Path] = field(default_factory=list)
    problems: list[Finding] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


def spec_files(paths: list[Path]) -> list[Path]:
    """The YAML files named by ``paths``: files as given, directories searched recursively."""
    out: list[Path] = []
    for p in paths:
        try:
            folder = p.is_dir()
        except OSError:  # a name too long: read_yaml says so
            folder = False
        if folder:
            out += sorted(q for q in p.rglob("*") if q.suffix in (".yaml", ".yml") and q.is_file())
        else:
            out.append(p)
    return out


def validate_paths(paths: list[Path]) -> ValidationReport:
    """Validate every spec file under ``paths`` (tasks with the files they reference)."""
    report = ValidationReport(files=spec_files(paths))
    found: set[Finding] = set()
    for f in report.files:
        found.update(check_file(f))
    report.problems = sorted(found)
    return report
