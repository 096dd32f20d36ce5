"""Host values in SQLite: durability, sharing one database between processes, bad files."""

from __future__ import annotations

import multiprocessing
import os
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from fawkes.config import Configuration
from fawkes.errors import ConfigError

SUBPROCESS_TIMEOUT_S = 30


def run_python(code: str) -> str:
    """Run ``code`` in a fresh interpreter and return its stdout (fails on a non-zero exit)."""
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_values_survive_a_new_configuration_on_the_same_file(tmp_path: Path) -> None:
    db = tmp_path / "host.db"
    with Configuration(db_path=db) as cfg:
        cfg.set_int("/a/int", -3)
        cfg.set_floats("/a/floats", [0.5, 1.0])
        cfg.set_string("/a/erased", "gone")
        cfg.erase("/a/erased")
        assert cfg.db_path == db
    with Configuration(db_path=db) as again:
        assert again.get_int("/a/int") == -3
        assert again.get_floats("/a/floats") == [0.5, 1.0]
        assert not again.exists("/a/erased")
        assert not again.is_default("/a/int")


def test_writes_are_committed_without_close(tmp_path: Path) -> None:
    db = tmp_path / "host.db"
    cfg = Configuration(db_path=db)
    try:
        cfg.set_uint("/committed", 7)
        # a plain sqlite reader sees the value while the configuration is still open
        with sqlite3.connect(db) as other:
            rows = other.execute("SELECT type FROM host_config WHERE path = '/committed'")
            assert rows.fetchall() == [("uint",)]
        other.close()
    finally:
        cfg.close()


def test_second_process_reads_value_and_first_reads_its_write(tmp_path: Path) -> None:
    db = tmp_path / "shared.db"
    with Configuration(db_path=db) as cfg:
        cfg.set_string("/shared/from_first", "hello")
        out = run_python(
            f"""
            from fawkes.config import Configuration
            with Configuration(db_path={str(db)!r}) as cfg:
                print(cfg.get_string("/shared/from_first"))
                cfg.set_ints("/shared/from_second", [1, -2])
            """
        )
        assert out.strip() == "hello"
        # the first process, still open, sees the other's committed write
        assert cfg.get_ints("/shared/from_second") == [1, -2]
        assert [e.path for e in cfg.search("/shared/")] == [
            "/shared/from_first",
            "/shared/from_second",
        ]
        cfg.set_bool("/shared/again", True)
        out = run_python(
            f"""
            from fawkes.config import Configuration
            with Configuration(db_path={str(db)!r}) as cfg:
                print(cfg.get_bool("/shared/again"), cfg.erase("/shared/from_first"))
            """
        )
        assert out.split() == ["True", "True"]
        assert not cfg.exists("/shared/from_first")


@pytest.mark.multiprocess
def test_two_processes_write_concurrently(tmp_path: Path) -> None:
    db = tmp_path / "busy.db"
    Configuration(db_path=db).close()
    writer = textwrap.dedent(
        f"""
        import sys
        from fawkes.config import Configuration
        name = sys.argv[1]
        with Configuration(db_path={str(db)!r}) as cfg:
            for i in range(150):
                cfg.set_uint(f"/{{name}}/{{i}}", i)
                cfg.get_uint(f"/{{name}}/{{i}}")
        """
    )
    procs = [
        subprocess.Popen([sys.executable, "-c", writer, name], stderr=subprocess.PIPE, text=True)
        for name in ("p1", "p2")
    ]
    for proc in procs:
        _, err = proc.communicate(timeout=SUBPROCESS_TIMEOUT_S)
        assert proc.returncode == 0, err
    with Configuration(db_path=db) as cfg:
        for name in ("p1", "p2"):
            entries = cfg.search(f"/{name}/")
            assert len(entries) == 150
            assert {e.value for e in entries} == set(range(150))


def test_corrupt_database_names_the_file(tmp_path: Path) -> None:
    db = tmp_path / "corrupt.db"
    db.write_bytes(b"this is not a sqlite database at all" * 200)
    with pytest.raises(ConfigError, match=str(db)):
        Configuration(db_path=db)


def test_database_path_that_is_a_directory(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=str(tmp_path)):
        Configuration(db_path=tmp_path)


def test_database_with_foreign_host_config_table(tmp_path: Path) -> None:
    db = tmp_path / "foreign.db"
    with sqlite3.connect(db) as conn:
        conn.execute("CREATE TABLE host_config (name TEXT)")
    conn.close()
    with pytest.raises(ConfigError, match=str(db)):
        Configuration(db_path=db)


def test_bad_stored_row_names_file_and_path(tmp_path: Path) -> None:
    db = tmp_path / "bad.db"
    Configuration(db_path=db).close()
    with sqlite3.connect(db) as conn:
        conn.execute(
            "INSERT INTO host_config (path, type, value, modified) VALUES ('/x', 'uint', '-1', 0)"
        )
    conn.close()
    with Configuration(db_path=db) as cfg:
        with pytest.raises(ConfigError, match="/x") as info:
            cfg.get_value("/x")
        assert str(db) in str(info.value)


def test_parent_directories_are_created(tmp_path: Path) -> None:
    db = tmp_path / "state" / "fawkes" / "config.db"
    with Configuration(db_path=db) as cfg:
        cfg.set_bool("/b", False)
    assert db.is_file()


def test_memory_database_is_private(tmp_path: Path) -> None:
    with Configuration() as one, Configuration(db_path=":memory:") as two:
        one.set_int("/a", 1)
        assert not two.exists("/a")
        assert one.db_path is None and two.db_path is None


def test_closed_configuration_raises_config_error() -> None:
    cfg = Configuration()
    cfg.close()
    cfg.close()  # idempotent
    with pytest.raises(ConfigError, match="closed"):
        cfg.get_int("/a", 0)
    with pytest.raises(ConfigError, match="closed"):
        cfg.set_int("/a", 1)


def _child_uses_inherited_configuration(cfg: Configuration) -> None:
    # runs in a forked child: the inherited Configuration must work with its own connection
    code = 0
    try:
        if cfg.get_uint("/fork/parent") != 1:
            code = 2
        cfg.set_uint("/fork/child", 2)
    except BaseException:
        code = 3
    os._exit(code)


def test_forked_child_gets_its_own_connection(tmp_path: Path) -> None:
    db = tmp_path / "fork.db"
    with Configuration(db_path=db) as cfg:
        cfg.set_uint("/fork/parent", 1)
        process = multiprocessing.get_context("fork").Process(
            target=_child_uses_inherited_configuration, args=(cfg,)
        )
        process.start()
        process.join(timeout=SUBPROCESS_TIMEOUT_S)
        assert process.exitcode == 0
        assert cfg.get_uint("/fork/child") == 2
        cfg.set_uint("/fork/after", 3)  # the parent's connection still works
    with Configuration(db_path=db) as again:
        assert [e.path for e in again.search("/fork/")] == [
            "/fork/after",
            "/fork/child",
            "/fork/parent",
        ]
