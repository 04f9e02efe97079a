"""The ``auvcover`` command line: parse, call the library, show results, exit.

Nothing is computed here. Known errors (:class:`~auvcover.errors.AuvcoverError`) become one
line on stderr and their exit code; see ``docs/cli.md`` for the exit codes.
"""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable
from typing import Any

import typer
from rich.console import Console

from . import __version__
from .errors import AuvcoverError

app = typer.Typer(
    name="auvcover",
    help="Coverage planning and profile following for close-proximity AUV inspection.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
#: human-readable output goes to stderr so that --json stdout stays clean
console = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"auvcover {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Show the version and exit."),
) -> None:
    """Coverage planning and profile following for close-proximity AUV inspection."""


def handle_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn library errors into one line on stderr and their exit code."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except AuvcoverError as exc:
            console.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            console.print("[bold red]interrupted[/]")
            raise typer.Exit(130) from None

    return wrapper


def emit_json(doc: Any) -> None:
    """Print ``doc`` as JSON on stdout (the only thing --json writes there)."""
    sys.stdout.write(json.dumps(doc, indent=2, sort_keys=False) + "\n")
    sys.stdout.flush()
