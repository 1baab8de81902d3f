"""How many cases one cone program of the force problem should take (``statics/socp.CHUNK``).

Records every ``socp.solve`` call of one grasps trial of the hammer (``tooluse bench all
--experiment grasps --task hammer_pulling --trials 1`` into a throw-away store), then solves
those calls again with the cases split into programs of at most N, best of two runs per N:

    python results/chunk_size.py

Prints the seconds per N (one program per call, 32, 16, 12, 8, 4). Not a stored result: its
times depend on the machine and its load.
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
import time
from typing import Any

import numpy as np

import tooluse.constraints.forces as forces
import tooluse.statics.socp as socp


def capture() -> list[tuple[tuple[Any, ...], dict[str, Any]]]:
    from tooluse.cli import run

    calls: list[tuple[tuple[Any, ...], dict[str, Any]]] = []
    original = forces.solve

    def record(*args: Any, **kwargs: Any) -> Any:
        calls.append((args, kwargs))
        return original(*args, **kwargs)

    forces.solve = record
    with tempfile.TemporaryDirectory() as out:
        sys.argv = ["tooluse", "bench", "all", "--experiment", "grasps", "--task",
                    "hammer_pulling", "--trials", "1", "--out", f"{out}/store", "--json"]
        with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
            run()
    forces.solve = original
    return calls


def seconds(calls: list[tuple[tuple[Any, ...], dict[str, Any]]], chunk: int) -> float:
    socp.CHUNK = chunk
    best = np.inf
    for _ in range(2):
        t = time.perf_counter()
        for args, kwargs in calls:
            socp.solve(*args, **kwargs)
        best = min(best, time.perf_counter() - t)
    return float(best)


if __name__ == "__main__":
    calls = capture()
    print(f"{len(calls)} calls of socp.solve", file=sys.stderr)
    for n in (10**6, 32, 16, 12, 8, 4):
        label = "one program per call" if n == 10**6 else f"at most {n} cases"
        print(f"{label}: {seconds(calls, n):.3f} s")
