"""The results store: a directory with append-only JSON Lines.

``trials.jsonl`` holds one :class:`~tooluse.bench.record.TrialRecord` per line; ``runs.jsonl``
one line per ``bench all`` invocation (its command line, selection, code and machine). Each
line is written with one ``write`` on a file opened for appending and then ``fsync``-ed, so a
run killed at any moment (``kill -9``) leaves whole lines and at most one torn last line
without its newline; :meth:`Store.records` ignores that tail (said in ``Store.notes``) and
:meth:`Store.append` cuts it off before writing, so no torn line survives. A run started
again skips the ids the store holds (:meth:`Store.done_ids`): nothing is redone or lost.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from tooluse.bench.catalogue import record_context
from tooluse.bench.record import TrialRecord
from tooluse.errors import ToolUseError

__all__ = ["MAX_LINE_BYTES", "RUNS_FILE", "TRIALS_FILE", "Store"]

TRIALS_FILE = "trials.jsonl"
RUNS_FILE = "runs.jsonl"
MAX_LINE_BYTES = 16_000_000
"""The longest line read (a record is a few kB): a file without newlines is not loaded whole."""


def _append_line(path: Path, line: str) -> None:
    data = line.encode("utf-8")
    if not data.endswith(b"\n") or b"\n" in data[:-1]:
        raise ValueError("a store line is one line ending in a newline")
    _cut_torn_tail(path)
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
        os.fsync(fd)
    finally:
        os.close(fd)


def _cut_torn_tail(path: Path) -> None:
    """Truncate a last line that has no newline (a write cut short by a crash)."""
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        return
    if size == 0:
        return
    with open(path, "rb+") as f:
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return
        # find the last newline; everything after it is torn
        block, pos = 4096, size
        while pos > 0:
            start = max(0, pos - block)
            f.seek(start)
            chunk = f.read(pos - start)
            k = chunk.rfind(b"\n")
            if k >= 0:
                f.truncate(start + k + 1)
                return
            pos = start
        f.truncate(0)


def _said(exc: ValidationError) -> str:
    """The first problem of a record that does not fit: its field, what is wrong, what it
    was."""
    first = exc.errors()[0]
    if first["type"] == "json_invalid":
        return "(record): not a whole JSON record (a line cut short, or corrupt)"
    where = ".".join(str(p) for p in first["loc"]) or "(record)"
    msg = first["msg"].removeprefix("Value error, ")
    got = first.get("input")
    shown = "" if isinstance(got, dict | list) else f" (got {str(got)[:60]!r})"
    return f"{where}: {msg}{shown}"


class Store:
    """The results store at ``root`` (a directory; created on the first append)."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self._notes: dict[str, list[str]] = {}  # per file, from its latest read
        if self.root.exists() and not self.root.is_dir():
            raise ToolUseError(f"{self.root}: the results store is a directory, this is a file")

    @property
    def notes(self) -> list[str]:
        """What the latest read of each file passed over (a torn last line, a repeated
        record), one line each."""
        return [n for notes in self._notes.values() for n in notes]

    @property
    def trials_file(self) -> Path:
        return self.root / TRIALS_FILE

    @property
    def runs_file(self) -> Path:
        return self.root / RUNS_FILE

    def _lines(self, path: Path) -> Iterator[tuple[int, str]]:
        """The lines of ``path`` with their numbers (blank ones skipped). A torn last line (no
        newline: a run killed mid-write) is not yielded and is said in :attr:`notes`; a line
        that is not UTF-8, or longer than :data:`MAX_LINE_BYTES`, and a ``path`` that is not
        a regular file (a directory, a device, a FIFO) are ToolUseErrors naming it."""
        notes = self._notes[str(path)] = []  # this read's, replacing the last one's
        try:
            st = path.stat()
        except FileNotFoundError:
            return
        except OSError as exc:
            raise ToolUseError(f"{path}: cannot read ({exc.strerror or exc})") from None
        if not stat.S_ISREG(st.st_mode):
            raise ToolUseError(f"{path}: not a regular file (a store's {path.name} is a file "
                               "of JSON lines)")
        with open(path, "rb") as f:
            n = 0
            while raw := f.readline(MAX_LINE_BYTES + 1):
                n += 1
                if len(raw) > MAX_LINE_BYTES:
                    raise ToolUseError(f"{path}:{n}: a line longer than {MAX_LINE_BYTES:,} "
                                       "bytes: not a store record")
                if not raw.endswith(b"\n"):
                    notes.append(
                        f"{path}:{n}: a torn last line ({len(raw):,} bytes without a newline: "
                        "a run killed while writing it) is not read; the next run's first "
                        "append cuts it off")
                    return
                try:
                    line = raw.decode("utf-8")
                except UnicodeDecodeError as exc:
                    raise ToolUseError(f"{path}:{n}: not UTF-8 text (byte "
                                       f"{raw[exc.start]:#04x} at column {exc.start + 1})"
                                       ) from None
                if line.strip():
                    yield n, line

    def records(self) -> list[TrialRecord]:
        """Every whole record, in the order written, its ``result`` validated (strictly)
        against its experiment's model. Lines that do not fit are a ToolUseError naming the
        file, the line and the field of each (up to ten); so is an id written twice with
        different records (times aside). The same record twice (a second writer's) is read
        once and said in :attr:`notes`."""
        context = record_context(strict=True)
        seen: dict[str, tuple[int, TrialRecord]] = {}
        out: list[TrialRecord] = []
        bad: list[str] = []
        for n, line in self._lines(self.trials_file):
            try:
                rec = TrialRecord.model_validate_json(line, context=context)
            except ValidationError as exc:
                bad.append(f"{self.trials_file}:{n}: {_said(exc)}")
                if len(bad) == 10:
                    break
                continue
            if rec.id not in seen:
                seen[rec.id] = (n, rec)
                out.append(rec)
                continue
            m, first = seen[rec.id]
            if first.comparable() != rec.comparable():
                bad.append(f"{self.trials_file}:{n}: trial {rec.id} again, with another record "
                           f"than line {m}'s: a store holds one record per trial (remove one)")
            else:
                self._notes[str(self.trials_file)].append(
                    f"{self.trials_file}:{n}: trial {rec.id} again, the same record as line "
                    f"{m}'s (times aside): read once")
        if bad:
            raise ToolUseError("\n".join(bad))
        return out

    def by_id(self) -> dict[str, TrialRecord]:
        """The records by trial id."""
        return {r.id: r for r in self.records()}

    def done_ids(self) -> set[str]:
        """The ids of the trials the store holds."""
        return set(self.by_id())

    def find(self, trial_id: str) -> TrialRecord | None:
        """The record of ``trial_id``, or None."""
        return self.by_id().get(trial_id)

    def holds_trials(self) -> bool:
        """Whether ``trials.jsonl`` exists with anything in it."""
        try:
            return self.trials_file.stat().st_size > 0
        except FileNotFoundError:
            return False

    def append(self, record: TrialRecord) -> None:
        """Append one record durably (one write, fsync)."""
        self.root.mkdir(parents=True, exist_ok=True)
        _append_line(self.trials_file, record.line())

    def add_run(self, meta: dict[str, Any]) -> None:
        """Append the description of one invocation to ``runs.jsonl``."""
        self.root.mkdir(parents=True, exist_ok=True)
        _append_line(self.runs_file, json.dumps(meta, sort_keys=True) + "\n")

    def runs(self) -> list[dict[str, Any]]:
        """Every invocation recorded, in order; a line that is not a JSON object is a
        ToolUseError naming it."""
        out = []
        for n, line in self._lines(self.runs_file):
            try:
                run = json.loads(line)
            except json.JSONDecodeError as exc:
                raise ToolUseError(f"{self.runs_file}:{n}: not JSON ({exc.msg} at column "
                                   f"{exc.colno})") from None
            if not isinstance(run, dict):
                raise ToolUseError(f"{self.runs_file}:{n}: expected a JSON object, got "
                                   f"{type(run).__name__}")
            out.append(run)
        return out
