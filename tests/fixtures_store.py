"""A small hand-made results store whose numbers tests/test_report.py checks by hand
(:func:`write_fixture_store`), by experiment:

- ``grasps``, screw_driving: 10 trials (indices 0-9) of ``n_grasps`` 11, so index 10 is
  missing; 8 measured (r0-r7 below), index 8 raised (error), index 9 timed out.

  ====  ==  ==  ==  ==  ===  =====  ===  =========  ======  ======
  r     C0  C1  C2  C3  Kin  Force  All  s C0       s C1C2  s C3
  ====  ==  ==  ==  ==  ===  =====  ===  =========  ======  ======
  0     T   T   T   T   T    T      T    0.001      1       0.5
  1     T   T   T   T   T    T      T    0.002      2       1.0
  2     T   T   T   F   .    T      .    0.003      3       10
  3     T   T   F   T   T    .      .    0.004      4       2.0
  4     T   F   T   T   .    T      .    0.005      5       2.5
  5     T   T   T   T   T    T      T    0.006      6       3.0
  6     F   T   T   T   T    .      .    0.007      7       3.5
  7     T   F   F   F   .    .      .    0.008      8       10
  ====  ==  ==  ==  ==  ===  =====  ===  =========  ======  ======

  Counts of 8: C0 7, C1 6, C2 6, C3 6, Kin 5, Force 5, All 3. Times: C0 success
  [1, 2, 3, 4, 5, 6, 8] ms: median 4 ms, quartiles 2.5 and 5.5 ms; C1C2 success (r0, r1, r2,
  r5, r6) [1, 2, 3, 6, 7] s: median 3 [2, 6]; failure [4, 5, 8]: 5 [4.5, 6.5]; C3 success
  [0.5, 1, 2, 2.5, 3, 3.5]: 2.25 [1.25, 2.875]; failure [10, 10].
  Critical load scales by statics (x hard; levels none 0, easy 0.5, hard 1): C0 4, 3, 2, 1.5,
  1.2, 1.0, 0.6, 1.1 and C2 5, 2, 1.5, 0.4, 3, 1.0, 8, 0.9 (so the flags C0 and C2 above are
  s* >= 1); jointly the lesser; All jointly where C1 and C3 hold, else 0. With the thesis's
  loads every scale halved. At easy by statics: C0 8, C2 7; at hard with the thesis's loads:
  C0 3 (r0-r2), C2 4 (r0, r1, r4, r6).

- ``grasps``, hammer_pulling: 3 trials of ``n_grasps`` 3: 2 ok (C0..C3 all true; one with C2
  false), 1 failed with its result (all false); scales 2 where the flag holds, else 0.5.
  Counts of 3: C0 2, C1 2, C2 1, C3 2, Kin 2, Force 1, All 1.
- ``layers``, knife_cutting: 3 trials measured + 1 error; 3 waypoints, levels none/easy/hard;
  passing none [10, 10, 10], [9, 10, 8], [8, 10, 9] (means 9, 10, 9; std 1, 0, 1); easy the
  same; hard [4, 2, 0], [6, 2, 1], [5, 2, 2] (means 5, 2, 1; std 1, 0, 1); ik_solutions 10 each.
- ``transit``, screw_driving: 2 trials; xi_g (transit) runs ok 0.1 s 2 rad, ok 0.3 s 3 rad,
  failed 10 s, ok 0.2 s 4 rad: 3/4 found, time median 0.25 s, length median 3 rad;
  xi_m (transfer) 2 runs ok 1 s 5 rad, ok 3 s 7 rad.
- ``solve``, screw_driving: rejection 4 trials, 3 solved (total 1, 2, 3 s) and 1 failed
  (total 4 s; failed_constraint C3): solved 3/4, total median 2.5 s; sampling counts
  2, 3, 2, 3 (mean 2.5), seconds 0.1 each; adaptive 2 trials, 1 solved (2 s), 1 timeout.
- ``ik``, wrench_turning, analytic: 2 trials of 5 targets, solved 5 and 4 (9/10); seconds
  per solved target 1..9 ms (median 5 ms).
- ``birrt``, knife_cutting, tooluse, transit: 3 trials, 2 found (0.1 s, 0.2 s; 2 rad, 4 rad),
  1 failed (10 s).
- ``follow``, hammer_pulling: 2 trials, 1 found (0.5 s, Fréchet 1 mm), 1 error.

``runs.jsonl``: one invocation.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from tooluse.bench.catalogue import result_models
from tooluse.bench.record import TrialRecord, trial_id, trial_seed

__all__ = ["CODE", "MACHINE", "fixture_records", "make_record", "write_fixture_store"]

CODE = {"tooluse_version": "0.1.0", "commit": "0123456789abcdef0123456789abcdef01234567",
        "dirty": False}
MACHINE = {"platform": "Linux-test", "processor": "x86_64", "cpus": 2, "python": "3.11.2"}
RUN_ID = "run-fixture-1"


def make_record(experiment: str, task: str, index: int, status: str = "ok",
                result: dict[str, Any] | None = None, params: dict[str, Any] | None = None,
                variant: str = "", reason: str = "", failed_constraint: str | None = None,
                wall_seconds: float = 0.1, master_seed: int = 0,
                code: dict[str, Any] | None = None, run_id: str = RUN_ID) -> TrialRecord:
    """One TrialRecord with the fixed code, machine and run of the fixture; ``result`` as the
    experiment's model reads it (None: no result)."""
    typed = result_models()[experiment].model_validate(result) if result is not None else None
    return TrialRecord(
        id=trial_id(master_seed, experiment, task, variant, index), experiment=experiment,
        task=task, task_file=f"specs/{task}.yaml", variant=variant, index=index,
        master_seed=master_seed, seed=trial_seed(master_seed, experiment, task, variant, index),
        params=params or {}, time_limit_s=60.0, spec_sha256="0" * 64, code=code or CODE,
        machine=MACHINE, run_id=run_id, started_utc=f"2024-05-01T12:{index % 60:02d}:00+00:00",
        status=status, reason=reason, failed_constraint=failed_constraint,
        wall_seconds=wall_seconds, result=typed)


