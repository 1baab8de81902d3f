"""Running trials: in this process, in worker processes, or on a Dask cluster; each result a
record in the store, whatever happened.

:func:`execute` runs one :class:`~tooluse.bench.record.TrialSpec` to a
:class:`~tooluse.bench.record.TrialRecord`: an outcome of the experiment (``ok``/``failed``), an
exception (``error``, with its type and message) or the per-trial limit passed (``timeout``).
The limit interrupts the trial (``SIGALRM``) where the trial runs in a process's main thread
(here and in ``--workers`` processes); on a Dask worker, whose tasks run in threads, a trial
past its limit is recorded as ``timeout`` when it ends.

:func:`run_trials` skips the trials whose ids the store holds, runs the rest and appends each
record as it arrives (only this process writes the store). With ``workers > 1`` trials go to
a pool of spawned processes, with ``dask`` to a ``distributed`` scheduler; each worker process
keeps one :class:`~tooluse.bench.experiment.Context` (its worlds) for the trials it runs.
Trials depend only on their spec, so the records (times aside) do not depend on the number of
workers or the order.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import os
import signal
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from tooluse.bench.catalogue import experiment, record_context
from tooluse.bench.experiment import Context, TrialFailed
from tooluse.bench.record import Result, TrialRecord, TrialSpec
from tooluse.bench.store import Store
from tooluse.engine.plan_file import spec_hash
from tooluse.errors import ToolUseError
from tooluse.provenance import git_commit, machine_info

__all__ = ["RunInfo", "TrialTimeout", "check_fits", "execute", "new_run", "read_line",
           "run_trials", "unrun"]


class TrialTimeout(Exception):  # noqa: N818 - raised by the alarm
    """The trial ran past its limit."""


@dataclass(frozen=True)
class RunInfo:
    """What every record of one invocation shares."""

    run_id: str
    code: dict[str, Any]
    machine: dict[str, Any]


def new_run() -> RunInfo:
    """A fresh run id with the code version and this machine."""
    from tooluse import __version__

    return RunInfo(run_id=uuid.uuid4().hex[:12],
                   code={"version": __version__, **git_commit()}, machine=machine_info())


_CTX: Context | None = None
_LOCK = threading.Lock()


def _context() -> Context:
    global _CTX
    if _CTX is None:
        _CTX = Context()
    return _CTX


@contextlib.contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    """Raise :class:`TrialTimeout` after ``seconds`` (main thread only; elsewhere nothing)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def fire(signum: int, frame: Any) -> None:
        raise TrialTimeout

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def _spec_sha256(ctx: Context, spec: TrialSpec) -> str | None:
    if not spec.task_file:
        return None
    try:
        return ctx.memo(("spec_sha256", spec.task_file, spec.robot), lambda: spec_hash(
            ctx.loaded(spec.task_file, spec.robot)))
    except (ToolUseError, OSError):
        return None


def execute(spec: TrialSpec, run: RunInfo, ctx: Context | None = None) -> TrialRecord:
    """Run one trial to its record (never raises for what the trial does)."""
    ctx = ctx or _context()
    started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    status, reason, constraint = "ok", "", None
    result: Result | None = None
    t0 = time.perf_counter()
    try:
        exp = experiment(spec.experiment)
        with _alarm(spec.time_limit_s):
            outcome = exp.run(spec, ctx)
        status, reason = outcome.status, outcome.reason
        constraint, result = outcome.failed_constraint, outcome.result
        if not (result is None or isinstance(result, exp.Result)):
            raise TypeError(f"the result of experiment {exp.name!r} is a "
                            f"{type(result).__name__}, not its Result model")
    except TrialTimeout:
        status, reason, result = "timeout", f"ran past the trial's limit of " \
            f"{spec.time_limit_s:g} s", None
    except TrialFailed as exc:
        status, reason, constraint, result = "failed", exc.reason, exc.constraint, exc.result
    except Exception as exc:  # a trial that raises is a record with its reason, not a gap
        last = traceback.extract_tb(exc.__traceback__)[-1]
        status, result = "error", None
        reason = (f"{type(exc).__name__}: {exc} (at {Path(last.filename).name}:"
                  f"{last.lineno})")
    seconds = time.perf_counter() - t0
    if status in ("ok", "failed") and seconds > spec.time_limit_s:
        status, reason = "timeout", (f"took {seconds:.1f} s, past the trial's limit of "
                                     f"{spec.time_limit_s:g} s (not interruptible here)")
    if status == "ok" and result is None:
        status, reason = "error", "the trial returned no result"
    return TrialRecord(
        **spec.model_dump(), spec_sha256=_spec_sha256(ctx, spec), code=run.code,
        machine=run.machine, run_id=run.run_id, started_utc=started, status=status,
        reason=reason, failed_constraint=constraint, wall_seconds=seconds, result=result)


def read_line(line: str) -> TrialRecord:
    """A record from a worker's line (its result validated against its model)."""
    return TrialRecord.model_validate_json(line, context=record_context())


