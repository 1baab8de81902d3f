"""One trial of an experiment, as the results store holds it (schema ``tooluse.trial/1``).

A trial is the unit of work of ``tooluse bench all``: one grasp of Table 6.1, one (G, T) pair
of Table 6.3, one plan of Fig. 6.7, ... It has an ``id`` (unique in a store), its own ``seed``
(from the master seed, the experiment, the task, the variant and the index, through numpy's
``SeedSequence``: :func:`trial_seed`) and ``params`` (the sizes it ran at), so
``tooluse bench replay ID`` runs it alone and gets the same record, times aside.

``status``: ``ok`` (the trial ran; its ``result`` may record constraints that failed, which is
data), ``failed`` (what the trial measures did not succeed: no plan, no feasible (G, T);
``reason`` and ``failed_constraint`` say why), ``error`` (the trial raised; ``reason`` is the
exception), ``timeout`` (it ran past the per-trial limit). A trial is never missing: a trial
that fails, raises or times out is a record too.

``result`` by experiment (times in s, lengths in rad of joint space, distances in m):

- ``grasps`` (Tables 6.1, 6.6 and the binding sweep, on the same grasps): ``grasp`` (family
  name), ``tool_poses_tried``; ``C0``, ``C1``, ``C2``, ``C3`` (bool; C1 and C2 hold when they
  hold for any of up to ``n_tool_poses`` tool poses T, thesis §6.1); ``seconds``
  ``{C0, C1C2, C3}`` (C1 and C2 together, as Table 6.6 reports them); ``reasons`` per
  constraint ("" when it holds); ``binding`` ``{reference_level, scales, C0, C2, All}``: the
  task wrench scaled by each of ``scales`` times the reference level's, and per scale whether
  C0, C2 and all four hold.
- ``layers`` (Table 6.3): ``grasp``, ``tool_pose_index``, ``waypoints``, ``ik_solutions`` (per
  waypoint, up to ``ik_solutions_per_layer``), ``levels`` (wrench level names), ``passing``
  ``{level: [per waypoint]}`` (how many of the solutions pass the torque check at that level).
- ``transit`` (§6.3): ``paths`` ``{variable: [{ok, seconds, length_rad, reason}, ...]}``, one
  entry per planner run, and ``kinds`` ``{variable: transit | transfer}``.
- ``solve`` (Fig. 6.7): ``engine``, ``solved``, ``total_seconds``, ``seconds`` and ``counts``
  ``{sampling, action, paths}``, ``recheck_seconds``, ``recheck_problems``.
- ``ik``: ``solver``, ``targets``, ``solved``, ``seconds`` (per solved target),
  ``distinct`` (distinct solutions per solved target).
- ``birrt``: ``planner``, ``problem``, ``ok``, ``seconds``, ``length_rad``, ``nodes`` (tree
  vertices; null for pybullet-planning), ``iterations``,
  ``reason``.
- ``follow``: ``ok``, ``seconds``, ``frechet_m`` (action frame; null when failed),
  ``tolerance_m``, ``kept_per_layer``, ``reason``.
"""

from __future__ import annotations

import zlib
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

__all__ = ["SCHEMA", "STATUSES", "TrialRecord", "TrialSpec", "trial_id", "trial_seed"]

SCHEMA = "tooluse.trial/1"
STATUSES = ("ok", "failed", "error", "timeout")
Status = Literal["ok", "failed", "error", "timeout"]


def trial_id(master_seed: int, experiment: str, task: str, variant: str, index: int) -> str:
    """``s{master}/{experiment}/{task}/{variant or -}/{index:04d}``: unique in a store."""
    return f"s{master_seed}/{experiment}/{task}/{variant or '-'}/{index:04d}"


def _word(text: str) -> int:
    return zlib.crc32(text.encode("utf-8"))


def trial_seed(master_seed: int, experiment: str, task: str, variant: str, index: int) -> int:
    """The trial's seed (a 63-bit int): ``SeedSequence`` of the master seed, CRC-32s of the
    experiment, task and variant names, and the index; the same for any number of workers."""
    ss = np.random.SeedSequence([master_seed, _word(experiment), _word(task), _word(variant),
                                 index])
    return int(ss.generate_state(2, dtype=np.uint32).astype(np.uint64) @ np.array(
        [1 << 31, 1], dtype=np.uint64)) & ((1 << 63) - 1)


def _without_times(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_times(v) for k, v in value.items() if "seconds" not in k}
    if isinstance(value, list):
        return [_without_times(v) for v in value]
    return value


class TrialSpec(BaseModel):
    """What a trial is: enough to run it alone (``bench replay``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str
    experiment: str
    task: str = Field(description="task name ('' for a trial of no task)")
    task_file: str = Field(description="the task's YAML file ('' for none)")
    variant: str = Field("", description="engine, planner or solver name; '' for none")
    index: int = Field(ge=0)
    master_seed: int = Field(ge=0)
    seed: int = Field(ge=0)
    params: dict[str, Any] = Field(default_factory=dict)
    time_limit_s: float = Field(gt=0)


class TrialRecord(BaseModel):
    """One line of ``trials.jsonl``."""

    model_config = ConfigDict(extra="forbid")

    schema_: Literal["tooluse.trial/1"] = Field(SCHEMA, alias="schema")
    id: str
    experiment: str
    task: str
    task_file: str
    variant: str
    index: int
    master_seed: int
    seed: int
    params: dict[str, Any]
    time_limit_s: float
    spec_sha256: str | None = Field(description="sha256 over the task's files (YAML, URDF, "
                                    "meshes); null for a trial of no task")
    code: dict[str, Any] = Field(description="tooluse version, git commit, dirty")
    machine: dict[str, Any] = Field(description="CPU, cores, OS, Python, package versions")
    run_id: str
    started_utc: str
    status: Status
    reason: str = ""
    failed_constraint: str | None = None
    wall_seconds: float
    result: dict[str, Any] = Field(default_factory=dict)

    def spec(self) -> TrialSpec:
        """The trial this record is of."""
        return TrialSpec(id=self.id, experiment=self.experiment, task=self.task,
                         task_file=self.task_file, variant=self.variant, index=self.index,
                         master_seed=self.master_seed, seed=self.seed, params=self.params,
                         time_limit_s=self.time_limit_s)

    def comparable(self) -> dict[str, Any]:
        """The record without what depends on the machine, its load or the invocation (wall
        times, any result key naming seconds, start time, run id, code and machine): what must
        be equal when the trial runs again, alone or on any number of workers."""
        d = self.model_dump(by_alias=True)
        for k in ("wall_seconds", "started_utc", "run_id", "code", "machine"):
            d.pop(k)
        d["result"] = _without_times(d["result"])
        return d

    def line(self) -> str:
        """The record as one JSON line (no newline inside, one at the end)."""
        return self.model_dump_json(by_alias=True) + "\n"
