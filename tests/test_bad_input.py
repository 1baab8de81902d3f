"""Bad input never crashes: every case of the corpus (tests/bad_inputs.py) exits with its code
and says what is wrong in words a user can act on; none ends in a traceback or an internal
error. Cases marked ``console`` run the console script in a subprocess: those that hand a mesh
to a C++ library (an abort there fails its case instead of the test session) and typer's usage
errors (formatted by the console script, one line each)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from tests.bad_inputs import CASES, Bad
from tooluse.cli import app

ROOT = Path(__file__).resolve().parents[1]
_OPEN_BOX = "solid open\n" + "".join(  # a unit box without its top: not watertight
    f"facet normal 0 0 0\nouter loop\nvertex {a}\nvertex {b}\nvertex {c}\nendloop\nendfacet\n"
    for a, b, c in [("0 0 0", "1 1 0", "1 0 0"), ("0 0 0", "0 1 0", "1 1 0"),
                    ("0 0 0", "1 0 0", "1 0 1"), ("0 0 0", "1 0 1", "0 0 1"),
                    ("0 1 0", "0 1 1", "1 1 1"), ("0 1 0", "1 1 1", "1 1 0"),
                    ("0 0 0", "0 0 1", "0 1 1"), ("0 0 0", "0 1 1", "0 1 0"),
                    ("1 0 0", "1 1 0", "1 1 1"), ("1 0 0", "1 1 1", "1 0 1")]) + "endsolid\n"


def _alias_bomb() -> str:
    lines = ["kind: tool", "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    prev = "a"
    for i in range(9):
        name = chr(ord("b") + i)
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
        prev = name
    return "\n".join(lines) + "\n"


def _write(path: Path, content: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists() or path.is_symlink():
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
    if content == "@delete":
        return
    if content == "@fifo":
        os.mkfifo(path)
    elif content == "@symlink-loop":
        path.symlink_to(path.name)
    elif content.startswith("@symlink:"):
        path.symlink_to(content[9:])
    elif content == "@lol":
        path.write_text(_alias_bomb())
    elif content == "@dir":
        path.mkdir()
    elif content == "@big-line":
        path.write_text('{"pad": "' + "x" * 16_000_100 + '"}\n')
    elif content == "@big":
        path.write_text("kind: tool\n" + "# padding\n" * 200_000)
    elif content == "@open-box":
        path.write_text(_OPEN_BOX)
    elif content.startswith("@panda-effort="):
        import pybullet_data

        shutil.copytree(Path(pybullet_data.getDataPath()) / "franka_panda", path)
        urdf = path / "panda.urdf"
        urdf.write_text(urdf.read_text().replace('effort="87"', f'effort="{content[14:]}"', 1))
    else:
        path.write_text(content)


def _prepare(case: Bad, specs: Path) -> None:
    for file, old, new in case.edits:
        p = specs / file
        text = p.read_text()
        assert old in text, f"corpus out of date: {old!r} not in {file}"
        p.write_text(text.replace(old, new, 1))
    for file, content in case.files:
        _write(specs / file, content)


def _write_plan(case: Bad, planned: tuple[str, dict[str, Any]], specs: Path, tmp: Path) -> None:
    """``{tmp}/plan.json``: the case's edit of the plan, its paths moved to this case's copy
    of the specs (laid out as the planned one, so every input's hash holds)."""
    assert case.plan is not None
    root, record = planned
    moved = json.loads(json.dumps(record).replace(root, str(specs.parent)))
    made = case.plan(moved)
    if isinstance(made, dict):
        made = re.sub(r'"@raw:([^"]*)"', r"\1", json.dumps(made))
    target = tmp / "plan.json"
    if isinstance(made, bytes):
        target.write_bytes(made)
    else:
        target.write_text(made)


def _run(case: Bad, argv: list[str]) -> tuple[int, str, str]:
    if case.console:
        tooluse = Path(sys.executable).parent / "tooluse"
        proc = subprocess.run([str(tooluse), *argv], capture_output=True, text=True,
                              timeout=120, cwd=ROOT)
        return proc.returncode, proc.stdout, proc.stderr
    res = CliRunner().invoke(app, argv)
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception  # a traceback: the very thing the corpus forbids
    return res.exit_code, res.stdout, res.stderr


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_exits_with_its_code_and_says_what_is_wrong(
        case: Bad, spec_copy: Path, tmp_path: Path, request: pytest.FixtureRequest) -> None:
    if case.plan is not None:
        _write_plan(case, request.getfixturevalue("planned"), spec_copy, tmp_path)
    _prepare(case, spec_copy)
    argv = [a.replace("{specs}", str(spec_copy)).replace("{tmp}", str(tmp_path))
            for a in case.argv]
    code, stdout, stderr = _run(case, argv)
    text = stdout + stderr
    assert "Traceback" not in text and "internal error" not in text, text[-3000:]
    raw = [c for c in text if (ord(c) < 0x20 and c not in "\n") or 0x202A <= ord(c) <= 0x202E]
    assert not raw, f"control characters reach the terminal: {raw!r} in {text[-1000:]!r}"
    assert code == case.code, text[-3000:]
    for w in case.words:
        assert w in text, f"{w!r} not in: {text[-2000:]}"
    if "--json" in argv:  # one JSON object on stdout, even for an error
        json.loads(stdout)
    if case.id.startswith("usage-"):  # typer's usage errors too: one line, not a panel
        assert stderr.startswith("error: ") and stderr.strip().count("\n") == 0, stderr


def test_the_corpus_is_large_and_its_ids_are_distinct() -> None:
    assert len(CASES) >= 60
    assert len({c.id for c in CASES}) == len(CASES)


def test_the_time_budget_is_a_deadline_inside_the_checks(spec_copy: Path, tmp_path: Path
                                                         ) -> None:
    """A tool path of 1000 steps with 1000 IK solutions per layer: one C1 check alone takes
    longer than the budget; the solve still ends at its budget (the deadline reaches every
    collision, clearance and IK query), a failed plan that says so."""
    task = spec_copy / "screw_driving.yaml"
    text = task.read_text()
    task.write_text(text.replace("  steps: 10\n", "  steps: 1000\n").replace(
        "ik_solutions_per_layer: 10", "ik_solutions_per_layer: 1000"))
    res = CliRunner().invoke(app, ["plan", str(task), "--time-budget", "2", "--out",
                                   str(tmp_path / "plan.json"), "--json"])
    assert res.exit_code == 1, res.output
    s = json.loads(res.stdout)
    assert s["status"] == "failed" and "time budget reached" in s["reason"]
    assert s["counts"].get("deadline_stops") == 1
    assert 2.0 <= s["wall_seconds"] < 4.0  # unbounded, the one C1 check takes ~7 s here
