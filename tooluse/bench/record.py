"""One trial of an experiment, as the results store holds it (schema ``tooluse.trial/2``).

A trial is the unit of work of ``tooluse bench ...``: one grasp of Table 6.1, one (G, T) pair
of Table 6.3, one plan of Fig. 6.7, ... It has an ``id`` (unique in a store), its own ``seed``
(from the master seed, the experiment, the task, the variant and the index, through numpy's
``SeedSequence``: :func:`trial_seed`) and ``params`` (the sizes it ran at), so
``tooluse bench replay ID`` runs it alone and gets the same record, times aside.

``status``: ``ok`` (the trial ran; its ``result`` may record constraints that failed, which is
data), ``failed`` (what the trial measures did not succeed: no plan, no feasible (G, T);
``reason`` and ``failed_constraint`` say why; ``result`` when the trial measured something),
``error`` (the trial raised; ``reason`` is the exception), ``timeout`` (it ran past the
per-trial limit). A trial is never missing: a trial that fails, raises or times out is a record
too. ``result`` is an instance of the experiment's own pydantic model (its ``Result``, in
``tooluse/bench/<experiment>.py``, which documents every field), or null when the trial has
none (``error``, ``timeout``, a ``failed`` trial that measured nothing). Reading a record
validates ``result`` against that model (:data:`RESULT_MODELS` in the validation context, which
the store passes), so a line that does not fit is an error naming its field.

``tooluse.trial/1`` records (before the results were typed) read as ``/2``: ``{}`` as a result
is null, the robot the task's own.
"""

from __future__ import annotations

import zlib
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

__all__ = [
    "PARAMS_MODELS",
    "RESULT_MODELS",
    "SCHEMA",
    "STATUSES",
    "AnyParams",
    "Params",
    "Result",
    "TrialRecord",
    "TrialSpec",
    "task_label",
    "trial_id",
    "trial_seed",
]

SCHEMA = "tooluse.trial/2"
STATUSES = ("ok", "failed", "error", "timeout")
Status = Literal["ok", "failed", "error", "timeout"]
RESULT_MODELS = "result_models"
"""The key of the validation context that maps an experiment name to its ``Result`` model."""
PARAMS_MODELS = "params_models"
"""The key of the validation context that maps an experiment name to its ``Params`` model."""


