"""What the commands tell the user on stderr, and how much: ``-q`` and ``-v``.

Errors always go out (from :func:`usvplan.cli.main`); ``-q`` silences the
rest, ``-v`` adds details. A progress bar is drawn only when stderr is a
terminal and not quiet, so logs and pipelines stay clean.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from usvplan.io import builtin


@dataclass(frozen=True)
class Messages:
    """How chatty a command is."""

    quiet: bool = False
    verbose: bool = False

    def info(self, text: str) -> None:
        """A line the user normally sees."""
        if not self.quiet:
            print(f"usvplan: {text}", file=sys.stderr, flush=True)

    def warn(self, text: str) -> None:
        """A warning (silenced by -q)."""
        if not self.quiet:
            print(f"usvplan: warning: {text}", file=sys.stderr, flush=True)

    def detail(self, text: str) -> None:
        """A line only -v shows."""
        if self.verbose and not self.quiet:
            print(f"usvplan: {text}", file=sys.stderr, flush=True)

    def figures(self, text: str) -> None:
        """A figure line printed as is (the table of ``usvplan chart``)."""
        if not self.quiet:
            print(text, file=sys.stderr, flush=True)

    @contextmanager
    def progress(self, label: str) -> Iterator[Callable[[str, int, int], None]]:
        """A ``(stage, done, total)`` callback drawing a bar on a terminal, else doing nothing."""
        if self.quiet or not sys.stderr.isatty():
            yield lambda stage, done, total: None
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            Progress,
            TaskID,
            TextColumn,
            TimeElapsedColumn,
        )

        with Progress(
            TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
            TimeElapsedColumn(), console=Console(stderr=True), transient=True,
        ) as bar:
            tasks: dict[str, TaskID] = {}

            def update(stage: str, done: int, total: int) -> None:
                if stage not in tasks:
                    tasks[stage] = bar.add_task(f"{label}: {stage}", total=total)
                bar.update(tasks[stage], completed=done, total=total)

            yield update

    @contextmanager
    def status(self, text: str) -> Iterator[None]:
        """A spinner with ``text`` on a terminal while a step without steps runs."""
        if self.quiet or not sys.stderr.isatty():
            yield
            return
        from rich.console import Console

        with Console(stderr=True).status(text):
            yield


def prepare_builtin(charts: tuple[str, ...], say: Messages) -> None:
    """Build the built-in coastline's cache on first use, saying so and how long it took."""
    for chart in charts:
        if not builtin.is_builtin(chart):
            continue
        provider = builtin.provider_of(chart)
        if builtin.is_cached(provider):
            continue
        say.info(
            f"building the built-in coastline cache ({provider.name}) in {builtin.cache_path(provider)}: "
            "once, about half a minute"
        )
        seconds = builtin.build_cache(provider)
        say.info(f"built the {provider.name} coastline cache in {seconds:.0f} s")