GRASP_FLAGS = [  # C0, C1, C2, C3 of screw_driving r0..r7
    (True, True, True, True), (True, True, True, True), (True, True, True, False),
    (True, True, False, True), (True, False, True, True), (True, True, True, True),
    (False, True, True, True), (True, False, False, False)]
C3_SECONDS = [0.5, 1.0, 10.0, 2.0, 2.5, 3.0, 3.5, 10.0]
S_C0 = [4.0, 3.0, 2.0, 1.5, 1.2, 1.0, 0.6, 1.1]
S_C2 = [5.0, 2.0, 1.5, 0.4, 3.0, 1.0, 8.0, 0.9]
LEVELS = {"none": 0.0, "easy": 0.5, "hard": 1.0}


def _grasp(task: str, i: int, flags: tuple[bool, bool, bool, bool], secs: dict[str, float],
           scales: tuple[float, float] | None, n_grasps: int, status: str = "ok"
           ) -> TrialRecord:
    c0, c1, c2, c3 = flags
    s0, s2 = scales or (2.0 if c0 else 0.5, 2.0 if c2 else 0.5)

    def by(f: float) -> dict[str, float]:
        joint = min(s0, s2) * f
        return {"C0": s0 * f, "C2": s2 * f, "joint": joint, "All": joint if c1 and c3 else 0.0}

    result: dict[str, Any] = {
        "grasp": f"face{i % 4}", "tool_poses_tried": 3, "C0": c0, "C1": c1, "C2": c2, "C3": c3,
        "seconds": secs,
        "reasons": {c: "" if v else "fails" for c, v in zip(("C0", "C1", "C2", "C3"), flags,
                                                            strict=True)},
        "reference_level": "hard", "level_scales": LEVELS,
        "scales": {"statics": by(1.0), "thesis": by(0.5)},
        "C0_scale_by_model": {"one_pad": s0 * 0.5}}
    params = {"n_grasps": n_grasps, "n_tool_poses": 10, "reference_level": "hard"}
    return make_record("grasps", task, i, status=status, result=result, params=params,
                       failed_constraint=None if status == "ok" else "C0",
                       reason="" if status == "ok" else "no feasible (G, T)")


