"""A damaged results store read by ``tooluse report`` (issue 22): every line accounted for. A
torn last line is said and passed over, a repeated record is read once and said, and anything
else unreadable is one located error with exit 2, never a traceback or exit 3. The records
are real ones, from the committed quick store."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tooluse.bench.store import Store
from tooluse.cli import app

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "results" / "quick"


def _lines() -> list[str]:
    """The quick store's ik records (3 lines), and its runs."""
    lines = [ln for ln in (QUICK / "trials.jsonl").read_text().splitlines(keepends=True)
             if json.loads(ln)["experiment"] == "ik"]
    assert len(lines) >= 2
    return lines


def _store(tmp_path: Path, trials: bytes) -> Path:
    store = tmp_path / "store"
    store.mkdir()
    (store / "trials.jsonl").write_bytes(trials)
    (store / "runs.jsonl").write_bytes((QUICK / "runs.jsonl").read_bytes())
    return store


def _report(store: Path) -> tuple[int, str]:
    res = CliRunner().invoke(app, ["report", str(store), "--out", str(store / "report")])
    assert "Traceback" not in res.output and res.exit_code != 3, res.output
    return res.exit_code, res.output


def test_a_torn_last_line_is_said_and_the_rest_reported(tmp_path: Path) -> None:
    lines = _lines()
    store = _store(tmp_path, "".join(lines).encode() + lines[0][:50].encode())
    code, out = _report(store)
    assert code == 0, out
    n = len(lines) + 1
    assert f"trials.jsonl:{n}: a torn last line (50 bytes without a newline" in out
    assert f"{len(lines)} trials in" in out
    st = Store(store)
    assert len(st.records()) == len(lines) and len(st.records()) == len(lines)
    assert len(st.notes) == 1 and "torn last line" in st.notes[0]  # a read again: said once


def test_an_id_twice_with_another_record_is_a_located_error(tmp_path: Path) -> None:
    lines = _lines()
    rec = json.loads(lines[0])
    rec["result"]["targets"] = rec["result"]["targets"] + 1
    store = _store(tmp_path, "".join(lines).encode() + (json.dumps(rec) + "\n").encode())
    code, out = _report(store)
    assert code == 2
    assert (f"trials.jsonl:{len(lines) + 1}: trial {rec['id']} again, with another record than "
            "line 1's") in " ".join(out.split())


def test_the_same_record_twice_is_read_once_and_said(tmp_path: Path) -> None:
    lines = _lines()
    rec = json.loads(lines[0])
    rec["wall_seconds"] += 1.0  # a second writer's: the same trial, another time
    store = _store(tmp_path, "".join(lines).encode() + (json.dumps(rec) + "\n").encode())
    code, out = _report(store)
    assert code == 0, out
    assert "the same record as line 1's (times aside): read once" in " ".join(out.split())
    assert f"{len(lines)} trials in" in out


@pytest.mark.parametrize("damage, said", [
    ("utf8", "trials.jsonl:2: not UTF-8 text (byte 0xff at column 3)"),
    ("directory", "trials.jsonl: not a regular file"),
    ("dev_zero", "trials.jsonl: not a regular file"),
    ("runs", "runs.jsonl:2: not JSON"),
    ("runs_array", "runs.jsonl:1: expected a JSON object, got list"),
])
def test_an_unreadable_store_is_one_located_error(tmp_path: Path, damage: str,
                                                  said: str) -> None:
    lines = _lines()
    store = _store(tmp_path, "".join(lines).encode())
    trials = store / "trials.jsonl"
    if damage == "utf8":
        trials.write_bytes(lines[0].encode() + b'{"\xff\xfe": 1}\n' + lines[1].encode())
    elif damage in ("directory", "dev_zero"):
        trials.unlink()
        if damage == "directory":
            trials.mkdir()
        else:
            os.symlink("/dev/zero", trials)
    elif damage == "runs":
        (store / "runs.jsonl").write_bytes(
            (QUICK / "runs.jsonl").read_bytes().splitlines(keepends=True)[0] + b"garbage\n")
    else:
        (store / "runs.jsonl").write_bytes(b"[1, 2]\n")
    t0 = time.monotonic()
    code, out = _report(store)
    assert code == 2 and said in " ".join(out.split()), out
    assert time.monotonic() - t0 < 30  # /dev/zero is not read
