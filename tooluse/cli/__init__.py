"""The ``tooluse`` command line: thin typer commands that parse, call one core function,
render with rich and map errors to exit codes (0 ok, 1 no result, 2 bad input, 3 an internal
error: :func:`~tooluse.cli.common.user_errors` is the one boundary).

One module per group of commands: :mod:`~tooluse.cli.spec` (validate, schema, tools build),
:mod:`~tooluse.cli.plan` (plan), :mod:`~tooluse.cli.bench` (bench ik, birrt, follow, solve,
work), :mod:`~tooluse.cli.results` (bench all, bench replay, report), :mod:`~tooluse.cli.sim`
(simulate, render); what they share is in
:mod:`~tooluse.cli.common`.
"""

from __future__ import annotations

import os
import sys
from typing import Annotated

import typer

from tooluse import __version__
from tooluse.cli import bench, plan, results, sim, spec  # noqa: F401  (register the commands)
from tooluse.cli.common import DEBUG, app

__all__ = ["app", "run"]


def _version(value: bool) -> None:
    if value:
        print(f"tooluse {__version__}")
        raise typer.Exit(0)


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="print the version")
    ] = False,
    debug: Annotated[bool, typer.Option("--debug", help="show the traceback of an internal "
                                        "error (exit code 3) instead of one line")] = False,
) -> None:
    """Benchmark and planner for robot tool use under force and motion constraints."""
    DEBUG["on"] = debug or bool(os.environ.get("TOOLUSE_DEBUG"))


def run() -> None:
    """The ``tooluse`` console script: the typer app, with a usage error (an unknown option,
    a missing argument or command, a value of the wrong type) said on one line of stderr,
    exit code 2, instead of typer's boxed panel, so it reads like every other input error. A
    group given no command prints its help first. Output into a pipe its reader has closed
    (``tooluse report | head -1``) ends the process as it ends ``cat`` (SIGPIPE), not as a
    failure of the command: what it wrote to files is written."""
    import signal

    from typer.core import _click  # the click typer vendors (typer >= 0.2x)

    if hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)

    try:
        code = app(standalone_mode=False)
    except _click.exceptions.UsageError as exc:
        ctx = exc.ctx
        where = f" (see {ctx.command_path} --help)" if ctx is not None else ""
        what = exc.format_message() or "missing command"  # a group's no_args_is_help
        print(f"error: {what}{where}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except _click.exceptions.ClickException as exc:
        print(f"error: {exc.format_message()}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except typer.Abort:
        print("aborted", file=sys.stderr)
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    run()
