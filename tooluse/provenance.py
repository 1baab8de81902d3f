"""Where a result came from: code version, commit, machine, time."""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from tooluse import __version__

__all__ = ["git_commit", "provenance"]


def git_commit(root: Path | None = None) -> dict[str, Any]:
    """The git commit of the code that runs, and whether a tracked file outside ``results/``
    had uncommitted changes (``dirty``; the results a run of several benchmarks writes one
    after another are not the code that made them)."""
    root = root or Path(__file__).resolve().parents[1]
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                             text=True, check=True, timeout=10).stdout.strip()
        dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no",
                                     "--", ".", ":(exclude)results"],
                                    cwd=root, capture_output=True, text=True, check=True,
                                    timeout=10).stdout.strip())
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": sha, "dirty": dirty}


def provenance(seed: int | None = None) -> dict[str, Any]:
    """A record of what produced a result: version, commit, machine, seed and time (UTC)."""
    return {
        "tooluse_version": __version__,
        **git_commit(),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.machine(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "numpy": np.__version__,
        },
        "seed": seed,
        "utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
