"""Reading the plan skeleton: which stage a variable is in and what contacts it allows."""

from __future__ import annotations

from tooluse.spec.resolve import LoadedTask

__all__ = ["stage_contacts"]


def stage_contacts(loaded: LoadedTask, variable: str) -> list[tuple[str, str]]:
    """The contacts allowed in the stage that holds ``variable``."""
    for stage in loaded.task.skeleton.stages:
        if variable in stage.variables:
            return [tuple(p) for p in stage.allowed_contacts]  # type: ignore[misc]
    raise KeyError(f"variable {variable!r} is in no stage")
