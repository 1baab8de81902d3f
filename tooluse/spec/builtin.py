"""The built-in specs (``specs/``, with the meshes of ``tools_stl/`` beside them), found from
anywhere: in a checkout, the repository's directories; in an installed wheel, the copies it
ships under ``tooluse/_builtin/`` (pyproject.toml's ``force-include``), laid out the same so
that the specs' relative mesh paths hold. A task may then be named instead of given as a
path: ``tooluse plan hammer_pulling``."""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable
from pathlib import Path

from tooluse.errors import ToolUseError

__all__ = ["BUILTIN_TASK_NAMES", "builtin_specs", "builtin_tasks", "did_you_mean", "shadow_note",
           "task_file"]

BUILTIN_TASK_NAMES = ("hammer_pulling", "screw_driving", "wrench_turning", "knife_cutting")
"""The built-in tasks, in the thesis's order."""

_PACKAGE = Path(__file__).resolve().parents[1]


def builtin_specs() -> Path:
    """The directory of the built-in specs: the checkout's ``specs/`` when tooluse runs from
    one (an editable install), else the wheel's ``tooluse/_builtin/specs``."""
    checkout = _PACKAGE.parent / "specs"
    if (checkout / f"{BUILTIN_TASK_NAMES[0]}.yaml").is_file() and (
            _PACKAGE.parent / "tools_stl").is_dir():
        return checkout
    return _PACKAGE / "_builtin" / "specs"


def builtin_tasks() -> list[Path]:
    """The built-in task files, absolute, in the thesis's order."""
    return [builtin_specs() / f"{name}.yaml" for name in BUILTIN_TASK_NAMES]


def did_you_mean(name: str, names: Iterable[str]) -> str:
    """`` (did you mean X?)`` for the closest of ``names`` to ``name`` (difflib), else ""."""
    close = difflib.get_close_matches(name, list(names), n=1)
    return f" (did you mean {close[0]}?)" if close else ""


def shadow_note(given: Path | str, found: Path, kind: str = "task") -> str | None:
    """A note when the bare name ``given`` was found as ``found``, a file of the working
    directory or beside a task, while a built-in ``kind`` (task, robot, tool or scene) has
    that name: which one is used, said, so a local file never stands in unnoticed."""
    text = str(given)
    if "/" in text or os.sep in text or text.endswith((".yaml", ".yml")):
        return None  # a path: the user chose the file
    sub = {"task": "", "robot": "robots", "tool": "tools", "scene": "scenes"}[kind]
    builtin = builtin_specs() / sub / f"{text}.yaml"
    try:
        if not builtin.is_file() or Path(found).resolve() == builtin.resolve():
            return None
    except OSError:
        return None
    return (f"{kind} {text!r} is {found}, not the built-in {kind} of that name ({builtin}); "
            "give a path to choose")


def task_file(given: Path | str) -> Path:
    """The task file ``given`` names: the path itself when it exists (or has a directory
    part, for the loader to say what is wrong with it), else the built-in task of that name
    (``hammer_pulling`` or ``hammer_pulling.yaml``). A bare name that is neither is a
    ToolUseError listing the built-in tasks, with the closest one."""
    p = Path(given)
    try:
        there = p.exists()
    except OSError:  # a name too long: the loader says so
        there = True
    if there or len(p.parts) > 1 or "/" in str(given) or os.sep in str(given):
        return p
    name = p.name.removesuffix(".yaml").removesuffix(".yml")
    if name in BUILTIN_TASK_NAMES:
        return builtin_specs() / f"{name}.yaml"
    raise ToolUseError(f"no task file {str(given)!r} here and no built-in task {name!r}"
                       f"{did_you_mean(name, BUILTIN_TASK_NAMES)}; the built-in tasks: "
                       f"{', '.join(BUILTIN_TASK_NAMES)}; or give a task file's path")
