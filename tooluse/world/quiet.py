"""Keep PyBullet's C-level prints (build time, argv, VHACD progress) off stdout.

Commands that take ``--json`` promise one JSON object on stdout; PyBullet writes to the C
``stdout`` from native code, which Python's ``sys.stdout`` redirection cannot catch. This
context manager points file descriptor 1 at /dev/null and flushes the C buffers around it.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator

__all__ = ["quiet_stdout"]

try:
    _libc: ctypes.CDLL | None = ctypes.CDLL(None)
except OSError:  # pragma: no cover - non-POSIX
    _libc = None


def _flush() -> None:
    sys.stdout.flush()
    if _libc is not None:
        _libc.fflush(None)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence fd 1 (C and Python writes alike) inside the block."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # captured stdout (pytest, CliRunner)
        fd = 1
    _flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        _flush()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)
