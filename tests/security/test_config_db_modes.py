"""The host database is private to its user (issue 10 item 14, SPEC §24).

``config.db`` was created 0644 in a 0755 directory: any local user could read the host
values, and the values name plugin paths whose code runs at the next start. Now the state
directory is 0700 and the database (with its WAL files) 0600, also when they existed with
looser modes, and whatever the umask.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pytest

from fawkes.config import Configuration, default_db_path


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.fixture
def state(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A private ``XDG_STATE_HOME``; returns the default state directory inside it."""
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "xdg-state"))
    return default_db_path().parent


@pytest.fixture(params=[0o022, 0o000], ids=["umask-022", "umask-000"])
def umask(request: pytest.FixtureRequest) -> Iterator[int]:
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def test_a_new_default_database_is_0600_in_a_0700_directory(state: Path, umask: int) -> None:
    with Configuration(db_path=default_db_path()) as config:
        config.set_value("/x", 1)  # a write: the WAL files exist now
        db = default_db_path()
        assert _mode(state) == 0o700
        assert _mode(state.parent) == 0o700  # created by us as well
        assert _mode(db) == 0o600
        for companion in (db.with_name("config.db-wal"), db.with_name("config.db-shm")):
            if companion.exists():
                assert _mode(companion) == 0o600, companion


def test_existing_loose_modes_are_tightened_at_open(state: Path) -> None:
    with Configuration(db_path=default_db_path()) as config:
        config.set_value("/x", 1)
    db = default_db_path()
    os.chmod(state, 0o755)
    os.chmod(db, 0o644)
    wal = db.with_name("config.db-wal")
    wal.write_bytes(b"")  # a leftover companion with a loose mode
    os.chmod(wal, 0o666)
    with Configuration(db_path=db) as config:
        assert config.get_value("/x") == 1
        assert _mode(state) == 0o700
        assert _mode(db) == 0o600
        if wal.exists():
            assert _mode(wal) == 0o600


def test_an_explicit_database_is_0600_and_its_existing_directory_is_left_alone(
    tmp_path: Path, state: Path
) -> None:
    shared = tmp_path / "project"
    shared.mkdir()
    os.chmod(shared, 0o755)
    db = shared / "robot.db"
    with Configuration(db_path=db) as config:
        config.set_value("/x", "y")
    assert _mode(db) == 0o600
    assert _mode(shared) == 0o755  # the user's directory, not ours to change


def test_missing_directories_of_an_explicit_database_are_created_0700(tmp_path: Path) -> None:
    db = tmp_path / "a" / "b" / "host.db"
    with Configuration(db_path=db):
        pass
    assert _mode(tmp_path / "a") == 0o700
    assert _mode(tmp_path / "a" / "b") == 0o700
    assert _mode(db) == 0o600
