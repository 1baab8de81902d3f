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
    sys.stderr.flush()
    if _libc is not None:
        _libc.fflush(None)


@contextlib.contextmanager
def quiet_stdout(stderr: bool = False) -> Iterator[None]:
    """Silence fd 1 (C and Python writes alike) inside the block; with ``stderr``, fd 2 too
    (PyBullet's build-time banner goes there on import)."""
    fds = []
    for stream, default in ((sys.stdout, 1), *(((sys.stderr, 2),) if stderr else ())):
        try:
            fds.append(stream.fileno())
        except (AttributeError, OSError, ValueError):  # captured (pytest, CliRunner)
            fds.append(default)
    _flush()
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            os.dup2(devnull, fd)
        yield
    finally:
        _flush()
        for fd, s in zip(fds, saved, strict=True):
            os.dup2(s, fd)
            os.close(s)
        os.close(devnull)
