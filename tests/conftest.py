"""Shared fixtures: paths of the built-in specs and a scratch copy of them to break."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
TASKS = ("hammer_pulling", "screw_driving", "wrench_turning", "knife_cutting")


@pytest.fixture
def spec_copy(tmp_path: Path) -> Path:
    """A copy of ``specs/`` and ``tools_stl/`` side by side in a temporary directory."""
    shutil.copytree(SPECS, tmp_path / "specs")
    shutil.copytree(ROOT / "tools_stl", tmp_path / "tools_stl")
    return tmp_path / "specs"
