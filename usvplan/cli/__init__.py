"""The ``usvplan`` command line: parses, calls the library, prints.

Every command lives in a module of its own, registered on the application
of :mod:`usvplan.cli.app`; this one runs it, with the one-line error
reporting and the exit codes:

* 0 success;
* 1 a planning failure (or an unexpected error);
* 2 a bad argument or input file;
* 3 the plan covers less than ``--min-coverage``;
* 130 and 143 stopped by SIGINT or SIGTERM (earlier outputs are left as they were);
* 141 the reader of stdout closed it (``| head``), as a shell reports SIGPIPE.

Messages go to stderr as ``usvplan: error: ...`` or ``usvplan: warning: ...``,
one line each; stdout carries only data (``--json``, ``-o -``). Set
``USVPLAN_DEBUG=1`` for a traceback on unexpected errors.
"""

from __future__ import annotations

import os
import signal
import sys
import traceback
import warnings
from collections.abc import Sequence

from usvplan.cli import batch, chart, compare, plan  # noqa: F401  (each module registers its command)
from usvplan.cli.app import app, echo_err
from usvplan.cli.options import option_name
from usvplan.errors import (
    EXIT_BROKEN_PIPE,
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USAGE,
    ParameterError,
    StdoutClosed,
    UsvplanError,
    UsvplanWarning,
)


def _show_warning(message: Warning | str, category: type[Warning], *args: object, **kwargs: object) -> None:
    if issubclass(category, UsvplanWarning):
        echo_err(f"usvplan: warning: {message}")
    else:
        echo_err(f"usvplan: warning: {category.__name__}: {message}")


def _click_kinds(exc: BaseException) -> set[str]:
    """Class names in an exception's ancestry.

    Typer re-exports click's exceptions under a private module in recent
    releases and click's own in older ones; matching by name handles both.
    """
    return {cls.__name__ for cls in type(exc).__mro__}


def _usage_message(exc: Exception) -> str:
    """Click's message for a usage error, with the command to ask for help."""
    fmt = getattr(exc, "format_message", None)
    message = fmt() if callable(fmt) else str(exc)
    ctx = getattr(exc, "ctx", None)
    name = getattr(getattr(ctx, "command", None), "name", None)
    if name and name != "usvplan":
        return f"{message} (see usvplan {name} --help)"
    return f"{message} (see usvplan --help)"


class Terminated(BaseException):
    """SIGTERM arrived: unwound like an interrupt, so that staged outputs are removed and earlier ones kept."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit code (the console script exits with it)."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        return _run(args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _run(args: list[str]) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("always", UsvplanWarning)
        warnings.showwarning = _show_warning
        try:
            result = app(args=args, prog_name="usvplan", standalone_mode=False)
        except StdoutClosed:
            # The reader of stdout went away (``| head``): stop quietly, as a
            # shell tool killed by SIGPIPE would, and keep Python's exit-time
            # flush of the dead pipe from printing a second error.
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return EXIT_BROKEN_PIPE
        except ParameterError as exc:
            echo_err(f"usvplan: error: {exc.message(option_name)}")
            return exc.exit_code
        except UsvplanError as exc:
            echo_err(f"usvplan: error: {exc}")
            return exc.exit_code
        except KeyboardInterrupt:
            echo_err("usvplan: interrupted")
            return EXIT_INTERRUPTED
        except Terminated:
            echo_err("usvplan: terminated")
            return EXIT_TERMINATED
        except Exception as exc:
            kinds = _click_kinds(exc)
            if "Exit" in kinds:
                return int(getattr(exc, "exit_code", 0))
            if "Abort" in kinds:
                echo_err("usvplan: aborted")
                return 130
            if "NoArgsIsHelpError" in kinds:
                echo_err(_usage_message(exc).rsplit(" (see", 1)[0].rstrip())
                return EXIT_USAGE
            if "ClickException" in kinds:
                echo_err(f"usvplan: error: {_usage_message(exc)}")
                return int(getattr(exc, "exit_code", EXIT_USAGE)) or EXIT_USAGE
            # The last line of defence: one line, no traceback.
            if os.environ.get("USVPLAN_DEBUG"):
                traceback.print_exc()
            echo_err(f"usvplan: internal error: {type(exc).__name__}: {exc} (USVPLAN_DEBUG=1 shows a traceback)")
            return EXIT_FAILURE
    return int(result) if isinstance(result, int) else 0
