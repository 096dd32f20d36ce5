"""Where the tests find the Fawkes corpus, and the one way they skip when it is absent.

The C++ interface XML (``fawkes-interfaces``) and the recorded C++ conversations
(``fawkes-wire``) are not part of the repository: they live in ``shared/`` beside it
(``<repo>/../shared``), or wherever :data:`SHARED_ENV` points. A plain clone without them
passes the suite: every test that needs them is skipped with :data:`MISSING` as its reason
(one reason, so the summary groups them in one line).

The ``tests`` directory is on ``sys.path`` (its ``conftest.py`` is outside any package), so
every test module imports this one as ``_shared``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

#: Environment variable naming the directory that holds ``fawkes-interfaces`` and
#: ``fawkes-wire`` (default: ``shared`` beside the repository).
SHARED_ENV = "FAWKES_SHARED_DIR"

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ[SHARED_ENV]) if os.environ.get(SHARED_ENV) else REPO / ".." / "shared"
#: The C++ interface XML files (69 real Fawkes interfaces).
INTERFACES = SHARED / "fawkes-interfaces"
#: The recorded C++ Fawkes network conversations.
WIRE = SHARED / "fawkes-wire"

#: Why a test that needs the corpus is skipped (one reason for all of them).
MISSING = (
    f"the Fawkes corpus is absent ({INTERFACES}, {WIRE}): it lives in shared/ beside the "
    f"repository, or set {SHARED_ENV} to the directory holding it"
)
MISSING_INTERFACES = MISSING
MISSING_WIRE = MISSING


def have_interfaces() -> bool:
    """True if the interface corpus is there."""
    return (INTERFACES / "TestInterface.xml").is_file()


def have_wire() -> bool:
    """True if the recorded conversations (and the interface corpus they need) are there."""
    return WIRE.is_dir() and have_interfaces()


def require_interfaces() -> None:
    """Skip the caller — a test, a fixture, or a module at import — without the corpus."""
    if not have_interfaces():
        pytest.skip(MISSING_INTERFACES, allow_module_level=True)


def require_wire() -> None:
    """Skip the caller — a test, a fixture, or a module at import — without the recordings."""
    if not have_wire():
        pytest.skip(MISSING_WIRE, allow_module_level=True)


#: Mark of a test that reads the interface corpus.
needs_interfaces = pytest.mark.skipif(not have_interfaces(), reason=MISSING_INTERFACES)


def corpus_params(paths: list[Path]) -> list[Any]:
    """``pytest.param`` per corpus file (id: the type name) for ``parametrize``/fixtures.

    Without the corpus it is one parameter marked :data:`needs_interfaces`, so the test is
    reported as one skip with the clear reason instead of pytest's "empty parameter set".
    """
    if have_interfaces():
        return [pytest.param(p, id=p.stem) for p in paths]
    return [pytest.param(None, id="corpus-absent", marks=needs_interfaces)]
