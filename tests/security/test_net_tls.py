"""Mutual TLS: the recipe in docs/security.md, run as written, and connected with.

Issue 10 item 2 (b): remote control over TCP only with credentials; a TLS setup a user can
copy. The test runs the documented ``openssl`` block in a temporary directory, serves an
instance on a ``tls/`` endpoint with the documented keys and connects with the documented
client file: control works with a client certificate and the connection is refused without.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from _netsec import app_with, free_port, private_runtime_dir  # noqa: F401

from fawkes.core import Thread
from fawkes.errors import NetworkError
from fawkes.net import RemoteBlackBoard, ZenohControlClient
from fawkes.plugin import Plugin

pytestmark = pytest.mark.multiprocess

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "security.md"


class TlsPlugin(Plugin):
    description = "a plugin loaded over mutual TLS"

    def threads(self) -> list[Thread]:
        return []


def _block(marker: str, lang: str) -> str:
    text = DOC.read_text(encoding="utf-8")
    m = re.search(rf"<!-- {marker} -->\n```{lang}\n(.*?)```", text, flags=re.S)
    assert m, f"no {lang} block after <!-- {marker} --> in {DOC}"
    return m.group(1)


@pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl is not installed")
def test_the_documented_mutual_tls_setup_works(tmp_path: Path) -> None:
    r = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", _block("tls-recipe", "bash")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=50,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    for f in ("ca.pem", "robot1.pem", "robot1-key.pem", "operator.pem", "operator-key.pem"):
        assert (tmp_path / f).is_file(), f
    assert oct((tmp_path / "operator-key.pem").stat().st_mode & 0o777) == "0o600"
    client = _block("tls-client", "json5")
    for f in ("ca.pem", "operator.pem", "operator-key.pem"):
        client = client.replace(f'"{f}"', f'"{tmp_path / f}"')
    client_file = tmp_path / "zenoh-tls.json5"
    client_file.write_text(client)
    no_cert = tmp_path / "no-cert.json5"
    no_cert.write_text(
        f'{{transport: {{link: {{tls: {{root_ca_certificate: "{tmp_path / "ca.pem"}"}}}}}}}}'
    )

    port = free_port()
    ep = f"tls/127.0.0.1:{port}"
    tls = "/fawkes/network/auth/tls"
    app = app_with(
        "tlsbot",
        ["local", ep],
        **{
            f"{tls}/root_ca_certificate": str(tmp_path / "ca.pem"),
            f"{tls}/listen_certificate": str(tmp_path / "robot1.pem"),
            f"{tls}/listen_private_key": str(tmp_path / "robot1-key.pem"),
        },
    )
    app.plugin_manager.register("tlsplugin", TlsPlugin)
    try:
        assert app.network is not None and app.network.settings.authenticated
        with ZenohControlClient(ep, "tlsbot", timeout=5.0, zenoh_config_file=client_file) as c:
            assert "tlsplugin" in c.call("plugin.load", names="tlsplugin")["loaded"]
        assert app.plugin_manager.is_loaded("tlsplugin")
        with RemoteBlackBoard(ep, "tlsbot", timeout=3.0, zenoh_config_file=client_file) as bb:
            assert bb.is_alive()
        with pytest.raises(NetworkError, match="cannot open connection") as info:
            ZenohControlClient(ep, "tlsbot", timeout=2.0, zenoh_config_file=no_cert)
        assert ".rs:" not in str(info.value)  # no client certificate: refused by the robot
        with pytest.raises(NetworkError):  # plain TCP on a TLS port: no session
            ZenohControlClient(f"tcp/127.0.0.1:{port}", "tlsbot", timeout=2.0)
        # The documented CLI use: FAWKES_ZENOH_CONFIG and -r tls/HOST:PORT/NAME.
        env = dict(os.environ, PYTHONPATH=str(REPO / "src"), FAWKES_ZENOH_CONFIG=str(client_file))
        r = subprocess.run(
            [
                sys.executable,
                "-m",
                "fawkes.cli.main",
                "plugin",
                "unload",
                "tlsplugin",
                "-r",
                f"tls/localhost:{port}/tlsbot",
            ],
            capture_output=True,
            text=True,
            timeout=40,
            env=env,
            check=False,
        )
        assert r.returncode == 0, r.stderr
        assert not app.plugin_manager.is_loaded("tlsplugin")
    finally:
        app.stop()
