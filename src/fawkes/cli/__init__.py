"""The ``fawkes`` command line: one subcommand per tool (``fawkes iface``, ...).

The console script is :func:`fawkes.cli.main.main`; :data:`fawkes.cli.main.TOOLS` lists the
tool modules of this package, each with an ``add_parser(subparsers)`` function that registers
its subcommand. Nothing is imported here, so ``python -m fawkes.cli.main`` runs cleanly.
"""

__all__: list[str] = []
