"""Fixtures of the end-to-end CLI tests (helpers in ``_cli_support``)."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from _cli_support import Env, make_env


@pytest.fixture
def fenv(tmp_path: Path) -> Iterator[Env]:
    """A fresh environment for one test (instances stopped afterwards)."""
    e = make_env(tmp_path)
    yield e
    e.cleanup()
    shutil.rmtree(e.runtime, ignore_errors=True)


@pytest.fixture(scope="module")
def menv(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Env]:
    """An environment shared by the tests of one module."""
    e = make_env(tmp_path_factory.mktemp("cli"))
    yield e
    e.cleanup()
    shutil.rmtree(e.runtime, ignore_errors=True)
