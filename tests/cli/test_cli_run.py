"""End to end: the life of ``fawkes run`` — clean stop on signals, start-up failures, options."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time

import pytest
from _cli_support import Env, one_error_line, wait_until

pytestmark = pytest.mark.multiprocess


def _error_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if "error" in line.lower()]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_cleanly_and_finalizes_every_thread(fenv: Env, sig: int) -> None:
    inst = fenv.start("-p", "examples,marker")
    r = fenv.fawkes("plugin", "list", "--loaded", "--json")
    assert [p["name"] for p in json.loads(r.stdout)] == ["examples", "marker"]
    assert not list(fenv.marker_dir.iterdir())
    assert inst.stop(sig) == 0
    assert sorted(p.name for p in fenv.marker_dir.iterdir()) == [
        "MarkerAct.finalized",
        "MarkerSense.finalized",
    ]
    log = inst.log_text()
    assert "Traceback" not in log
    assert "instance robot stopping" in log
    assert not inst.socket.exists()
    line = one_error_line(fenv.fawkes("plugin", "list"))
    assert "no fawkes instance is running" in line


def test_ctrl_c_while_tools_are_connected(fenv: Env) -> None:
    inst = fenv.start("-p", "examples")
    watch = fenv.popen("bb", "watch", "TestInterface::Example")
    follow = fenv.popen("log", "-f")
    try:
        assert watch.stdout is not None and "test_uint=" in watch.stdout.readline()
        assert follow.stdout is not None and "INFO" in follow.stdout.readline()  # connected
        assert inst.stop(signal.SIGINT) == 0
        _out, werr = watch.communicate(timeout=30)
        _out, ferr = follow.communicate(timeout=30)
    finally:
        for p in (watch, follow):
            if p.poll() is None:
                p.kill()
                p.communicate(timeout=10)
    # one rule for the streaming tools: ended by the instance → status 1 and one line why
    for code, err in ((watch.returncode, werr), (follow.returncode, ferr)):
        assert code == 1
        assert one_error_line_text(err).endswith("the instance is stopping"), err
        assert "Traceback" not in err
    assert "Traceback" not in inst.log_text()


def one_error_line_text(err: str) -> str:
    """The only ``fawkes: error:`` line of a tool's stderr."""
    [line] = [x for x in err.splitlines() if x.startswith("fawkes: error: ")]
    return line


@pytest.mark.parametrize(
    ("plugins", "needles"),
    [
        ("marker,broken", ["cannot load plugin 'broken'", "SyntaxError"]),
        ("marker,nosuch", ["cannot load plugin 'nosuch'", "unknown plugin"]),
    ],
)
def test_plugin_failing_at_start(fenv: Env, plugins: str, needles: list[str]) -> None:
    inst = fenv.start("-p", plugins, wait=False)
    assert inst.proc.wait(60) == 1
    errors = _error_lines(inst.stderr.read_text())
    assert len(errors) == 1, inst.log_text()
    assert errors[0].startswith("fawkes run: error: ")
    for needle in needles:
        assert needle in errors[0]
    assert "Traceback" not in inst.log_text()
    # what was loaded before is unloaded and finalised again; no socket is left behind
    assert (fenv.marker_dir / "MarkerSense.finalized").exists()
    assert not inst.socket.exists()


def test_yaml_error_in_the_config_dir(fenv: Env) -> None:
    (fenv.config_dir / "conf.d").mkdir()
    (fenv.config_dir / "conf.d" / "bad.yaml").write_text("fawkes:\n  x: [1, 2\n")
    line = one_error_line(
        fenv.fawkes("run", "--config-dir", str(fenv.config_dir), "--config-db", str(fenv.db))
    )
    assert "bad.yaml" in line and "YAML" in line


def test_yaml_error_while_an_instance_runs(fenv: Env) -> None:
    inst = fenv.start("-p", "marker")
    bad = fenv.root / "badcfg"
    bad.mkdir()
    (bad / "config.yaml").write_text("a: : b\n")
    line = one_error_line(
        fenv.fawkes("run", "--name", "b", "--config-dir", str(bad), "--config-db", str(fenv.db))
    )
    assert "config.yaml" in line
    assert inst.proc.poll() is None
    r = fenv.fawkes("plugin", "list", "--loaded", "--json")
    assert [p["name"] for p in json.loads(r.stdout)] == ["marker"]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--config-dir", "/nonexistent/cfg"], "--config-dir /nonexistent/cfg"),
        (["--name", "a/b"], "invalid instance name 'a/b'"),
        (["--executor", "fast"], "invalid choice"),
    ],
)
def test_bad_run_options(fenv: Env, args: list[str], needle: str) -> None:
    full = ["run", "--config-db", str(fenv.db)]
    if "--config-dir" not in args:
        full += ["--config-dir", str(fenv.config_dir)]
    line = one_error_line(fenv.fawkes(*full, *args))
    assert needle in line


def test_name_from_config_and_inline_executor(fenv: Env) -> None:
    (fenv.config_dir / "conf.d").mkdir()
    (fenv.config_dir / "conf.d" / "name.yaml").write_text("fawkes:\n  instance_name: fromcfg\n")
    inst = fenv.start("--executor", "inline", "-p", "examples", name="fromcfg", pass_name=False)
    assert inst.socket.name == "fromcfg.sock"
    r = fenv.fawkes("stats", "--json", "--name", "fromcfg")
    s = json.loads(r.stdout)
    assert s["instance"] == "fromcfg" and s["mainloop"]["executor"] == "inline"
    r = fenv.fawkes("bb", "send", "TestInterface::Example", "SetTestInt", "test_int=7")
    assert r.returncode == 0, r.stderr

    def shown() -> bool:
        out = fenv.fawkes("bb", "show", "TestInterface::Example", "--json").stdout
        return {f["name"]: f["value"] for f in json.loads(out)["fields"]}["test_int"] == 7

    assert wait_until(shown)
    assert inst.stop() == 0


