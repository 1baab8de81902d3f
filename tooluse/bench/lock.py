"""One writer per results store: an advisory lock held for the run.

A run that will append to a store takes an exclusive ``flock`` on ``STORE/.lock`` for as long
as it writes, and writes into the file who holds it (process id, host, command line, start
time, UTC). The kernel releases a ``flock`` when its holder's process ends in any way, ``kill
-9`` included, so a lock can never outlive its run; what a killed run leaves is its holder
record, and the next run to take the lock reads it and reports that run as ended without
releasing (its finished trials are whole lines in the store: ``--resume`` runs the rest).
A run that ends normally empties the file before it lets go.

Advisory only: it orders ``tooluse`` runs, not other programs that write into the folder.
``flock`` is local to one machine (on NFS it is emulated by the server; a lock taken on
another host may not be seen).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from tooluse.errors import ToolUseError

__all__ = ["LOCK_FILE", "StoreBusyError", "holder_text", "store_lock"]

LOCK_FILE = ".lock"


class StoreBusyError(ToolUseError):
    """Another run holds the store's lock (exit 2, like any refused input)."""


def holder_text(info: dict[str, Any]) -> str:
    """A holder record in one line: ``pid 123 on host, started <utc>: tooluse bench all ...``."""
    if not info:
        return "a run that left no record"
    argv = " ".join(str(a) for a in info.get("argv", []))[:160]
    return (f"pid {info.get('pid', '?')} on {info.get('host', '?')}, started "
            f"{info.get('utc', '?')}: tooluse {argv}").rstrip(": ")


def _read(fd: int) -> dict[str, Any]:
    os.lseek(fd, 0, os.SEEK_SET)
    data = os.read(fd, 65536)
    try:
        info = json.loads(data.decode("utf-8")) if data.strip() else {}
    except (UnicodeDecodeError, json.JSONDecodeError):
        return {"argv": ["(an unreadable lock record)"]}
    return info if isinstance(info, dict) else {}


@contextlib.contextmanager
def store_lock(root: Path, *, wait: bool = False,
               say: Callable[[str], None] | None = None) -> Iterator[dict[str, Any]]:
    """Hold ``root``'s lock for the ``with`` block; yields the record of a run that ended
    without releasing it (killed), or ``{}``.

    Taken at once, or refused with :class:`StoreBusyError` naming the holder; with ``wait``,
    ``say`` is told whom it waits for and the lock is awaited; ``say`` is also told of a
    killed predecessor. ``root`` must exist."""
    path = Path(root) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        raise ToolUseError(f"{root}: cannot open the store's lock {path}: "
                           f"{exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            who = holder_text(_read(fd))
            if not wait:
                raise StoreBusyError(f"{root}: another run is writing this store ({who}); wait "
                                "for it to end, or give --wait to wait for it") from None
            if say:
                say(f"{root}: waiting for the run writing this store ({who})")
            fcntl.flock(fd, fcntl.LOCK_EX)
        stale = _read(fd)
        if stale and say:
            say(f"{root}: the run before this one ({holder_text(stale)}) ended without "
                "releasing the store (killed?); its finished trials are kept, this run does "
                "the rest")
        me = {"pid": os.getpid(), "host": socket.gethostname(), "argv": sys.argv[1:],
              "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, (json.dumps(me) + "\n").encode("utf-8"))
        os.fsync(fd)
        try:
            yield stale
        finally:
            os.ftruncate(fd, 0)  # a clean end: no holder left behind
    finally:
        os.close(fd)  # closing the last descriptor releases the flock
