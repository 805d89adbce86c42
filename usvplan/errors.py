"""The one exception hierarchy of usvplan.

Every failure the user can cause or meet is a :class:`UsvplanError`. The CLI
maps the classes to exit codes (:attr:`UsvplanError.exit_code`) and prints
``str(error)`` as one line on stderr, so messages are written to stand alone:
they name the file or the option and say what is wrong with it.

Warnings that do not stop the work (a repaired polygon, a chart that adds
nothing) are issued with :func:`warnings.warn` and category
:class:`UsvplanWarning`; the CLI prints them as one line each and the
pipeline records them in the report.
"""

from __future__ import annotations

import os
from collections.abc import Callable

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_COVERAGE = 3
#: A run stopped by SIGINT or SIGTERM (128 + the signal, as shells report them).
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143
#: Exit status when stdout's reader went away: 128 + SIGPIPE, as shells report it.
EXIT_BROKEN_PIPE = 141


class UsvplanError(Exception):
    """Base class of every error usvplan reports to its user."""

    exit_code: int = EXIT_FAILURE


class InputError(UsvplanError):
    """A bad argument or input file: exit code 2."""

    exit_code = EXIT_USAGE


class FileInputError(InputError):
    """A problem with one named input file.

    Parameters
    ----------
    path
        The file, as the user gave it.
    problem
        What is wrong with it, as a phrase ("no such file", "not a raster or
        vector dataset GDAL can read").
    """

    def __init__(self, path: str | os.PathLike[str], problem: str) -> None:
        self.path = os.fspath(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class ParameterError(InputError, ValueError):
    """A parameter value that cannot be used (resolution <= 0, NaN...); a :class:`ValueError` too.

    Parameters
    ----------
    param
        The parameter as the library names it (``spacing_m``); the CLI shows
        the option it comes from instead (``--spacing``).
    problem
        What is wrong, as a phrase that follows the name ("must be greater
        than 0, not -1"). Where it names other parameters, it holds ``{}``
        for each, filled from ``related`` in order.
    related
        Other parameters the problem names.
    """

    def __init__(self, param: str, problem: str, related: tuple[str, ...] = ()) -> None:
        self.param = param
        self.problem = problem
        self.related = related
        super().__init__(self.message(lambda name: name))

    def message(self, name_of: Callable[[str], str]) -> str:
        """The message with every parameter named by ``name_of`` (the CLI's option names)."""
        problem = self.problem.format(*(name_of(r) for r in self.related)) if self.related else self.problem
        return f"{name_of(self.param)} {problem}"


class OutputError(InputError):
    """An output that cannot be written (exists without --overwrite, bad directory)."""


class GridTooLargeError(InputError):
    """The grid would exceed the cell budget.

    Attributes
    ----------
    cells
        Cells the requested grid would have.
    budget
        The cell budget.
    suggested_resolution_m
        A resolution, in metres, at which the same extent fits the budget.
    """

    def __init__(self, cells: int, budget: int, resolution_m: float, suggested_resolution_m: float) -> None:
        self.cells = cells
        self.budget = budget
        self.suggested_resolution_m = suggested_resolution_m
        super().__init__(
            f"the grid at {resolution_m:g} m would have {cells:,} cells, over the budget of "
            f"{budget:,} (--max-cells); --resolution {suggested_resolution_m:g} fits"
        )


class AreaOnLandError(InputError):
    """The search area holds no free water cell."""


class UnknownCoversAreaError(InputError):
    """The unknown obstacles leave no water of the search area to sail (the CLI names their file)."""


class PlanningError(UsvplanError):
    """The inputs were readable but no plan could be made: exit code 1."""


class SimulationFault(PlanningError):
    """The simulation reached a state it should never reach (a bug to report, not a user's mistake)."""


class UsvplanWarning(UserWarning):
    """Something the user should know that does not stop the work."""


class StdoutClosed(UsvplanError):
    """The reader of stdout went away (``usvplan plan ... | head``): stop quietly with 141."""

    exit_code = EXIT_BROKEN_PIPE