def test_plugins_from_the_config(fenv: Env) -> None:
    (fenv.config_dir / "conf.d").mkdir()
    (fenv.config_dir / "conf.d" / "p.yaml").write_text(
        "fawkes:\n  mainapp:\n    plugins: [marker]\n"
    )
    inst = fenv.start("-p", "examples")
    r = fenv.fawkes("stats", "--json")  # the loaded plugins in load order
    assert [p["name"] for p in json.loads(r.stdout)["plugins"]["loaded"]] == ["marker", "examples"]
    assert inst.stop() == 0


def test_unusable_plugin_list_in_the_config(fenv: Env) -> None:
    (fenv.config_dir / "conf.d").mkdir()
    (fenv.config_dir / "conf.d" / "p.yaml").write_text("fawkes:\n  mainapp:\n    plugins: 5\n")
    inst = fenv.start(wait=False)
    assert inst.proc.wait(60) == 1
    errors = _error_lines(inst.stderr.read_text())
    assert len(errors) == 1 and "/fawkes/mainapp/plugins" in errors[0], inst.log_text()
    assert "Traceback" not in inst.log_text()


def test_reload_picks_up_an_edited_plugin(fenv: Env) -> None:
    source = (fenv.plugin_dir / "marker.py").read_text()
    fenv.env["WATCHFILES_FORCE_POLLING"] = "1"
    inst = fenv.start("--reload", "-p", "marker")

    def description() -> str:
        r = fenv.fawkes("plugin", "list", "--json")
        return str({p["name"]: p for p in json.loads(r.stdout)}["marker"]["description"])

    assert description().startswith("test: writes a marker")
    time.sleep(1.0)  # let the watch settle before the edit
    (fenv.plugin_dir / "marker.py").write_text(
        source.replace("test: writes a marker", "edited: writes a marker")
    )
    assert wait_until(lambda: description().startswith("edited:"), timeout=30.0, interval=0.5)
    r = fenv.fawkes("plugin", "list", "--loaded", "--json")
    assert [p["name"] for p in json.loads(r.stdout)] == ["marker"]
    assert (fenv.marker_dir / "MarkerSense.finalized").exists()  # the old threads went
    assert inst.stop() == 0
    assert "Traceback" not in inst.log_text()


def test_run_with_the_shipped_defaults(fenv: Env) -> None:
    """``make run``: the shipped config dir and the default host database.

    The network is turned off by a host value in the default database (the one
    ``fawkes run`` picks without ``--config-db``) turns it off.
    """
    from fawkes.config import Configuration

    db = fenv.root / "state" / "fawkes" / "config.db"
    with Configuration(db_path=db) as cfg:
        cfg.set_bool("/fawkes/network/enable", False)
    proc = subprocess.Popen(
        [sys.executable, "-m", "fawkes.cli.main", "run", "-p", "examples", "--name", "shipped"],
        env=fenv.env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        stdin=subprocess.DEVNULL,
    )
    try:
        sock = fenv.runtime / "fawkes" / "shipped.sock"
        assert wait_until(lambda: sock.exists() and proc.poll() is None, timeout=30.0)
        r = fenv.fawkes("bb", "list", "--json")
        assert "TestInterface::Example" in [i["uid"] for i in json.loads(r.stdout)]
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    with Configuration(db_path=db) as cfg:  # it was the database the instance used
        assert cfg.get_bool("/fawkes/network/enable") is False


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_tools_against_an_instance_over_the_network(fenv: Env) -> None:
    """``-r HOST:PORT``: the same operations through the Zenoh hub (loopback only)."""
    port = _free_port()
    (fenv.config_dir / "conf.d").mkdir()
    (fenv.config_dir / "conf.d" / "net.yaml").write_text(
        "fawkes:\n  network:\n    enable: true\n    mode: peer\n"
        f'    listen: ["tcp/127.0.0.1:{port}"]\n    connect: []\n'
        "    multicast_scouting: false\n"
    )
    inst = fenv.start("-p", "examples", name="netbot")
    remote = ["-r", f"127.0.0.1:{port}"]
    no_local = {**fenv.env, "XDG_RUNTIME_DIR": str(fenv.root)}  # no socket to fall back on
    r = fenv.fawkes("plugin", "list", "--loaded", "--json", *remote, env=no_local)
    assert r.returncode == 0, r.stderr
    assert [p["name"] for p in json.loads(r.stdout)] == ["examples"]
    r = fenv.fawkes(
        "bb", "send", "TestInterface::Example", "SetTestInt", "test_int=11", *remote, env=no_local
    )
    assert r.returncode == 0, r.stderr

    def shown() -> bool:
        out = fenv.fawkes(
            "bb",
            "show",
            "TestInterface::Example",
            "--json",
            "-r",
            f"127.0.0.1:{port}/netbot",
            env=no_local,
        ).stdout
        return {f["name"]: f["value"] for f in json.loads(out)["fields"]}["test_int"] == 11

    assert wait_until(shown)
    r = fenv.fawkes("bb", "watch", "TestInterface::Example", "--count", "2", *remote, env=no_local)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 2, r.stderr
    line = one_error_line(fenv.fawkes("stats", "-r", f"127.0.0.1:{port}/other", env=no_local))
    assert "no fawkes instance named 'other'" in line and "netbot" in line
    assert inst.stop() == 0
    assert "Traceback" not in inst.log_text()
