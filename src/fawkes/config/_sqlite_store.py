"""The host layer: values stored in a SQLite database (one row per path).

Every write is its own committed transaction (autocommit), the database of a file runs in WAL
mode with ``synchronous=FULL`` (a committed write survives a crash) and a busy timeout, so
several processes can share one file. Values are stored as JSON text next to their type name;
a row that does not decode to its type is reported as a :class:`ConfigError`.

Not thread-safe by itself: :class:`~fawkes.config.Configuration` holds one lock around it.
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
import weakref
from pathlib import Path

from fawkes.config.locations import default_db_path
from fawkes.config.values import TypedValue, make_value
from fawkes.errors import ConfigError, ConfigTypeMismatchError

__all__ = ["HostStore"]

_BUSY_TIMEOUT_S = 10.0

_SCHEMA = """
CREATE TABLE IF NOT EXISTS host_config (
    path TEXT PRIMARY KEY NOT NULL,
    type TEXT NOT NULL,
    value TEXT NOT NULL,
    modified REAL NOT NULL
)
"""


_INHERITED: list[sqlite3.Connection] = []
"""Connections a forked child inherited; kept alive and never closed in the child."""


#: Mode of directories the store creates and of the default state directory.
DIR_MODE = 0o700
#: Mode of the database file and its ``-wal``/``-shm`` companions.
FILE_MODE = 0o600


def _make_dirs(directory: Path) -> None:
    """Create ``directory`` and missing parents, each new one ``DIR_MODE`` (umask aside)."""
    missing: list[Path] = []
    d = directory
    while not d.exists():
        missing.append(d)
        if d.parent == d:
            break
        d = d.parent
    for d in reversed(missing):
        try:
            d.mkdir(mode=DIR_MODE)
        except FileExistsError:  # another process was faster
            continue
        os.chmod(d, DIR_MODE)  # the umask may have taken bits away; never adds any


def _tighten(path: Path, mode: int) -> None:
    """Take group and other permissions away from ``path`` if it has any and is ours."""
    try:
        st = path.stat()
    except FileNotFoundError:
        return
    if st.st_mode & 0o077 and st.st_uid == os.getuid():
        os.chmod(path, st.st_mode & mode & 0o7777)


def _private_files(db: Path) -> None:
    """Make the database file private before SQLite opens it (SPEC §24, issue 10 item 14).

    Host values can name plugin paths whose code runs at the next start, so no other user
    may read or write them: missing directories are created ``0700``, the database is
    created ``0600`` (SQLite gives its ``-wal``/``-shm`` files the database's mode), and an
    existing database, its companions and the default state directory lose any group or
    other permission. A directory given explicitly (``--config-db /some/dir/x.db``) that
    exists already is the user's choice and is left as it is.
    """
    _make_dirs(db.parent)
    if db.parent.resolve() == default_db_path().parent.resolve():
        _tighten(db.parent, DIR_MODE)
    try:
        os.close(os.open(db, os.O_WRONLY | os.O_CREAT | os.O_EXCL, FILE_MODE))
    except FileExistsError:  # SQLite opens it (or reports it as not a database)
        pass
    for f in (db, db.with_name(db.name + "-wal"), db.with_name(db.name + "-shm")):
        _tighten(f, FILE_MODE)


def _encode(value: TypedValue) -> str:
    raw = list(value.value) if isinstance(value.value, tuple) else value.value
    return json.dumps(raw, ensure_ascii=False)


class HostStore:
    """Host values in SQLite; ``db_path`` None keeps them in memory (``:memory:``)."""

    def __init__(self, db_path: str | os.PathLike[str] | None) -> None:
        location = None if db_path is None else os.fspath(db_path)
        self.path: Path | None = None if location in (None, ":memory:") else Path(str(location))
        self.name = ":memory:" if self.path is None else str(self.path)
        if self.path is not None:
            try:
                _private_files(self.path)
            except OSError as exc:
                raise ConfigError(f"cannot open config database {self.name}: {exc}") from exc
        conn = self._open()
        self._conn: sqlite3.Connection | None = conn
        self._pid = os.getpid()
        self._finalizer = weakref.finalize(self, conn.close)

    def _open(self) -> sqlite3.Connection:
        try:
            conn = sqlite3.connect(
                self.name,
                timeout=_BUSY_TIMEOUT_S,
                isolation_level=None,
                check_same_thread=False,
            )
        except sqlite3.Error as exc:
            raise ConfigError(f"cannot open config database {self.name}: {exc}") from exc
        try:
            conn.execute(f"PRAGMA busy_timeout = {int(_BUSY_TIMEOUT_S * 1000)}")
            if self.path is not None:
                conn.execute("PRAGMA journal_mode = WAL")
                conn.execute("PRAGMA synchronous = FULL")
            conn.execute(_SCHEMA)
            conn.execute("SELECT path, type, value, modified FROM host_config LIMIT 1").fetchall()
        except sqlite3.Error as exc:
            conn.close()
            raise ConfigError(f"config database {self.name} is not usable: {exc}") from exc
        return conn

    # ---------------------------------------------------------------- helpers

    def _connection(self) -> sqlite3.Connection:
        if self._conn is None:
            raise ConfigError(f"config database {self.name} is closed")
        if self._pid != os.getpid():
            self._reopen_after_fork()
            assert self._conn is not None
        return self._conn

    def _reopen_after_fork(self) -> None:
        """Give a forked child its own connection (SQLite connections must not cross fork).

        The inherited connection is kept but never used or closed here: closing it could
        checkpoint or remove the WAL files the parent still uses. An in-memory database is
        private to the child's copy of the memory anyway and stays in use.
        """
        if self.path is not None and self._conn is not None:
            _INHERITED.append(self._conn)
            self._finalizer.detach()
            conn = self._open()
            self._conn = conn
            self._finalizer = weakref.finalize(self, conn.close)
        self._pid = os.getpid()

    def _failed(self, exc: sqlite3.Error, what: str, path: str | None) -> ConfigError:
        return ConfigError(f"config database {self.name}: cannot {what}: {exc}", path=path)

    def _decode(self, path: str, type_name: str, text: str) -> TypedValue:
        try:
            return make_value(path, type_name, json.loads(text))
        except (ValueError, ConfigTypeMismatchError) as exc:
            raise ConfigError(
                f"config database {self.name}: bad stored value {text!r} of type "
                f"{type_name!r} at {path}: {exc}",
                path=path,
            ) from exc

    # ---------------------------------------------------------------- operations

    def get(self, path: str) -> TypedValue | None:
        """The host value at ``path``, or None."""
        try:
            row = (
                self._connection()
                .execute("SELECT type, value FROM host_config WHERE path = ?", (path,))
                .fetchone()
            )
        except sqlite3.Error as exc:
            raise self._failed(exc, f"read {path}", path) from exc
        return None if row is None else self._decode(path, row[0], row[1])

    def put(self, path: str, value: TypedValue) -> None:
        """Store (and commit) the host value at ``path``."""
        try:
            self._connection().execute(
                "INSERT INTO host_config (path, type, value, modified) VALUES (?, ?, ?, ?) "
                "ON CONFLICT (path) DO UPDATE SET type = excluded.type, "
                "value = excluded.value, modified = excluded.modified",
                (path, value.type, _encode(value), time.time()),
            )
        except sqlite3.Error as exc:
            raise self._failed(exc, f"write {path}", path) from exc

    def delete(self, path: str) -> bool:
        """Remove (and commit) the host value at ``path``; True if there was one."""
        try:
            cursor = self._connection().execute("DELETE FROM host_config WHERE path = ?", (path,))
        except sqlite3.Error as exc:
            raise self._failed(exc, f"erase {path}", path) from exc
        return cursor.rowcount > 0

    def items(self, prefix: str) -> list[tuple[str, TypedValue]]:
        """The host values whose path starts with ``prefix`` (any order)."""
        try:
            rows = (
                self._connection()
                .execute(
                    "SELECT path, type, value FROM host_config WHERE substr(path, 1, ?) = ?",
                    (len(prefix), prefix),
                )
                .fetchall()
            )
        except sqlite3.Error as exc:
            raise self._failed(exc, f"search {prefix!r}", None) from exc
        return [(path, self._decode(path, type_name, text)) for path, type_name, text in rows]

    def close(self) -> None:
        """Close the connection (idempotent)."""
        if self._conn is not None:
            self._conn = None
            self._finalizer()