def fixture_records() -> list[TrialRecord]:
    """The records of the hand-made store (the module docstring gives their numbers)."""
    recs: list[TrialRecord] = []
    gparams = {"n_grasps": 11, "n_tool_poses": 10, "reference_level": "hard"}
    for i, flags in enumerate(GRASP_FLAGS):
        secs = {"C0": 0.001 * (i + 1), "C1C2": float(i + 1), "C3": C3_SECONDS[i]}
        recs.append(_grasp("screw_driving", i, flags, secs, (S_C0[i], S_C2[i]), 11))
    recs.append(make_record("grasps", "screw_driving", 8, status="error", params=gparams,
                            reason="RuntimeError: IK blew up"))
    recs.append(make_record("grasps", "screw_driving", 9, status="timeout", params=gparams,
                            reason="ran past 60 s"))
    hs = {"C0": 0.0003, "C1C2": 2.0, "C3": 4.0}
    recs.append(_grasp("hammer_pulling", 0, (True, True, True, True), hs, None, 3))
    recs.append(_grasp("hammer_pulling", 1, (True, True, False, True), hs, None, 3))
    recs.append(_grasp("hammer_pulling", 2, (False, False, False, False), hs, None, 3,
                       status="failed"))

    lparams = {"pairs": 4, "ik_solutions_per_layer": 10, "levels": ["none", "easy", "hard"]}
    none = [[10, 10, 10], [9, 10, 8], [8, 10, 9]]
    hard = [[4, 2, 0], [6, 2, 1], [5, 2, 2]]
    for i in range(3):
        recs.append(make_record("layers", "knife_cutting", i, params=lparams, result={
            "grasp": "face0", "tool_pose_index": i, "waypoints": 3, "ik_solutions": [10] * 3,
            "levels": ["none", "easy", "hard"],
            "passing": {"none": none[i], "easy": none[i], "hard": hard[i]}}))
    recs.append(make_record("layers", "knife_cutting", 3, status="error", params=lparams,
                            reason="ValueError: no IK"))

    def run(ok: bool, s: float, length: float | None) -> dict[str, Any]:
        return {"ok": ok, "seconds": s, "length_rad": length, "reason": "" if ok else "timeout"}

    kinds = {"xi_g": "transit", "xi_m": "transfer"}
    tparams = {"assignments": 2, "runs": 2}
    recs.append(make_record("transit", "screw_driving", 0, params=tparams, result={
        "paths": {"xi_g": [run(True, 0.1, 2.0), run(True, 0.3, 3.0)],
                  "xi_m": [run(True, 1.0, 5.0)]}, "kinds": kinds}))
    recs.append(make_record("transit", "screw_driving", 1, params=tparams, result={
        "paths": {"xi_g": [run(False, 10.0, None), run(True, 0.2, 4.0)],
                  "xi_m": [run(True, 3.0, 7.0)]}, "kinds": kinds}))

    def solve(engine: str, i: int, solved: bool, total: float, sampling: int,
              status: str = "ok") -> TrialRecord:
        result = {"engine": engine, "solved": solved, "total_seconds": total,
                  "seconds": {"sampling": 0.1, "action": total / 2, "paths": total / 2 - 0.1},
                  "counts": {"sampling": sampling, "action": 1, "paths": 3},
                  "recheck_seconds": 0.05, "recheck_problems": []}
        return make_record("solve", "screw_driving", i, status=status, result=result,
                           variant=engine, params={"engine": engine},
                           failed_constraint=None if solved else "C3",
                           reason="" if solved else "no path")

    recs += [solve("rejection", 0, True, 1.0, 2), solve("rejection", 1, True, 2.0, 3),
             solve("rejection", 2, True, 3.0, 2),
             solve("rejection", 3, False, 4.0, 3, status="failed"),
             solve("adaptive", 0, True, 2.0, 1)]
    recs.append(make_record("solve", "screw_driving", 1, status="timeout", variant="adaptive",
                            params={"engine": "adaptive"}, reason="ran past 60 s"))

    ms = [0.001 * k for k in range(1, 10)]
    for i, (solved, secs) in enumerate(((5, ms[:5]), (4, ms[5:]))):
        recs.append(make_record("ik", "wrench_turning", i, variant="analytic",
                                params={"targets": 5, "solver": "analytic"}, result={
                                    "solver": "analytic", "targets": 5, "solved": solved,
                                    "seconds": secs, "total_seconds": sum(secs),
                                    "distinct": [8] * solved, "max_position_error_m": 0.0,
                                    "max_orientation_error_rad": 0.0}))
    for i, (ok, s, length) in enumerate(((True, 0.1, 2.0), (True, 0.2, 4.0),
                                         (False, 10.0, None))):
        recs.append(make_record("birrt", "knife_cutting", i, variant="tooluse",
                                status="ok" if ok else "failed",
                                params={"planner": "tooluse", "problem_index": 0, "run": i},
                                result={"planner": "tooluse", "problem": "knife_cutting/transit",
                                        "ok": ok, "seconds": s, "length_rad": length,
                                        "nodes": 40 if ok else 900, "iterations": 3,
                                        "reason": "" if ok else "no path"}))
    recs.append(make_record("follow", "hammer_pulling", 0, result={
        "ok": True, "seconds": 0.5, "frechet_m": 0.001, "tolerance_m": 0.01,
        "kept_per_layer": [10, 9, 8], "reason": ""}))
    recs.append(make_record("follow", "hammer_pulling", 1, status="error",
                            reason="KeyError: 'xi_a'"))
    return recs


RUN = {"run_id": RUN_ID, "argv": ["tooluse", "bench", "all", "--seed", "0"], "master_seed": 0,
       "code": CODE, "machine": MACHINE, "started_utc": "2024-05-01T12:00:00+00:00"}


def _write(root: Path, records: list[TrialRecord], runs: list[dict[str, Any]]) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "trials.jsonl").write_text("".join(r.line() for r in records), encoding="utf-8")
    (root / "runs.jsonl").write_text("".join(json.dumps(r, sort_keys=True) + "\n"
                                             for r in runs), encoding="utf-8")
    return root


def write_fixture_store(root: Path) -> Path:
    """Write the hand-made store (``trials.jsonl``, ``runs.jsonl``) under ``root``."""
    return _write(Path(root), fixture_records(), [RUN])
