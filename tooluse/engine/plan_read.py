"""Reading plan.json back, checked as a spec is: the file, its JSON, its schema, and what a
schema cannot say, each failure one located line (a :class:`PlanFileError`, exit 2).

The checks, in order (:func:`read_plan`):

1. the file: a regular file (not a directory, FIFO, device or /proc entry) of at most
   :data:`MAX_PLAN_BYTES`, UTF-8;
2. its JSON, located at line:column; the format tag;
3. the schema (:class:`~tooluse.engine.plan_file.PlanFile`): every typed number finite;
4. the structure: each path's rows as wide as ``arm_joints``, as many tool poses as
   configurations, segments that tile the path, unit quaternions, rigid transforms, the
   execution naming values of the right kind, at most :data:`MAX_WAYPOINTS` configurations;
   a solved plan where one is needed;
5. against the task (:func:`check_against_task`): every input file's SHA-256 (a changed
   file is named), the robot's joints and their position limits, the wrench level, the
   skeleton's variables.

A location is ``file:line:column: field: what is wrong`` with the field as a path into the
JSON (``values.xi_a.joint_path[3][2]``); plan.json is one line, so the column is the byte
(character) offset of the value plus one.

Why one module over 400 lines: the checks are one sequence over one file's text, each said at
a location in that text; split, the text and its locator would be handed between modules.
"""

from __future__ import annotations

import json
import math
import re
import stat
from json.decoder import scanstring  # type: ignore[attr-defined]
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from tooluse.engine.plan_file import (
    PLAN_FORMAT,
    GraspValue,
    PathValue,
    PlanFile,
    ToolPoseValue,
    file_sha256,
    input_files,
)
from tooluse.errors import ToolUseError, safe_name

__all__ = ["MAX_PLAN_BYTES", "MAX_WAYPOINTS", "PlanFileError", "check_against_task",
           "json_offset", "read_plan"]

MAX_PLAN_BYTES = 16_000_000
"""The largest plan file read, bytes: the committed specs' plans are 40-100 kB, so this is
160 times the largest; it keeps a tampered file's parse well under 2 GB."""
MAX_WAYPOINTS = 20_000
"""The most configurations over all of a plan's paths: the committed specs' plans have about
130; 20,000 keep a simulation of the plan to minutes at the default speed."""
LIMIT_TOL_RAD = 1e-6
"""Slack on the URDF's joint position limits when a plan is read, rad (or m)."""
_TAGS = {"grasp", "tool_pose", "path", "other"}


class PlanFileError(ToolUseError):
    """A plan file that cannot be used: ``str()`` is one located line per problem."""


_WS = re.compile(r"[ \t\n\r]*")
_DECODER = json.JSONDecoder()


def _ws(text: str, pos: int) -> int:
    """The first position at or after ``pos`` that is not JSON whitespace."""
    return _WS.match(text, pos).end()  # type: ignore[union-attr]


def _past(text: str, pos: int) -> int:
    """The position after the value at ``pos`` and the comma that may follow it."""
    pos = _ws(text, _DECODER.raw_decode(text, pos)[1])
    return _ws(text, pos + 1) if text[pos] == "," else pos


def json_offset(text: str, loc: tuple[Any, ...]) -> int | None:
    """The character offset in ``text`` (one JSON document) of the value at ``loc`` (keys and
    list indices), or of the deepest part of it that exists; None when ``text`` does not
    parse that far. Values off the path are skipped by the C decoder, so this is fast on a
    large file."""
    try:
        pos = _ws(text, 0)
        for part in loc:
            if text[pos] == "{" and isinstance(part, str):
                pos = _ws(text, pos + 1)
                while text[pos] == '"':
                    key, pos = scanstring(text, pos + 1)
                    pos = _ws(text, _ws(text, pos) + 1)  # past the colon
                    if key == part:
                        break
                    pos = _past(text, pos)
                else:
                    return pos
            elif text[pos] == "[" and isinstance(part, int):
                pos = _ws(text, pos + 1)
                for _ in range(part):
                    if text[pos] == "]":
                        return pos
                    pos = _past(text, pos)
            else:
                return pos
        return pos
    except (IndexError, ValueError):
        return None


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(file)"


class _Where:
    """Locations in one plan file's text."""

    def __init__(self, path: Path, text: str) -> None:
        self.path, self.text = path, text

    def at(self, loc: tuple[Any, ...], message: str) -> str:
        off = json_offset(self.text, loc)
        where = safe_name(self.path)
        if off is not None:
            line = self.text.count("\n", 0, off) + 1
            col = off - (self.text.rfind("\n", 0, off) + 1) + 1
            where += f":{line}:{col}"
        return f"{where}: {_dotted(loc)}: {message}"


