"""``tooluse validate``, ``tooluse schema`` and ``tooluse tools build``."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from tooluse.cli.common import (
    JsonOption,
    app,
    check_output,
    check_output_dir,
    err,
    named_task,
    out,
    tools_app,
    user_errors,
    write_text,
)
from tooluse.errors import ToolUseError


@app.command()
@user_errors
def validate(
    paths: Annotated[list[Path], typer.Argument(help="spec files or directories (recursive), "
                                                "or names of built-in tasks")],
    deep: Annotated[bool, typer.Option("--deep", help="also load each task's world in "
                                       "PyBullet and run the checks tooluse plan runs before "
                                       "it plans: the robot at its start configuration "
                                       "touching nothing, the tool's rest pose in no other "
                                       "fixture (about 0.5 s per task)")] = False,
    as_json: JsonOption = False,
) -> None:
    """Check spec files: one line per problem (file:line:column: field: message).

    Exit code 0 when every file is valid, 2 otherwise.

    Example: tooluse validate specs/ ; tooluse validate hammer_pulling --deep --json
    """
    from tooluse.spec.validate import validate_paths

    report = validate_paths([named_task(p) for p in paths])
    if deep and report.files:
        from tooluse.world.start import deep_problems

        report.problems = sorted(set(report.problems) | set(deep_problems(report.files)))
    if not report.files:
        raise ToolUseError(f"no .yaml files found in {', '.join(map(str, paths))}")
    if as_json:
        print(json.dumps({
            "ok": report.ok,
            "files": [str(f) for f in report.files],
            "problems": [
                {"file": str(p.file), "line": p.line, "column": p.column, "field": p.field,
                 "message": p.message} for p in report.problems
            ],
        }))
    else:
        for p in report.problems:
            err.print(str(p), markup=False, highlight=False, soft_wrap=True)
        bad = len({p.file for p in report.problems})
        if report.ok:
            n = len(report.files)
            out.print(f"[green]✓[/] {n} spec file{'s' if n > 1 else ''} valid")
        else:
            n = len(report.problems)
            err.print(f"[red]✗[/] {n} problem{'s' if n > 1 else ''} in {bad} of "
                      f"{len(report.files)} file{'s' if len(report.files) > 1 else ''}")
    if not report.ok:
        raise typer.Exit(2)


@app.command()
@user_errors
def schema(
    markdown: Annotated[bool, typer.Option("--markdown", help="the Markdown reference instead "
                                           "of the JSON Schema")] = False,
    plan: Annotated[bool, typer.Option("--plan", help="of plan.json instead of the spec "
                                       "files")] = False,
    trial: Annotated[bool, typer.Option("--trial", help="of a results store's lines "
                                        "(trials.jsonl) instead of the spec files")] = False,
    output: Annotated[Path | None, typer.Option("--out", help="write to this file")] = None,
) -> None:
    """Print the JSON Schema of spec files (for editors) or the Markdown language reference;
    with --plan, those of plan.json; with --trial, those of a results store's records.

    Example: tooluse schema --out tooluse.schema.json ; tooluse schema --markdown --out
    docs/spec-reference.md ; tooluse schema --plan --markdown --out docs/plan-format.md ;
    tooluse schema --trial --markdown --out docs/trial-format.md
    """
    if plan and trial:
        raise ToolUseError("--plan, --trial: give only one of them")
    if output is not None:
        check_output(output)
    if trial:
        from tooluse.bench.trial_schema import trial_json_schema, trial_markdown

        text = trial_markdown() if markdown else json.dumps(trial_json_schema(), indent=2)
    elif plan:
        from tooluse.engine.plan_file import plan_json_schema, plan_markdown

        text = plan_markdown() if markdown else json.dumps(plan_json_schema(), indent=2)
    else:
        from tooluse.spec.schema import json_schema, markdown_reference

        text = markdown_reference() if markdown else json.dumps(json_schema(), indent=2)
    if output is None:
        sys.stdout.write(text + "\n")
    else:
        write_text(output, text + "\n")
        err.print(f"wrote {output}")


@tools_app.command("build")
@user_errors
def tools_build(
    output: Annotated[Path, typer.Option("--out", help="directory for the STL files")] = Path(
        "tools_stl"),
    check: Annotated[bool, typer.Option("--check", help="write nothing; exit 1 if the files "
                                        "in --out differ from a fresh build")] = False,
    as_json: JsonOption = False,
) -> None:
    """Generate the printable STL files (mm) of tools, holders and part rigs.

    Example: tooluse tools build --out tools_stl ; tooluse tools build --check
    """
    from tooluse.tools.build import build_all, build_meshes, compare_with
    from tooluse.tools.checks import check_printable

    if not check:
        check_output_dir(output)
    meshes = build_meshes()
    problems = {name: check_printable(m) for name, m in meshes.items()}
    bad = {k: v for k, v in problems.items() if v}
    if bad:
        raise ToolUseError("generated meshes are not printable: " + "; ".join(
            f"{k}: {', '.join(v)}" for k, v in bad.items()))
    if check:
        stale = compare_with(output, meshes)
        if as_json:
            print(json.dumps({"out": str(output), "up_to_date": not stale, "differ": stale}))
        elif stale:
            err.print(f"[red]✗[/] differ from a fresh build: {', '.join(stale)}")
        else:
            out.print(f"[green]✓[/] {len(meshes)} STL files in {output} match a fresh build")
        raise typer.Exit(1 if stale else 0)
    try:
        written = build_all(output)
    except OSError as exc:
        raise ToolUseError(f"cannot write to {output}: {exc}") from exc
    if as_json:
        print(json.dumps({"out": str(output), "files": [str(p) for p in written], "parts": {
            name: {"volume_mm3": float(m.volume), "extents_mm": m.extents.tolist(),
                   "faces": len(m.faces)} for name, m in meshes.items()}}))
        return
    table = Table("part", "volume (cm³)", "extents (mm)", "faces", title=f"wrote {output}/")
    for name, m in meshes.items():
        table.add_row(name, f"{m.volume / 1000:.1f}",
                      " × ".join(f"{e:.0f}" for e in m.extents), str(len(m.faces)))
    out.print(table)