class Result(BaseModel):
    """The base of every experiment's result model: no unknown field, no NaN or infinity
    (an unmeasured number is null), frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Params(BaseModel):
    """The base of every experiment's trial parameters (``params``): no unknown field, no NaN
    or infinity, frozen. A record keeps its params as a dict; the model checks them."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class AnyParams(Params):
    """The params of an experiment that declares no model (an extension's): any keys,
    finite numbers."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)


def task_label(task: str, robot: str) -> str:
    """The task as trial ids and tables name it: ``task``, or ``task@robot`` on another robot
    than its own (``robot`` a name, or a robot file whose stem is used)."""
    return f"{task}@{Path(robot).stem if robot.endswith(('.yaml', '.yml')) else robot}" \
        if robot else task


def trial_id(master_seed: int, experiment: str, task: str, variant: str, index: int) -> str:
    """``s{master}/{experiment}/{task}/{variant or -}/{index:04d}``: unique in a store
    (``task`` is the :func:`task_label`)."""
    return f"s{master_seed}/{experiment}/{task}/{variant or '-'}/{index:04d}"


def _word(text: str) -> int:
    return zlib.crc32(text.encode("utf-8"))


def trial_seed(master_seed: int, experiment: str, task: str, variant: str, index: int) -> int:
    """The trial's seed (a 63-bit int): ``SeedSequence`` of the master seed, CRC-32s of the
    experiment, task label and variant, and the index; the same for any number of workers."""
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
    task: str = Field(description="task label ('' for a trial of no task): the task's name, "
                      "'name@robot' on another robot")
    task_file: str = Field(description="the task's YAML file ('' for none)")
    robot: str = Field("", description="the robot the task runs on: '' for the task's own, "
                       "else a robot name or robot spec file")
    variant: str = Field("", description="engine, planner or solver name; '' for none")
    index: int = Field(ge=0)
    master_seed: int = Field(ge=0)
    seed: int = Field(ge=0)
    params: dict[str, Any] = Field(default_factory=dict)
    time_limit_s: float = Field(gt=0, allow_inf_nan=False)


class TrialRecord(BaseModel):
    """One line of ``trials.jsonl``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    schema_: Literal["tooluse.trial/2"] = Field(SCHEMA, alias="schema")
    id: str
    experiment: str
    task: str
    task_file: str
    robot: str = ""
    variant: str
    index: int = Field(ge=0)
    master_seed: int = Field(ge=0)
    seed: int = Field(ge=0)
    params: dict[str, Any]
    time_limit_s: float = Field(gt=0)
    spec_sha256: str | None = Field(description="sha256 over the task's files (YAML, URDF, "
                                    "meshes); null for a trial of no task")
    code: dict[str, Any] = Field(description="tooluse version, git commit, dirty")
    machine: dict[str, Any] = Field(description="CPU, cores, OS, Python, package versions")
    run_id: str
    started_utc: str
    status: Status
    reason: str = ""
    failed_constraint: str | None = None
    wall_seconds: float = Field(ge=0)
    result: Any = Field(None, description="the experiment's Result (null: none)")

    @model_validator(mode="before")
    @classmethod
    def _upgrade(cls, data: Any) -> Any:
        """A ``tooluse.trial/1`` record as ``/2``."""
        if isinstance(data, dict) and data.get("schema") == "tooluse.trial/1":
            data = {**data, "schema": SCHEMA}
            if data.get("result") == {}:
                data["result"] = None
        return data

    @field_validator("experiment", mode="after")
    @classmethod
    def _known(cls, value: str, info: ValidationInfo) -> str:
        models = (info.context or {}).get(RESULT_MODELS)
        if models is not None and value not in models:
            raise ValueError(f"unknown experiment {value!r}; known: {', '.join(models)}")
        return value

    @field_validator("params", mode="after")
    @classmethod
    def _params(cls, value: dict[str, Any], info: ValidationInfo) -> dict[str, Any]:
        """The params checked by their experiment's model (when the context gives it)."""
        models = (info.context or {}).get(PARAMS_MODELS)
        model = models.get(info.data.get("experiment")) if models is not None else None
        if model is not None:
            model.model_validate(value, strict=bool((info.context or {}).get("strict")))
        return value

    @field_validator("result", mode="after")
    @classmethod
    def _typed(cls, value: Any, info: ValidationInfo) -> Any:
        """The result as its experiment's model; read strictly (no ``"yes"`` for a bool) when
        the context says ``strict``, as the store's reader does."""
        if value is None or isinstance(value, Result):
            return value
        context = info.context or {}
        models = context.get(RESULT_MODELS)
        if models is None:
            raise ValueError("a result needs its experiment's model to be read (read records "
                             "through tooluse.bench.store.Store)")
        model = models.get(info.data.get("experiment"))
        if model is None:  # the experiment is unknown: said at its field
            return value
        return model.model_validate(value, strict=bool(context.get("strict")))

    @model_validator(mode="after")
    def _result_when_ok(self) -> TrialRecord:
        if self.status == "ok" and self.result is None:
            raise ValueError("a trial with status 'ok' has a result")
        return self

    def spec(self) -> TrialSpec:
        """The trial this record is of."""
        return TrialSpec(**{k: getattr(self, k) for k in TrialSpec.model_fields})

    def comparable(self) -> dict[str, Any]:
        """The record without what depends on the machine, its load or the invocation (wall
        times, any result key naming seconds, start time, run id, code and machine): what must
        be equal when the trial runs again, alone or on any number of workers."""
        d = self.model_dump(by_alias=True, mode="json")
        for k in ("wall_seconds", "started_utc", "run_id", "code", "machine"):
            d.pop(k)
        d["result"] = _without_times(d["result"])
        return d

    def line(self) -> str:
        """The record as one JSON line (no newline inside, one at the end)."""
        return self.model_dump_json(by_alias=True) + "\n"
