"""``fawkes run --plugin-path``, ``--set``, ``-f LAUNCH.yaml`` and the default instance name.

Issue 17 items 11 and 16: the README's plugin example must work literally (a plugin in the
current directory, no persistent config change, a second instance next to the demo), and a
deployment is one file.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest
from _cli_support import Env, one_error_line, wait_until

from fawkes.config import Configuration
from fawkes.control import host_name

pytestmark = pytest.mark.multiprocess

COUNTER = textwrap.dedent(
    """\
    from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, WakeupHook
    from fawkes.core import Thread
    from fawkes.interfaces import TestInterface
    from fawkes.plugin import Plugin

    class CounterThread(Thread, BlockedTimingAspect, BlackBoardAspect):
        wakeup_hook = WakeupHook.THINK

        def init(self) -> None:
            self.iface = self.blackboard.open_for_writing(TestInterface, "Counter")

        def loop(self) -> None:
            self.iface.test_int += 1
            self.iface.write()

    class CounterPlugin(Plugin):
        def threads(self) -> list[Thread]:
            return [CounterThread()]
    """
)


def _host_values(db: Path) -> dict[str, object]:
    if not db.exists():
        return {}
    with Configuration(db_path=db) as cfg:
        return {e.path: e.value for e in cfg.search("")}


def _counter(fenv: Env, name: str) -> int:
    r = fenv.fawkes("bb", "show", "TestInterface::Counter", "--json", "--name", name)
    if r.returncode != 0:
        return -1
    return int({f["name"]: f["value"] for f in json.loads(r.stdout)["fields"]}["test_int"])


def test_plugin_path_loads_a_plugin_from_a_directory_without_storing_it(
    fenv: Env, tmp_path: Path
) -> None:
    here = tmp_path / "mine"
    here.mkdir()
    (here / "counter.py").write_text(COUNTER)
    fenv.start("--plugin-path", str(here), "-p", "counter", "--reload")
    assert wait_until(lambda: _counter(fenv, "robot") > 0)
    assert "/fawkes/plugins/paths" not in _host_values(fenv.db)


def test_a_taken_default_name_becomes_name_2_and_an_explicit_one_is_an_error(
    fenv: Env,
) -> None:
    first = fenv.start(name=host_name(), pass_name=False)
    second = fenv.start(name=f"{host_name()}-2", pass_name=False)
    assert f"this one is '{host_name()}-2'" in second.stdout.read_text()
    assert second.proc.poll() is None and first.proc.poll() is None
    line = one_error_line(
        fenv.fawkes(
            "run",
            "--name",
            host_name(),
            "--config-dir",
            str(fenv.config_dir),
            "--config-db",
            str(fenv.db),
        )
    )
    assert f"an instance named {host_name()!r} is already running" in line
    assert "--name OTHER" in line


def test_set_gives_values_for_this_run_only(fenv: Env) -> None:
    fenv.start(
        "--set", "/test/speed=2", "--set", "/fawkes/mainapp/desired_loop_time=25000",
        "--set", "/test/words=[a, b]",
    )  # fmt: skip
    speed = json.loads(fenv.fawkes("config", "get", "/test/speed", "--json").stdout)
    assert (speed["value"], speed["type"], speed["is_default"]) == (2, "uint", True)
    loop = json.loads(
        fenv.fawkes("config", "get", "/fawkes/mainapp/desired_loop_time", "--json").stdout
    )
    assert (loop["value"], loop["is_default"]) == (25000, True)
    words = json.loads(fenv.fawkes("config", "get", "/test/words", "--json").stdout)
    assert words["value"] == ["a", "b"]
    assert _host_values(fenv.db) == {}  # nothing persisted


def test_set_errors_are_one_line(fenv: Env) -> None:
    base = ["run", "--config-dir", str(fenv.config_dir), "--config-db", str(fenv.db)]
    line = one_error_line(fenv.fawkes(*base, "--set", "test/x=1"))
    assert "--set 'test/x=1': expected /PATH=VALUE" in line
    line = one_error_line(fenv.fawkes(*base, "--set", "/fawkes/mainapp/desired_loop_time=abc"))
    assert "--set /fawkes/mainapp/desired_loop_time=abc" in line and "uint" in line
    line = one_error_line(fenv.fawkes(*base, "--set", "/fawkes/mainapp/executor=bogus"))
    assert "/fawkes/mainapp/executor" in line and "unknown executor" in line


def test_a_host_value_hiding_a_set_value_is_named(fenv: Env) -> None:
    with Configuration(db_path=fenv.db) as cfg:
        cfg.set_uint("/test/speed", 9)
    fenv.start("--set", "/test/speed=2")
    inst = fenv.instances[-1]
    assert "the host value of /test/speed" in inst.stderr.read_text()
    assert "fawkes config reset /test/speed" in inst.stderr.read_text()


def test_launch_file(fenv: Env, tmp_path: Path) -> None:
    deploy = tmp_path / "deploy"
    (deploy / "plugins").mkdir(parents=True)
    (deploy / "plugins" / "counter.py").write_text(COUNTER)
    (deploy / "robot.yaml").write_text(
        textwrap.dedent(
            """\
            # one robot
            name: launched
            plugin_paths: [plugins]
            plugins: counter, examples
            config:
              test:
                speed: 1.5
              /fawkes/mainapp/desired_loop_time: 25000
            """
        )
    )
    inst = fenv.start("-f", str(deploy / "robot.yaml"), name="launched", pass_name=False)
    assert inst.socket.name == "launched.sock"
    stats = json.loads(fenv.fawkes("stats", "--json").stdout)
    assert [p["name"] for p in stats["plugins"]["loaded"]] == ["counter", "examples"]
    speed = json.loads(fenv.fawkes("config", "get", "/test/speed", "--json").stdout)
    assert (speed["value"], speed["is_default"]) == (1.5, True)
    assert wait_until(lambda: _counter(fenv, "launched") > 0)
    assert _host_values(fenv.db) == {}


def _launch_error(fenv: Env, tmp_path: Path, text: str) -> str:
    launch = tmp_path / "bad.yaml"
    launch.write_text(text)
    return one_error_line(
        fenv.fawkes(
            "run",
            "-f",
            str(launch),
            "--config-dir",
            str(fenv.config_dir),
            "--config-db",
            str(fenv.db),
        )
    )


def test_launch_file_errors_name_file_and_line(fenv: Env, tmp_path: Path) -> None:
    bad = str(tmp_path / "bad.yaml")
    line = _launch_error(fenv, tmp_path, "name: x\nisolated: [../evil]\n")
    assert f"{bad}:2" in line and "'../evil' is not a plugin name" in line
    line = _launch_error(fenv, tmp_path, "name: x\nplugin: [sim]\n")
    assert f"{bad}:2: unknown key 'plugin'" in line
    line = _launch_error(fenv, tmp_path, "config:\n  fawkes:\n    mainapp:\n      executor: 5\n")
    assert f"{bad}:4" in line and "/fawkes/mainapp/executor" in line
    line = _launch_error(fenv, tmp_path, "plugins: [[a]]\n")
    assert f"{bad}:1" in line and "plugins" in line
    line = one_error_line(
        fenv.fawkes("run", "-f", str(tmp_path / "none.yaml"), "--config-db", str(fenv.db))
    )
    assert "none.yaml: no such file" in line
