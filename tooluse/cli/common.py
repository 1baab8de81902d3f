"""What the commands share: the typer apps, the consoles, option types, error mapping, atomic
writes and the benchmark runner."""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console

from tooluse.atomic import write_atomic
from tooluse.errors import ToolUseError

app = typer.Typer(
    name="tooluse",
    help="Benchmark and planner for robot tool use under force and motion constraints.\n\n"
    "Example: tooluse validate specs/",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="rich",
)
tools_app = typer.Typer(
    help="Printable tool models, holders and part rigs.\n\nExample: tooluse tools build",
    no_args_is_help=True,
)
app.add_typer(tools_app, name="tools")
bench_app = typer.Typer(
    help="Benchmarks with provenance (commit, machine, seed).\n\nExample: tooluse bench ik",
    no_args_is_help=True,
)
app.add_typer(bench_app, name="bench")

out = Console()
err = Console(stderr=True)

F = TypeVar("F", bound=Callable[..., Any])

JsonOption = Annotated[bool, typer.Option("--json", help="print one JSON object on stdout")]
TasksOption = Annotated[list[Path] | None, typer.Option(
    "--task", help="task file (repeat for several); default: the four built-in tasks")]
SeedOption = Annotated[int, typer.Option("--seed", help="master seed")]
BenchOutOption = Annotated[Path | None, typer.Option(
    "--out", help="also write the results (with provenance) to this JSON file")]


def user_errors(func: F) -> F:
    """Turn a :class:`ToolUseError` into its message on stderr and its exit code."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except ToolUseError as exc:
            err.print(f"[bold red]error:[/] {exc}", markup=True, highlight=False)
            raise typer.Exit(exc.exit_code) from None

    return wrapper  # type: ignore[return-value]


def write_text(path: Path, text: str) -> None:
    """Write atomically: a partial file never replaces a good one."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, text)
    except OSError as exc:
        raise ToolUseError(f"cannot write {path}: {exc}") from exc


def run_bench(name: str, title: str, total: int, seed: int, output: Path | None,
               run: Callable[[Callable[[str], None]], dict[str, Any]],
               **header: Any) -> dict[str, Any]:
    """Run a benchmark under a progress bar (stderr) and add its provenance; write ``output``.

    ``run(advance)`` does the work and calls ``advance(description)`` once per unit of
    ``total``."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from tooluse.provenance import provenance

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  console=err, transient=True) as bar:
        tid = bar.add_task(title, total=total)
        report = run(lambda d: bar.update(tid, advance=1, description=d))
    report = {"benchmark": name, **header, **report, "provenance": provenance(seed)}
    if output is not None:
        write_text(output, json.dumps(report, indent=2) + "\n")
    return report


def show(report: dict[str, Any], as_json: bool, output: Path | None,
          *renderables: Any) -> None:
    """A bench command's output: the report as one JSON object, or the renderables (tables,
    lines) for people and where the report was written."""
    if as_json:
        print(json.dumps(report))
        return
    for r in renderables:
        out.print(r)
    if output is not None:
        out.print(f"wrote {output}")



DEFAULT_TASK = Path("specs/hammer_pulling.yaml")
BUILTIN_TASKS = [Path(f"specs/{t}.yaml") for t in
                 ("hammer_pulling", "screw_driving", "wrench_turning", "knife_cutting")]
