"""What the ``fawkes`` tools share: the argument parser class, error and JSON output.

A tool module registers its subcommand with ``add_parser(subparsers)`` and sets a handler
(``parser.set_defaults(handler=...)``): a function of the parsed arguments returning the exit
status. Handlers report user errors with :func:`fail` (one line on stderr, status 1) or let a
:class:`~fawkes.errors.FawkesError` escape, which :func:`fawkes.cli.main.main` prints the
same way; a traceback means a bug.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, NoReturn, TypeAlias

if TYPE_CHECKING:
    from rich.console import Console

    Subparsers: TypeAlias = argparse._SubParsersAction[argparse.ArgumentParser]

__all__ = [
    "EXIT_ERROR",
    "EXIT_USAGE",
    "PIPE_WIDTH",
    "ArgumentParser",
    "Handler",
    "Subparsers",
    "console",
    "error_line",
    "fail",
    "print_json",
]

#: Exit status of a failed command (bad input, unknown name, invalid file).
EXIT_ERROR = 1
#: Exit status of a command line that could not be parsed.
EXIT_USAGE = 2

#: A subcommand's handler: parsed arguments in, exit status out.
Handler: TypeAlias = Callable[[argparse.Namespace], int]


class ArgumentParser(argparse.ArgumentParser):
    """An ``argparse`` parser that reports usage errors in one line on stderr."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def error_line(message: object) -> str:
    """``message`` as one line: line breaks and runs of white space become one space."""
    return " ".join(str(message).split())


def fail(message: object, prog: str = "fawkes") -> int:
    """Print ``prog: error: message`` as one line on stderr; returns :data:`EXIT_ERROR`."""
    print(f"{prog}: error: {error_line(message)}", file=sys.stderr)
    return EXIT_ERROR


#: Width of tables written to a file or pipe (unless ``COLUMNS`` says otherwise).
PIPE_WIDTH = 120


def console() -> Console:
    """A rich console on the current ``sys.stdout``.

    On a terminal it uses the terminal's width and colours; into a file or pipe it writes plain
    text :data:`PIPE_WIDTH` (or ``$COLUMNS``) characters wide. (rich is imported here, not
    with this module: ``fawkes run`` prints no tables and starts faster without it.)
    """
    from rich.console import Console

    out = sys.stdout
    width: int | None = None
    if not (hasattr(out, "isatty") and out.isatty()):
        columns = os.environ.get("COLUMNS", "")
        width = int(columns) if columns.isdigit() and int(columns) > 0 else PIPE_WIDTH
    return Console(file=out, highlight=False, soft_wrap=False, width=width)


def print_json(obj: object) -> None:
    """Print ``obj`` as indented JSON on stdout."""
    print(json.dumps(obj, indent=2, ensure_ascii=False))
