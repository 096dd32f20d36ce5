"""The shipped defaults directory, and thread safety of one Configuration."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from fawkes.config import Configuration, default_config_dir, default_db_path


def test_default_config_dir_holds_the_framework_defaults() -> None:
    directory = default_config_dir()
    assert (directory / "config.yaml").is_file()
    with Configuration(directory) as cfg:
        assert cfg.get_uint("/fawkes/mainapp/desired_loop_time") == 33333
        assert cfg.get_uint("/fawkes/mainapp/max_thread_time") == 66666
        assert cfg.get_bool("/fawkes/mainapp/enable_looptime_warnings") is True
        assert cfg.get_string("/fawkes/mainapp/executor") == "threaded"
        assert cfg.get_bool("/fawkes/network/enable") is True
        assert cfg.get_string("/fawkes/network/mode") == "peer"
        assert cfg.get_strings("/fawkes/network/listen") == ["local"]
        assert cfg.get_strings("/fawkes/network/connect") == []
        assert cfg.get_bool("/fawkes/network/multicast_scouting") is False
        assert cfg.get_string("/fawkes/fawkesnet/listen") == "127.0.0.1:1910"
        assert cfg.get_strings("/fawkes/logging/targets") == ["console", "cache"]
        assert cfg.get_strings("/fawkes/plugins/paths") == []
        assert cfg.get_string("/webview/host") == "127.0.0.1"
        assert cfg.get_uint("/webview/port") == 8088
        assert all(entry.is_default for entry in cfg.search())


def test_empty_configuration_has_none_of_the_shipped_defaults() -> None:
    with Configuration() as cfg:
        assert cfg.get_bool("/fawkes/network/enable", False) is False
        assert cfg.search("/fawkes/") == []


def test_default_db_path_follows_xdg_state_home(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path))
    assert default_db_path() == tmp_path / "fawkes" / "config.db"
    monkeypatch.delenv("XDG_STATE_HOME")
    assert default_db_path() == Path.home() / ".local" / "state" / "fawkes" / "config.db"


@pytest.mark.parametrize("on_disk", [False, True])
def test_threads_share_one_configuration(tmp_path: Path, on_disk: bool) -> None:
    db = tmp_path / "threads.db" if on_disk else None
    errors: list[BaseException] = []
    with Configuration(db_path=db) as cfg:

        def work(name: str) -> None:
            try:
                for i in range(100):
                    cfg.set_uint(f"/t/{name}/{i}", i)
                    assert cfg.get_uint(f"/t/{name}/{i}") == i
                    cfg.search(f"/t/{name}/")
            except BaseException as exc:  # reported to the test thread below
                errors.append(exc)

        threads = [threading.Thread(target=work, args=(f"w{n}",)) for n in range(4)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(timeout=30)
        assert not any(thread.is_alive() for thread in threads)
        assert errors == []
        assert len(cfg.search("/t/")) == 400
