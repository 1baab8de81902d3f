"""What the commands share: the typer apps, the consoles, option types, error mapping, atomic
writes and the benchmark runner."""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from tooluse.atomic import write_atomic
from tooluse.errors import ToolUseError, safe_name, safe_text
from tooluse.spec.builtin import builtin_tasks, task_file

app = typer.Typer(
    name="tooluse",
    help="Benchmark and planner for robot tool use under force and motion constraints.\n\n"
    "Example: tooluse validate specs/",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="markdown",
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

out = Console(width=None if sys.stdout.isatty() or "COLUMNS" in os.environ else 100_000,
              emoji=False)  # a ":100:" in "file:100:7" is a line number, not an emoji
err = Console(stderr=True, soft_wrap=True, emoji=False)  # an error is one line, piped or not
DEBUG = {"on": bool(os.environ.get("TOOLUSE_DEBUG"))}
"""``tooluse --debug`` (or ``TOOLUSE_DEBUG=1``): an internal error shows its traceback."""
INTERNAL_EXIT = 3
"""The exit code of an internal error (a bug in tooluse, not the user's input)."""

F = TypeVar("F", bound=Callable[..., Any])

JsonOption = Annotated[bool, typer.Option("--json", help="print one JSON object on stdout")]
TasksOption = Annotated[list[Path] | None, typer.Option(
    "--task", help="task file or built-in task name (repeat for several); default: the four "
    "built-in tasks")]
SeedOption = Annotated[int, typer.Option("--seed", min=0, help="master seed")]
BenchOutOption = Annotated[Path | None, typer.Option(
    "--out", help="also write the results (with provenance) to this JSON file")]


def _passed_through() -> tuple[type[BaseException], ...]:
    """What the boundary lets through: typer's exits and usage errors (its own click, or
    click, whichever this typer uses) and Ctrl-C."""
    out: list[type[BaseException]] = [KeyboardInterrupt]
    out += [t for t in (getattr(typer, n, None) for n in ("Exit", "Abort", "TyperException"))
            if isinstance(t, type)]
    try:
        import click

        out += [click.exceptions.ClickException, click.exceptions.Exit, click.exceptions.Abort]
    except ImportError:  # typer >= 0.2x vendors click
        pass
    return tuple(out)


_PASS_THROUGH = _passed_through()


def _error_json(exc: BaseException, code: int, kind: str, message: str) -> str:
    body: dict[str, Any] = {"kind": kind, "exit_code": code, "message": message}
    problems = getattr(exc, "problems", None)
    if kind == "input" and problems:
        body["problems"] = [{"file": str(p.file), "line": p.line, "column": p.column,
                             "field": p.field, "message": p.message} for p in problems]
    return json.dumps({"error": body})


def user_errors(func: F) -> F:
    """The one error boundary of every command. A :class:`ToolUseError` (the user's mistake)
    becomes its message on stderr and its exit code (2); anything else is an internal error:
    a one-line message naming it and exit code 3 (``--debug``: the traceback). Under
    ``--json`` the error is also one JSON object on stdout (``{"error": {...}}``)."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        as_json = bool(kwargs.get("as_json"))
        try:
            return func(*args, **kwargs)
        except _PASS_THROUGH:
            raise
        except ToolUseError as exc:
            if as_json:
                print(_error_json(exc, exc.exit_code, "input", str(exc)))
            err.print(f"[bold red]error:[/] {escape(safe_text(str(exc)))}", markup=True,
                      highlight=False)
            raise typer.Exit(exc.exit_code) from None
        except Exception as exc:  # the boundary: nothing else may escape
            if DEBUG["on"]:
                raise
            what = str(exc).splitlines()[0][:300] if str(exc) else ""
            message = (f"internal error: {type(exc).__name__}" + (f": {what}" if what else "")
                       + " (a bug in tooluse, not in your input; `tooluse --debug ...` shows "
                       "the traceback)")
            if as_json:
                print(_error_json(exc, INTERNAL_EXIT, "internal", message))
            err.print(f"[bold red]error:[/] {escape(safe_text(message))}", markup=True,
                      highlight=False)
            raise typer.Exit(INTERNAL_EXIT) from None

    return wrapper  # type: ignore[return-value]


def positive_finite(name: str) -> Callable[[float | None], float | None]:
    """A typer callback refusing a number that is not finite and > 0 for option ``name``."""

    def check(value: float | None) -> float | None:
        if value is not None and not (math.isfinite(value) and value > 0):
            raise typer.BadParameter(f"expected a finite number > 0, got {value}",
                                     param_hint=name)
        return value

    return check


def _limits(p: Path) -> tuple[int, int]:
    """The longest name and path (bytes) of the file system ``p`` would be on."""
    for q in (p.absolute(), *p.absolute().parents):
        try:
            return os.pathconf(q, "PC_NAME_MAX"), os.pathconf(q, "PC_PATH_MAX")
        except (OSError, ValueError):
            continue
    return 255, 4096


def _place_problem(p: Path, want: str) -> str | None:
    """Why nothing can be written at ``p`` (``want``: "file" or "directory"), or None: a
    name longer than the file system allows, a path longer than it allows, something else
    in the way, the nearest existing folder not a folder, or a file that cannot be made in
    it (read-only, no permission: tried with a temporary file, removed at once)."""
    import tempfile

    name_max, path_max = _limits(p)
    for part in p.parts:
        if len(os.fsencode(part)) > name_max:
            return (f"a name of {len(os.fsencode(part))} bytes; the file system allows "
                    f"{name_max}")
    if len(os.fsencode(str(p.absolute()))) >= path_max:
        return f"a path of more than {path_max - 1} bytes"
    if want == "file" and p.is_dir():
        return "is a directory; expected a file path"
    if want == "file" and p.exists() and not p.is_file():
        return "not a regular file (a FIFO or device); expected a file path"
    if want == "directory" and p.exists() and not p.is_dir():
        return "is a file; expected a directory"
    parent = p if want == "directory" else p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        return f"cannot write there: {safe_name(parent)} is not a directory"
    try:
        fd, probe = tempfile.mkstemp(dir=parent, prefix=".tooluse-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return f"cannot write there: cannot make a file in {safe_name(parent)} ({exc.strerror})"
    return None


def check_output(path: Path, option: str = "--out") -> Path:
    """Refuse, before any work, an output file that cannot be written: empty, a directory,
    under a file, a name or path too long, a read-only or forbidden place. Raises
    ToolUseError naming ``option``."""
    text = str(path)
    if not text.strip() or text == "." or text.endswith(("/", "\\")):
        raise ToolUseError(f"{option} {safe_name(repr(text))}: expected a file path")
    if (why := _place_problem(Path(path), "file")) is not None:
        raise ToolUseError(f"{option} {safe_name(path)}: {why}")
    return Path(path)


def check_output_dir(path: Path, option: str = "--out") -> Path:
    """Refuse, before any work, an output directory that cannot be made or written (as
    :func:`check_output`: a file in the way, a name too long, a read-only place)."""
    if not str(path).strip():
        raise ToolUseError(f"{option} {safe_name(repr(str(path)))}: expected a directory path")
    if (why := _place_problem(Path(path), "directory")) is not None:
        raise ToolUseError(f"{option} {safe_name(path)}: {why}")
    return Path(path)


def write_text(path: Path, text: str) -> None:
    """Write atomically: a partial file never replaces a good one."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, text)
    except OSError as exc:
        raise ToolUseError(f"cannot write {path}: {exc}") from exc


class Progress:
    """Progress of long work on stderr: a bar on a terminal; when stderr is not a terminal
    (piped, in CI, under ``nohup``), one line per ``every`` seconds at most, and one at the
    end, so a log shows the work moving. Use as a context manager; ``advance(text)`` after
    each unit of ``total`` (``total`` None: an open count)."""

    def __init__(self, title: str, total: int | None, every: float = 10.0) -> None:
        self.title, self.total, self.every = title, total, every
        self.done = 0
        self._bar: Any = None
        self._tid: Any = None
        self._t0 = self._last = 0.0

    def __enter__(self) -> Progress:
        import time

        self._t0 = self._last = time.monotonic()
        if err.is_terminal:
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn
            from rich.progress import Progress as Bar

            self._bar = Bar(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn(), console=err, transient=True)
            self._bar.__enter__()
            self._tid = self._bar.add_task(self.title, total=self.total)
        return self

    def advance(self, text: str = "", k: int = 1) -> None:
        import time

        self.done += k
        if self._bar is not None:
            self._bar.update(self._tid, advance=k, description=text or self.title)
            return
        now = time.monotonic()
        if now - self._last >= self.every:
            self._last = now
            self._line(text, now)

    def _line(self, text: str, now: float) -> None:
        of = f"/{self.total}" if self.total is not None else ""
        print(f"{self.title}: {self.done}{of} after {now - self._t0:.0f} s"
              + (f" ({text})" if text else ""), file=sys.stderr, flush=True)

    def __exit__(self, *exc: object) -> None:
        import time

        if self._bar is not None:
            self._bar.__exit__(*exc)
        elif self.done:
            self._line("", time.monotonic())


def run_bench(name: str, title: str, total: int, seed: int, output: Path | None,
              run: Callable[[Callable[[str], None]], dict[str, Any]],
              **header: Any) -> dict[str, Any]:
    """Run a one-shot benchmark (``bench work``) under :class:`Progress` and add its
    provenance; write ``output``. ``run(advance)`` does the work and calls
    ``advance(description)`` once per unit of ``total``."""
    from tooluse.provenance import provenance

    if output is not None:
        check_output(output)
    with Progress(title, total) as bar:
        report = run(bar.advance)
    report = {"benchmark": name, **header, **report, "provenance": provenance(seed)}
    if output is not None:
        write_text(output, json.dumps(report, indent=2) + "\n")
    return report


def print_table(t: Any, notes: bool = True) -> None:
    """A report table (:class:`tooluse.report.table.Table`) for people: a rich table with
    its title, then its notes as lines."""
    from rich.table import Table as Rich

    rt = Rich(*map(escape, t.columns), title=escape(t.title) if t.title else None)
    for row in t.rows:
        rt.add_row(*map(escape, row))
    out.print(rt)
    for n in t.notes if notes else []:
        out.print(n, highlight=False, markup=False, soft_wrap=True)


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



BUILTIN_TASKS = builtin_tasks()
"""The built-in task files (absolute: the commands find them from any directory)."""
DEFAULT_TASK = Path(BUILTIN_TASKS[0].stem)
"""The first built-in task, by name (resolved by :func:`task_file`; shown so in ``--help``)."""


def named_task(given: Path | str) -> Path:
    """:func:`~tooluse.spec.builtin.task_file` of ``given``, with a note on stderr when a
    file of the working directory stands in for the built-in task of that name."""
    found = task_file(given)
    say_shadow(given, found, "task")
    return found


def say_shadow(given: Path | str, found: Path, kind: str) -> None:
    """Print :func:`~tooluse.spec.builtin.shadow_note`'s note, if any, on stderr."""
    from tooluse.spec.builtin import shadow_note

    note = shadow_note(given, found, kind)
    if note is not None:
        err.print(f"note: {safe_text(note)}", markup=False, highlight=False)


def task_files(given: list[Path] | None) -> list[Path]:
    """The task files of ``--task`` options (paths or built-in names), else the built-in
    tasks."""
    return [named_task(t) for t in given] if given else list(BUILTIN_TASKS)
