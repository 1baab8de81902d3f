"""Writing a file atomically: a reader sees the old file or the new one, never a part.

The one way tooluse writes a result file (plans, traces, STL files, report tables and
figures): the bytes go to a temporary file beside the target (:func:`temp_path`), which then
replaces it.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

__all__ = ["save_figure", "temp_path", "write_atomic"]

NAME_MAX = 255
"""The longest file name (bytes) of the usual file systems (ext4, xfs, btrfs, tmpfs)."""


def temp_path(path: Path) -> Path:
    """A temporary name beside ``path`` that fits :data:`NAME_MAX` whatever ``path``'s name
    (a legal 254-byte name has no room for a suffix): ``.<start of the name>.<pid>.tmp``,
    hidden, unique to this process."""
    path = Path(path)
    tail = f".{os.getpid()}.tmp"
    head = os.fsencode(path.name)[:NAME_MAX - len(tail) - 1].decode("utf-8", "ignore")
    return path.with_name(f".{head}{tail}")


def write_atomic(path: Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` through :func:`temp_path`; returns
    ``path``."""
    path = Path(path)
    tmp = temp_path(path)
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
