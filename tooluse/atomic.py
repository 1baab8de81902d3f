"""Writing a file atomically: a reader sees the old file or the new one, never a part.

The one way tooluse writes a result file (plans, traces, STL files, report tables and
figures): the bytes go to ``<name>.tmp`` beside the target, which then replaces it.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

__all__ = ["save_figure", "write_atomic"]


def write_atomic(path: Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` through ``path.tmp``; returns ``path``."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)  # nothing half-written is left behind
        raise
    return path


def save_figure(fig: Any, path: Path, **savefig: Any) -> Path:
    """A matplotlib figure as a PNG at ``path``, atomically."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", **savefig)
    return write_atomic(path, buf.getvalue())
