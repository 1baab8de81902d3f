"""One writer per results store, and pool workers that end with their run (issue 22): the
store's lock between real processes, a second ``bench all`` refused with the first named, a
killed holder reported, and ``bench all --workers 2`` killed with SIGKILL leaving no process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tooluse.bench.lock import LOCK_FILE, StoreBusyError, store_lock
from tooluse.cli import app

ROOT = Path(__file__).resolve().parents[1]
HOLD = ("import sys, time\nfrom pathlib import Path\nfrom tooluse.bench.lock import store_lock\n"
        "with store_lock(Path(sys.argv[1])):\n    print('held', flush=True)\n"
        "    time.sleep(120)\n")


def _holder(store: Path) -> subprocess.Popen[str]:
    """Another process holding ``store``'s lock (it says ``held`` once it does)."""
    store.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(store)], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_writer_is_refused_naming_the_first_and_a_killed_one_is_reported(
        tmp_path: Path) -> None:
    store = tmp_path / "store"
    holder = _holder(store)
    try:
        with pytest.raises(StoreBusyError, match=rf"another run is writing this store \(pid "
                           rf"{holder.pid} on "), store_lock(store):
            pass
        got: dict[str, object] = {}
        said: list[str] = []

        def waiter() -> None:
            with store_lock(store, wait=True, say=said.append) as st:
                got["stale"] = st

        t = threading.Thread(target=waiter)
        t.start()
        time.sleep(0.5)
        assert "stale" not in got  # still waiting
        assert len(said) == 1 and "waiting for" in said[0] and f"pid {holder.pid}" in said[0]
        holder.send_signal(signal.SIGKILL)  # the kernel releases a killed holder's lock
        holder.wait()
        t.join(timeout=5)
        assert not t.is_alive()
    finally:
        holder.kill()
        holder.wait()
    stale = got["stale"]
    assert isinstance(stale, dict) and stale["pid"] == holder.pid  # its record, reported
    assert len(said) == 2 and "ended without releasing" in said[1] and \
        f"pid {holder.pid}" in said[1]
    assert (store / LOCK_FILE).read_bytes() == b""  # a clean end leaves no holder
    with store_lock(store) as again:
        assert again == {}


def test_bench_all_on_a_store_another_run_writes_exits_2_and_writes_nothing(
        tmp_path: Path) -> None:
    store = tmp_path / "store"
    holder = _holder(store)
    try:
        res = CliRunner().invoke(app, ["bench", "all", "--quick", "--experiment", "ik",
                                       "--task", "screw_driving", "--out", str(store)])
    finally:
        holder.kill()
        holder.wait()
    assert res.exit_code == 2, res.output
    assert "another run is writing this store" in res.output
    assert f"pid {holder.pid}" in res.output and "--wait" in res.output
    assert "Traceback" not in res.output
    assert not (store / "trials.jsonl").exists() and not (store / "runs.jsonl").exists()


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    """Running (a zombie nobody has reaped yet has ended)."""
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux's /proc")
def test_no_worker_outlives_a_bench_all_killed_with_sigkill(tmp_path: Path) -> None:
    """A real ``bench all --workers 2`` with trials in hand when its process is killed: its
    workers (and multiprocessing's resource tracker) are gone 5 s later."""
    cmd = [str(Path(sys.executable).parent / "tooluse"), "bench", "all", "--experiment",
           "solve", "--task", "hammer_pulling", "--engine", "adaptive", "--trials", "40",
           "--workers", "2", "--out", str(tmp_path / "store")]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        lines = tmp_path / "store" / "trials.jsonl"
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and not (lines.exists() and lines.stat().st_size):
            time.sleep(0.1)  # a trial landed: the workers are up and working
        kids = [k for k in _children(proc.pid) if _alive(k)]
        assert len(kids) >= 2, "no workers to watch"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.1)
        assert not [k for k in kids if _alive(k)], "workers outlived their run"
    finally:
        proc.kill()
        proc.wait()
