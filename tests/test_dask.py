"""``bench all --dask`` against a real Dask scheduler and two ``dask worker`` processes on
localhost (started and stopped here): a worker killed with SIGKILL mid-run loses no trial and
duplicates none; a trial that kills every worker it runs on becomes an ``error`` record with
the reason, and the run goes on. The experiment is a plugin (an entry point in a dist-info
folder on the workers' PYTHONPATH), so the workers know it as the client does."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tooluse.bench.store import Store

distributed = pytest.importorskip("distributed")

BIN = Path(sys.executable).parent
PLUGIN = '''"""A Dask test experiment: trials that sleep, and one that kills its worker."""
import os
import signal
import time

from tooluse.bench.catalogue import Entry
from tooluse.bench.experiment import Draft, Experiment, Outcome, Sized
from tooluse.bench.record import Result
from tooluse.report.rows import Tally
from tooluse.report.table import Table
from tooluse.report.view import View


class NapResult(Result):
    pid: int


class Naps(Experiment):
    name = "naps"
    description = "sleeps; the 'suicide' variant kills its worker"
    Result = NapResult
    time_limit_s = 60.0
    size = Sized(full=16, quick=1)

    def drafts(self, sel):
        n = self.size.count(sel)
        return [Draft("", "nap", i, {}) for i in range(n)] + [Draft("", "suicide", 0, {})]

    def run(self, spec, ctx):
        if spec.variant == "suicide":
            os.kill(os.getpid(), signal.SIGKILL)
        time.sleep(0.4)
        return Outcome(NapResult(pid=os.getpid()))


class NapView(View):
    experiment = "naps"
    title = "Naps"

    def aggregate(self, records):
        return Tally.of(records)

    def tables(self, agg):
        return [Table("naps", "Naps", ["trials", "ok"], [[str(agg.n), str(agg.ok)]])]


EXPERIMENT = Naps()
VIEW = NapView()
ENTRY = Entry("naps", "naps_plugin", "naps_plugin")
'''


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def cluster(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[str, dict]]:
    site = tmp_path / "site"
    site.mkdir()
    (site / "naps_plugin.py").write_text(PLUGIN)
    dist = site / "naps_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: naps-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[tooluse.experiments]\nnaps = naps_plugin:ENTRY\n")
    monkeypatch.syspath_prepend(str(site))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get(
        "PYTHONPATH", "")]), "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "2"}
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                               str(port), "--dashboard-address", ":0"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)]
    time.sleep(1.0)
    for name in ("w1", "w2"):
        procs.append(subprocess.Popen(
            [str(BIN / "dask"), "worker", address, "--nworkers", "1", "--nthreads", "1",
             "--name", name, "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, start_new_session=True))
    try:
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, env
    finally:
        for p in procs:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def _worker_pids(address: str) -> list[int]:
    """The pids of the worker processes (not their nannies)."""
    with distributed.Client(address, timeout="30s") as client:
        return sorted(client.run(os.getpid).values())


def test_a_killed_worker_loses_no_trial_and_a_trial_that_kills_workers_is_an_error(
        cluster: tuple[str, dict], tmp_path: Path) -> None:
    address, env = cluster
    store = tmp_path / "store"
    before = _worker_pids(address)
    run = subprocess.Popen([str(BIN / "tooluse"), "bench", "all", "--experiment", "naps",
                            "--dask", address, "--out", str(store), "--json"], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = store / "trials.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if lines.exists() and len(lines.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    os.kill(before[0], signal.SIGKILL)  # one worker process dies mid-run
    stdout, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr[-2000:]
    records = Store(store).records()
    ids = [json.loads(x)["id"] for x in lines.read_text().splitlines()]
    assert len(ids) == len(set(ids)) == 17  # every trial landed exactly once
    naps = [r for r in records if r.variant == "nap"]
    assert len(naps) == 16 and all(r.status == "ok" for r in naps)
    assert len({r.result.pid for r in naps}) >= 2  # both workers ran trials
    (dead,) = [r for r in records if r.variant == "suicide"]
    assert dead.status == "error" and dead.reason.startswith("KilledWorker: ")
    assert dead.result is None
    assert json.loads(stdout)["by_status"] == {"ok": 16, "failed": 0, "error": 1,
                                               "timeout": 0}
