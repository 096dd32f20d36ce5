"""``fawkes plugin new NAME [--dir DIR]``: write a plugin package to start from.

The package is complete: it installs with pip (its ``pyproject.toml`` declares the plugin
under the ``fawkes.plugins`` entry point group, so ``fawkes run -p NAME`` finds it), it runs
without installing (``fawkes run --plugin-path NAME/src -p NAME``), and its test passes as
written (``cd NAME && python -m pytest``: the test uses :mod:`fawkes.testing` and the
project's ``pytest`` settings put ``src`` on the path). Layout::

    NAME/
      pyproject.toml          entry point NAME = "NAME:<Camel>Plugin"
      README.md
      src/NAME/__init__.py    the Plugin class
      src/NAME/thread.py      one thread: counts TestInterface::NAME up by /NAME/step
      tests/test_NAME.py      steps it with fawkes.testing.Harness
"""

from __future__ import annotations

import argparse
import importlib.util
import keyword
import re
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

from fawkes.cli._common import fail

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_new_parser", "plugin_files", "write_plugin"]

_PROG = "fawkes plugin new"
_NAME = re.compile(r"[a-z_][a-z0-9_]*")


def add_new_parser(sub: Subparsers) -> None:
    """Register ``fawkes plugin new`` on the subcommands of ``fawkes plugin``."""
    p = sub.add_parser(
        "new",
        help="write a plugin package skeleton (pyproject, a thread, a test)",
        description="Write a plugin package NAME/ with a pyproject.toml declaring the "
        "fawkes.plugins entry point, one thread and a test with fawkes.testing.",
    )
    p.add_argument("name", metavar="NAME", help="the plugin (and package) name, e.g. my_robot")
    p.add_argument(
        "--dir",
        metavar="DIR",
        default=".",
        help="where to create the NAME/ directory (default: the current directory)",
    )
    p.set_defaults(handler=_new)


def _camel(name: str) -> str:
    return "".join(part[:1].upper() + part[1:] for part in name.split("_") if part) or "My"


def check_plugin_name(name: str) -> None:
    """Refuse a name that is no plain lower-case identifier or that is taken.

    Raises:
        ValueError: Naming the rule that is broken.
    """
    if not _NAME.fullmatch(name) or keyword.iskeyword(name):
        raise ValueError(
            f"plugin name {name!r}: use a lower-case Python identifier "
            "(letters, digits, '_'; e.g. my_robot)"
        )
    if importlib.util.find_spec(f"fawkes.plugins.{name}") is not None:
        raise ValueError(f"plugin name {name!r}: a bundled plugin has that name; choose another")
    if importlib.util.find_spec(name) is not None:
        raise ValueError(
            f"plugin name {name!r}: a Python module of that name exists already; choose another"
        )


