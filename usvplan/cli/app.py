"""The ``usvplan`` application that every command registers on, and one-line messages to stderr."""

from __future__ import annotations

import sys
from typing import TextIO

import typer

from usvplan import __version__

app = typer.Typer(
    name="usvplan",
    help="Plan maritime search routes for unmanned surface vehicles.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"usvplan {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Plan maritime search routes for unmanned surface vehicles."""


def echo_err(message: str, stream: TextIO | None = None) -> None:
    """One line to stderr."""
    print(message, file=stream or sys.stderr, flush=True)
