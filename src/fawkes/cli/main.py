"""``fawkes``: the command line entry point.

Usage: ``fawkes TOOL ...`` where each tool is a module of :mod:`fawkes.cli` listed in
:data:`TOOLS`. Adding a tool is one line here: a module with ``add_parser(subparsers)`` that
registers its subcommand and sets ``handler`` (see :mod:`fawkes.cli._common`).

Errors a user can cause (a bad file, an unknown type, an invalid definition) print one line on
stderr and exit with status 1; a command line that does not parse exits with status 2.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence

from fawkes import __version__
from fawkes.cli._common import EXIT_ERROR, EXIT_USAGE, ArgumentParser, fail
from fawkes.errors import FawkesError

__all__ = ["TOOLS", "build_parser", "main"]

#: The tool modules, in the order ``fawkes --help`` lists them.
TOOLS: tuple[str, ...] = (
    "fawkes.cli.iface",
    "fawkes.cli.run",
    "fawkes.cli.plugin",
    "fawkes.cli.bb",
    "fawkes.cli.config",
    "fawkes.cli.log",
    "fawkes.cli.stats",
    "fawkes.cli.instances",
    "fawkes.cli.webview",
    "fawkes.cli.tf",
    "fawkes.cli.recording",
    "fawkes.cli.skill",
)


#: Commands whose parser needs only their own tool module: ``fawkes run`` is how a robot
#: starts, and importing the other tools (rich tables, the tf and bb clients) would only
#: delay it.
_SINGLE_TOOL = {"run": "fawkes.cli.run"}


def build_parser(tools: Sequence[str] = TOOLS) -> ArgumentParser:
    """The parser of the whole command line, with every tool of ``tools`` registered."""
    parser = ArgumentParser(
        prog="fawkes",
        description="fawkes-py: the Fawkes robot software framework in Python.",
    )
    parser.add_argument("--version", action="version", version=f"fawkes-py {__version__}")
    subparsers = parser.add_subparsers(title="tools", dest="tool", metavar="TOOL")
    subparsers.required = True
    for name in tools:
        importlib.import_module(name).add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``fawkes`` command line; returns the exit status.

    Args:
        argv: The arguments without the program name; None for ``sys.argv[1:]``.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    single = _SINGLE_TOOL.get(argv[0]) if argv else None
    parser = build_parser((single,) if single is not None else TOOLS)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version and usage errors
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    try:
        status = args.handler(args)
        sys.stdout.flush()
    except BrokenPipeError:  # `fawkes iface list | head`: the reader left, nothing to say
        _silence_stdout()
        return EXIT_ERROR
    except FawkesError as e:
        return fail(e)
    except OSError as e:
        return fail(_os_error(e))
    except KeyboardInterrupt:
        return 130
    return int(status)


def _os_error(e: OSError) -> str:
    if e.filename is None:
        return str(e.strerror or e)
    return f"{e.strerror or e}: {str(e.filename)!r}"


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that flushing it at exit does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