def plugin_files(name: str) -> dict[str, str]:
    """The files of the skeleton of plugin ``name``: relative path → text."""
    camel = _camel(name)
    init = f'''\
        """The {name} plugin: one thread that counts ``TestInterface::{name}`` up.

        Start it with ``fawkes run --plugin-path src -p {name}`` (from this directory), or
        ``pip install -e .`` and ``fawkes run -p {name}`` (the entry point in pyproject.toml).
        """

        from fawkes.core import Thread
        from fawkes.plugin import Plugin

        from .thread import {camel}Thread

        __all__ = ["{camel}Plugin", "{camel}Thread"]


        class {camel}Plugin(Plugin):
            """The threads of the {name} plugin."""

            description = "Counts TestInterface::{name} up by /{name}/step per iteration"

            def threads(self) -> list[Thread]:
                return [{camel}Thread()]
        '''
    thread = f'''\
        """The thread of the {name} plugin."""

        from fawkes.aspect import (
            BlackBoardAspect,
            BlockedTimingAspect,
            ConfigurableAspect,
            LoggingAspect,
            WakeupHook,
        )
        from fawkes.core import Thread
        from fawkes.interfaces import TestInterface


        class {camel}Thread(
            Thread, BlockedTimingAspect, BlackBoardAspect, ConfigurableAspect, LoggingAspect
        ):
            """Counts ``TestInterface::{name}`` up by ``/{name}/step`` once per iteration.

            Make it yours: open what you read and write in ``init()``, do one step of work in
            ``loop()`` (it runs at the THINK hook of every main-loop iteration), and close
            what you opened in ``finalize()``.
            """

            wakeup_hook = WakeupHook.THINK

            def __init__(self) -> None:
                super().__init__(name="{camel}Thread")

            def init(self) -> None:
                self.step = self.config.get_int("/{name}/step", 1)
                self.out = self.blackboard.open_for_writing(TestInterface, "{name}")
                self.logger.log_debug(self.name, f"counting up by {{self.step}}")

            def loop(self) -> None:
                for msg in self.out.messages():  # a SetTestIntMessage sets the count
                    if isinstance(msg, TestInterface.SetTestIntMessage):
                        self.out.test_int = msg.test_int
                self.out.test_int += self.step
                self.out.write()

            def finalize(self) -> None:
                self.blackboard.close(self.out)
        '''
    test = f'''\
        """Tests of the {name} plugin: real aspects and blackboard, stepped deterministically."""

        from fawkes.interfaces import TestInterface as TI  # a "Test*" name would be collected
        from fawkes.testing import Harness

        from {name} import {camel}Plugin, {camel}Thread


        def test_counts_up_once_per_iteration() -> None:
            with Harness({camel}Plugin) as h:
                counter = h.open_reader(TI, "{name}")  # a typed reader the test keeps
                h.step(3)
                counter.read()
                assert counter.test_int == 3


        def test_step_comes_from_the_config_and_a_message_sets_the_count() -> None:
            with Harness({camel}Thread(), config={{"/{name}/step": 5}}) as h:
                counter = h.open_reader(TI, "{name}")
                h.step(2)
                counter.read()
                assert counter.test_int == 10
                h.send("TestInterface::{name}", TI.SetTestIntMessage(test_int=100))
                h.step()
                counter.read()
                assert counter.test_int == 105
        '''
    pyproject = f"""\
        [build-system]
        requires = ["setuptools>=68"]
        build-backend = "setuptools.build_meta"

        [project]
        name = "fawkes-plugin-{name.replace("_", "-")}"
        version = "0.1.0"
        description = "The {name} plugin for fawkes-py"
        requires-python = ">=3.11"
        dependencies = ["fawkes-py"]

        [project.optional-dependencies]
        test = ["pytest>=8"]

        # fawkes run -p {name} finds the plugin through this entry point once installed.
        [project.entry-points."fawkes.plugins"]
        {name} = "{name}:{camel}Plugin"

        [tool.setuptools.packages.find]
        where = ["src"]

        [tool.pytest.ini_options]
        testpaths = ["tests"]
        pythonpath = ["src"]
        filterwarnings = ["error"]
        """
    readme = f"""\
        # {name}

        A fawkes-py plugin. From this directory:

        ```sh
        python -m pytest                          # its tests (fawkes.testing)
        fawkes run --plugin-path src -p {name}    # run it without installing
        pip install -e . && fawkes run -p {name}  # or install it (entry point fawkes.plugins)
        fawkes bb show TestInterface::{name}      # in another terminal
        ```
        """
    files = {
        "pyproject.toml": pyproject,
        "README.md": readme,
        f"src/{name}/__init__.py": init,
        f"src/{name}/thread.py": thread,
        f"tests/test_{name}.py": test,
    }
    return {path: textwrap.dedent(text) for path, text in files.items()}


def write_plugin(name: str, directory: Path) -> Path:
    """Write the skeleton of plugin ``name`` into ``directory/name``; returns that path.

    Raises:
        ValueError: For a bad or taken name (see :func:`check_plugin_name`).
        FileExistsError: If ``directory/name`` exists already (nothing is overwritten).
    """
    check_plugin_name(name)
    root = directory / name
    root.mkdir(parents=True, exist_ok=False)
    for rel, text in plugin_files(name).items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return root


def _new(args: argparse.Namespace) -> int:
    directory = Path(args.dir).expanduser()
    if not directory.is_dir():
        return fail(f"--dir {args.dir}: no such directory", _PROG)
    try:
        root = write_plugin(args.name, directory)
    except ValueError as e:
        return fail(e, _PROG)
    except FileExistsError:
        return fail(f"{directory / args.name} exists already; nothing was written", _PROG)
    print(f"wrote plugin {args.name!r} to {root}/")
    print(f"  cd {root} && python -m pytest               # its tests")
    print(f"  fawkes run --plugin-path {root}/src -p {args.name}   # run it")
    return 0
