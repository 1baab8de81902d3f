"""The bad-input corpus from outside: every case of tests/bad_inputs.py run through the
installed console script in a process of its own, under a memory cap, with its wall time and
peak memory measured; a case passes when its exit code is the corpus's and its words are in
the output. Not a test (it takes minutes): ``python -m tests.corpus_costs [--cap-gb 6]
[--out FILE]`` prints one line per case and the worst time and memory, and writes them as
JSON with ``--out``."""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from tests.bad_inputs import CASES, Bad
from tests.test_bad_input import _prepare, _write_plan

ROOT = Path(__file__).resolve().parents[1]


def _limit(cap_bytes: int) -> Any:
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (cap_bytes, cap_bytes))
    return apply


def _planned(root: Path) -> tuple[str, dict[str, Any]]:
    from tooluse.engine.solve import solve_task

    shutil.copytree(ROOT / "specs", root / "specs")
    shutil.copytree(ROOT / "tools_stl", root / "tools_stl")
    return str(root), solve_task(root / "specs" / "screw_driving.yaml", seed=0).record


def run_case(case: Bad, planned: tuple[str, dict[str, Any]], cap: int) -> dict[str, Any]:
    """One case in a scratch copy of the specs, through the console script: its exit code,
    whether it matched the corpus, wall time (s) and peak resident memory (MB)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        specs = tmp_path / "specs"
        shutil.copytree(ROOT / "specs", specs)
        shutil.copytree(ROOT / "tools_stl", tmp_path / "tools_stl")
        if case.plan is not None:
            _write_plan(case, planned, specs, tmp_path)
        _prepare(case, specs)
        argv = [a.replace("{specs}", str(specs)).replace("{tmp}", str(tmp_path))
                for a in case.argv]
        tooluse = Path(sys.executable).parent / "tooluse"
        t0 = time.perf_counter()
        with tempfile.TemporaryFile("w+") as log:
            proc = subprocess.Popen([str(tooluse), *argv], stdout=log, stderr=log, cwd=ROOT,
                                    preexec_fn=_limit(cap))
            timer = threading.Timer(300, proc.kill)
            timer.start()
            _, status, usage = os.wait4(proc.pid, 0)  # this child's own peak memory
            timer.cancel()
            proc.returncode = os.waitstatus_to_exitcode(status)
            log.seek(0)
            code, text = proc.returncode, log.read()
        wall = time.perf_counter() - t0
    ok = (code == case.code and all(w in text for w in case.words)
          and "Traceback" not in text and "internal error" not in text)
    return {"id": case.id, "code": code, "ok": ok, "wall_s": round(wall, 3),
            "peak_mb": round(usage.ru_maxrss / 1024, 1),
            "said": "" if ok else text[-400:]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cap-gb", type=float, default=6.0)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    cap = int(args.cap_gb * 2**30)
    with tempfile.TemporaryDirectory() as root:
        planned = _planned(Path(root))
        rows = []
        for case in CASES:
            row = run_case(case, planned, cap)
            rows.append(row)
            print(f"{'ok ' if row['ok'] else 'BAD'} {row['code']:>3} {row['wall_s']:7.2f} s "
                  f"{row['peak_mb']:8.1f} MB  {case.id}", flush=True)
    worst_t = max(rows, key=lambda r: r["wall_s"])
    worst_m = max(rows, key=lambda r: r["peak_mb"])
    from tooluse.provenance import provenance

    summary = {"provenance": provenance(None), "cases": len(rows),
               "matched": sum(r["ok"] for r in rows),
               "exit_3": sum(r["code"] == 3 for r in rows),
               "aborted": sum(r["code"] < 0 or r["code"] > 3 for r in rows),
               "worst_wall": worst_t, "worst_memory": worst_m, "cap_gb": args.cap_gb,
               "rows": rows}
    print(json.dumps({k: v for k, v in summary.items() if k not in ("rows", "provenance")},
                     indent=1))
    if args.out is not None:
        args.out.write_text(json.dumps(summary, indent=1) + "\n")
    os._exit(0 if summary["matched"] == summary["cases"] else 1)


if __name__ == "__main__":
    main()