def _schema_loc(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """A pydantic error location without the union tags of ``values``."""
    if len(loc) >= 3 and loc[0] == "values" and loc[2] in _TAGS:
        return (*loc[:2], *loc[3:])
    return tuple(loc)


def _short(value: Any, limit: int = 40) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _read_text(path: Path) -> str:
    """The file's text, after the checks of a regular file, its size and its encoding."""
    name = safe_name(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise PlanFileError(f"{name}: cannot read the plan: file not found") from None
    except OSError as exc:
        raise PlanFileError(f"{name}: cannot read the plan ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode) or str(path.resolve()).startswith("/proc/"):
        raise PlanFileError(f"{name}: not a regular file (a directory, FIFO, device or /proc "
                            "entry): expected a plan.json written by tooluse plan")
    if st.st_size > MAX_PLAN_BYTES:
        raise PlanFileError(f"{name}: {st.st_size:,} bytes, more than a plan file may have "
                            f"({MAX_PLAN_BYTES:,})")
    try:
        with path.open("rb") as f:
            data = f.read(MAX_PLAN_BYTES + 1)
    except OSError as exc:
        raise PlanFileError(f"{name}: cannot read the plan ({exc.strerror})") from None
    if len(data) > MAX_PLAN_BYTES:  # grew while read
        raise PlanFileError(f"{name}: more than {MAX_PLAN_BYTES:,} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PlanFileError(f"{name}: byte {exc.start + 1} is not UTF-8: not a {PLAN_FORMAT} "
                            "file") from None


def read_plan(path: Path, *, solved: bool = True) -> PlanFile:
    """The plan file at ``path`` (tooluse.plan/2) checked in full (see the module's doc),
    with ``solved``: a solved plan. Raises :class:`PlanFileError`, one located line per
    problem (at most ten)."""
    path = Path(path)
    text = _read_text(path)
    where = _Where(path, text)
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanFileError(f"{safe_name(path)}:{exc.lineno}:{exc.colno}: not a {PLAN_FORMAT} "
                            f"file: invalid JSON ({exc.msg})") from None
    except RecursionError:
        raise PlanFileError(f"{safe_name(path)}: not a {PLAN_FORMAT} file: nested too deeply"
                            ) from None
    if not isinstance(raw, dict):
        raise PlanFileError(where.at((), f"not a {PLAN_FORMAT} file: expected a JSON object, "
                                     f"got {type(raw).__name__}"))
    if raw.get("format") != PLAN_FORMAT:
        raise PlanFileError(where.at(("format",) if "format" in raw else (),
                                     f"not a {PLAN_FORMAT} file (format: "
                                     f"{_short(raw.get('format'))})"))
    try:
        plan = PlanFile.model_validate(raw)
    except ValidationError as exc:
        lines = []
        for err in exc.errors()[:10]:
            loc = _schema_loc(err["loc"])
            got = f" (got {_short(err['input'])})" if err["type"] != "missing" else ""
            lines.append(where.at(loc, err["msg"] + got))
        more = exc.error_count() - len(lines)
        raise PlanFileError("\n".join(lines) + (f"\n... and {more} more" if more > 0 else "")
                            ) from None
    problems = structure_problems(plan, solved)
    if problems:
        raise PlanFileError("\n".join(where.at(loc, msg) for loc, msg in problems[:10]))
    return plan


def _rigid_problem(T: list[list[float]]) -> str | None:
    M = np.asarray(T, dtype=float)
    if not np.allclose(M[3], [0, 0, 0, 1], atol=1e-9):
        return "not a rigid transform: its last row is not [0, 0, 0, 1]"
    R = M[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        return "not a rigid transform: its rotation is not orthonormal with det +1"
    return None


def structure_problems(plan: PlanFile, solved: bool) -> list[tuple[tuple[Any, ...], str]]:
    """What the schema cannot say about ``plan``: (location, message) pairs, none when the
    plan is whole (module doc, check 4)."""
    out: list[tuple[tuple[Any, ...], str]] = []
    n = len(plan.arm_joints)
    total = 0
    for name, v in plan.values.items():
        if isinstance(v, GraspValue):
            if (msg := _rigid_problem(v.T_tool_ee)) is not None:
                out.append((("values", name, "T_tool_ee"), msg))
        elif isinstance(v, ToolPoseValue):
            if (msg := _rigid_problem(v.T_world_tool)) is not None:
                out.append((("values", name, "T_world_tool"), msg))
        elif isinstance(v, PathValue):
            k = len(v.joint_path)
            total += k
            if k == 0:
                out.append((("values", name, "joint_path"), "a path of no configurations"))
            for i, row in enumerate(v.joint_path):
                if len(row) != n:
                    out.append((("values", name, "joint_path", i), f"{len(row)} joint values, "
                                f"expected {n} (one per arm_joints entry)"))
                    break
            if len(v.tool_xyz_qxyzw) != k:
                out.append((("values", name, "tool_xyz_qxyzw"), f"{len(v.tool_xyz_qxyzw)} "
                            f"tool poses, expected {k} (one per configuration)"))
            for i, row in enumerate(v.tool_xyz_qxyzw):
                if abs(math.hypot(*row[3:]) - 1.0) > 1e-6:
                    out.append((("values", name, "tool_xyz_qxyzw", i, 3), "not a unit "
                                f"quaternion (norm {math.hypot(*row[3:]):.6g})"))
                    break
            nxt = 0  # segments share their ends: [0, a], [a, b], ..., [., k - 1]
            for i, s in enumerate(v.segments):
                if s.start != nxt or s.end < s.start or s.end >= k:
                    out.append((("values", name, "segments", i), f"covers [{s.start}, {s.end}]"
                                f"; the segments must tile [0, {k - 1}] in order, each "
                                f"starting where the one before ends (here {nxt})"))
                    break
                nxt = s.end
            else:
                if nxt != k - 1 and k:
                    out.append((("values", name, "segments"), f"end at {nxt}, not at the "
                                f"path's last configuration ({k - 1})"))
    out += _force_plan_problems(plan, n)
    if total > MAX_WAYPOINTS:
        out.append((("values",), f"{total:,} configurations over the paths, more than a "
                    f"plan may have ({MAX_WAYPOINTS:,})"))
    paths = {name for name, v in plan.values.items() if isinstance(v, PathValue)}
    for i, name in enumerate(plan.execution_order):
        if plan.values and name not in paths:
            out.append((("execution_order", i), f"{name!r} is not a path of the plan's "
                        f"values ({', '.join(sorted(paths)) or 'none'})"))
    for i, step in enumerate(plan.execution):
        if step.step == "path" and step.variable not in paths:
            out.append((("execution", i, "variable"), f"{step.variable!r} is not a path of "
                        f"the plan's values ({', '.join(sorted(paths)) or 'none'})"))
        elif step.step == "close_gripper":
            if not isinstance(plan.values.get(step.variable or ""), GraspValue):
                out.append((("execution", i, "variable"), f"{step.variable!r} is not the "
                            "plan's grasp"))
            if step.opening_m is None or not step.opening_m >= 0:
                out.append((("execution", i, "opening_m"), "close_gripper needs the pads' "
                            "distance on the handle (m, >= 0)"))
    if solved:
        if not plan.values or not plan.execution:
            out.append((("values",), "the plan is not solved (no values): plan the task "
                        "again, or look at its summary for why it failed"))
        elif not plan.recheck.ok:
            why = "; ".join(plan.recheck.problems[:2])
            out.append((("recheck", "ok"), "the plan's re-check failed: it is not solved"
                        + (f" ({why})" if why else "")))
        else:
            kinds = {type(v) for v in plan.values.values()}
            for kind, what in ((GraspValue, "grasp"), (ToolPoseValue, "tool pose")):
                if kind not in kinds:
                    out.append((("values",), f"a solved plan has a {what}; this one has none"))
            if not any(isinstance(v, PathValue) and v.kind == "action"
                       for v in plan.values.values()):
                out.append((("values",), "a solved plan has an action path; this one has "
                            "none"))
    return out


def _force_plan_problems(plan: PlanFile, n: int) -> list[tuple[tuple[Any, ...], str]]:
    """The force plan's shapes: one waypoint per configuration of the action, two pads,
    ``n`` joint torques and limits, a bilateral component per named axis."""
    fp = plan.force_plan
    if fp is None:
        return []
    out: list[tuple[tuple[Any, ...], str]] = []
    action = next((v for v in plan.values.values()
                   if isinstance(v, PathValue) and v.kind == "action"), None)
    if action is not None and len(fp.waypoints) != len(action.joint_path):
        out.append((("force_plan", "waypoints"), f"{len(fp.waypoints)} waypoints, expected "
                    f"{len(action.joint_path)} (one per configuration of the action)"))
    if len(fp.torque_limits) != n:
        out.append((("force_plan", "torque_limits"), f"{len(fp.torque_limits)} limits, "
                    f"expected {n} (one per arm joint)"))
    for i, w in enumerate(fp.waypoints):
        at = ("force_plan", "waypoints", i)
        if w.pads is not None and len(w.pads) != 2:
            out.append(((*at, "pads"), f"{len(w.pads)} pads, expected 2"))
        if w.joint_torques is not None and len(w.joint_torques) != n:
            out.append(((*at, "joint_torques"), f"{len(w.joint_torques)} torques, expected {n}"))
        if w.reactions is not None and len(w.reactions.bilateral) != len(fp.bilateral_axes):
            out.append(((*at, "reactions", "bilateral"), f"{len(w.reactions.bilateral)} "
                        f"components, expected {len(fp.bilateral_axes)} (bilateral_axes)"))
        if len(out) >= 10:
            break
    return out


def _input_path(text: str, base: Path) -> Path:
    from tooluse.spec.urdf import resolve_urdf_path

    return resolve_urdf_path(text, base) if not Path(text).is_absolute() else Path(text)


def check_against_task(plan: PlanFile, path: Path) -> Any:
    """The task of ``plan`` loaded (:func:`~tooluse.engine.plan_file.plan_task`), after the
    checks against it (module doc, check 5); a :class:`PlanFileError` naming the first
    changed input file, or every other disagreement, one located line each."""
    from tooluse.engine.plan_file import plan_task

    text = Path(path).read_text(encoding="utf-8")
    where = _Where(Path(path), text)
    base = Path(plan.task_file).parent
    for i, inp in enumerate(plan.inputs):
        f = _input_path(inp.path, base)
        try:
            digest = file_sha256(f) if f.is_file() else None
        except OSError:
            digest = None
        if digest is None:
            raise PlanFileError(where.at(("inputs", i, "path"), f"the {inp.role} file {f} "
                                         "the plan was made from is not there (or not a "
                                         "file): plan the task again"))
        if digest != inp.sha256:
            raise PlanFileError(where.at(("inputs", i, "sha256"), f"the {inp.role} file "
                                         f"{inp.path} has changed since the plan was made "
                                         f"(SHA-256 {inp.sha256[:12]}… then, {digest[:12]}… "
                                         "now): plan the task again"))
    try:
        loaded = plan_task(plan)
    except ToolUseError as exc:
        raise PlanFileError(where.at(("task_file",), f"the plan's task does not load: {exc}")
                            ) from None
    listed = [(r, str(p)) for r, p in input_files(loaded)]
    mine = [(inp.role, str(_input_path(inp.path, base))) for inp in plan.inputs]
    if listed != mine:
        raise PlanFileError(where.at(("inputs",), "the files the task loads now are not the "
                                     "plan's inputs: plan the task again"))
    out: list[str] = []
    robot = list(loaded.robot.arm_joints)
    if list(plan.arm_joints) != robot:
        out.append(where.at(("arm_joints",), f"{plan.arm_joints} are not the robot's arm "
                            f"joints {robot}"))
    levels = loaded.task.wrench.levels
    if plan.wrench_level not in levels:
        out.append(where.at(("wrench_level",), f"{plan.wrench_level!r} is not a wrench level "
                            f"of the task (it has {', '.join(sorted(levels))})"))
    kinds = {v.name: v.kind for v in loaded.task.skeleton.variables}
    for name, v in plan.values.items():
        if name not in kinds:
            out.append(where.at(("values", name), f"{name!r} is not a variable of the task's "
                                f"skeleton ({', '.join(kinds)})"))
        elif kinds[name] != v.kind:
            out.append(where.at(("values", name, "kind"), f"{v.kind!r}, but the skeleton's "
                                f"{name} is a {kinds[name]}"))
    if not out:
        joints = [loaded.urdf.joints[j] for j in robot]
        lo = np.array([j.lower if j.lower is not None else -np.inf for j in joints])
        hi = np.array([j.upper if j.upper is not None else np.inf for j in joints])
        for name, v in plan.values.items():
            if not isinstance(v, PathValue):
                continue
            q = np.asarray(v.joint_path, dtype=float)
            bad = np.argwhere((q < lo - LIMIT_TOL_RAD) | (q > hi + LIMIT_TOL_RAD))
            if len(bad):
                i, j = (int(x) for x in bad[0])
                out.append(where.at(("values", name, "joint_path", i, j), f"{q[i, j]:.6g} "
                                    f"is outside joint {robot[j]}'s limits [{lo[j]:.4g}, "
                                    f"{hi[j]:.4g}]"))
    if out:
        raise PlanFileError("\n".join(out[:10]))
    return loaded
