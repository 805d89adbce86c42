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

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_COVERAGE = 3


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


class ParameterError(InputError):
    """An option value that cannot be used (resolution <= 0, NaN...)."""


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


class PlanningError(UsvplanError):
    """The inputs were readable but no plan could be made: exit code 1."""


class UsvplanWarning(UserWarning):
    """Something the user should know that does not stop the work."""