def _work(spec_json: str, run: RunInfo) -> str:
    """A worker's entry point: one trial in this process's context, one at a time."""
    with _LOCK:
        return execute(TrialSpec.model_validate_json(spec_json), run).line()


PARENT_POLL_S = 0.5
"""How often a pool worker looks whether the run that started it is still alive (s)."""


def _init_worker() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True,
                     name="tooluse-parent-watch").start()


def _watch_parent(parent: int) -> None:
    """End this worker once its parent has gone (then it is another process's child: a
    killed run, ``kill -9`` included, must not leave workers computing trials nobody will
    store). Every :data:`PARENT_POLL_S`; ``os._exit``, since the trial in hand is lost
    anyway."""
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent:
            os._exit(1)


def run_trials(specs: Sequence[TrialSpec], store: Store, run: RunInfo, *, workers: int = 1,
               dask: str | None = None,
               on_record: Callable[[TrialRecord], None] | None = None,
               done: dict[str, TrialRecord] | None = None) -> list[TrialRecord]:
    """Run the trials the store does not hold (``done``: its records by id, when the caller
    has read them already); append and return their records (in the order they finished).
    ``on_record`` is called after each append (progress). A trial the store holds with other
    params than ``specs`` gives it is refused (ToolUseError): a store is one selection's."""
    done = store.by_id() if done is None else done
    check_fits(specs, store, done)
    todo = [s for s in specs if s.id not in done]
    out: list[TrialRecord] = []

    def land(rec: TrialRecord) -> None:
        store.append(rec)
        out.append(rec)
        if on_record:
            on_record(rec)

    if dask:
        _run_dask(todo, run, dask, land)
    elif workers <= 1:
        ctx = _context()
        for s in todo:
            land(execute(s, run, ctx))
    else:
        _run_pool(todo, run, workers, land)
    return out


def check_fits(specs: Sequence[TrialSpec], store: Store, done: dict[str, TrialRecord]) -> None:
    """Refuse (ToolUseError) trials the store holds with other params than ``specs`` give
    them: a store holds one selection's trials."""
    clash = [s for s in specs if s.id in done and done[s.id].params != s.params]
    if clash:
        s = clash[0]
        raise ToolUseError(
            f"{store.root}: trial {s.id} is in the store with other params "
            f"({_params_diff(done[s.id].params, s.params)}): a store holds the trials of one "
            f"selection; give another store for these sizes ({len(clash)} of {len(specs)} differ)")


def _params_diff(stored: dict[str, Any], wanted: dict[str, Any]) -> str:
    keys = sorted(k for k in {*stored, *wanted} if stored.get(k) != wanted.get(k))
    return "; ".join(f"{k}: stored {stored.get(k)!r}, now {wanted.get(k)!r}" for k in keys[:3])


def _run_pool(todo: Sequence[TrialSpec], run: RunInfo, workers: int,
              land: Callable[[TrialRecord], None]) -> None:
    # spawned processes: no PyBullet client or rich console inherited from this one; at most
    # 2 x workers trials in flight, so a long run does not queue every trial at once
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                             initializer=_init_worker) as pool:
        pending: set[Future[str]] = set()
        it = iter(todo)
        for s in it:
            pending.add(pool.submit(_work, s.model_dump_json(), run))
            if len(pending) >= 2 * workers:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                land(read_line(f.result()))
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(_work, nxt.model_dump_json(), run))


def _run_dask(todo: Sequence[TrialSpec], run: RunInfo, address: str,
              land: Callable[[TrialRecord], None]) -> None:
    """The trials on the scheduler at ``address``. A worker that dies mid-trial is Dask's
    to handle (its tasks run again elsewhere); a trial that kills every worker it runs on
    (Dask gives up after ``distributed.scheduler.allowed-failures`` deaths, 3 by default:
    ``KilledWorker``) becomes an ``error`` record with that reason, and the run goes on."""
    try:
        from distributed import Client, KilledWorker, as_completed
    except ImportError:
        raise ToolUseError("the distributed package is not installed: pip install "
                           "'tooluse[dask]'") from None
    try:
        client = Client(address, timeout="10s")
    except OSError as exc:
        raise ToolUseError(f"{address}: cannot reach the Dask scheduler ({exc})") from None
    try:
        specs = {_key(s): s for s in todo}
        futures = [client.submit(_work, s.model_dump_json(), run, pure=False, key=k)
                   for k, s in specs.items()]
        for f in as_completed(futures):
            try:
                land(read_line(f.result()))
            except KilledWorker as exc:
                land(unrun(specs[f.key], run, "error", f"KilledWorker: {exc}"))
    finally:
        client.close()


def unrun(spec: TrialSpec, run: RunInfo, status: str, reason: str) -> TrialRecord:
    """The record of a trial that did not run to an outcome (its worker died): ``status``
    with ``reason``, no result."""
    return TrialRecord(
        **spec.model_dump(), spec_sha256=None, code=run.code, machine=run.machine,
        run_id=run.run_id, started_utc=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        status=status, reason=reason, wall_seconds=0.0)


def _key(spec: TrialSpec) -> str:
    return "tooluse-trial-" + hashlib.sha1(spec.id.encode()).hexdigest()[:16]
