"""``bbsync``: mirror chosen interfaces between fawkes instances (SPEC §15).

For each peer of ``/fawkes/bbsync/peers/<peer>/...`` (see :mod:`.config` and
``docs/network.md``) one :class:`BBSyncThread` keeps the peer's ``reading`` interfaces
mirrored here (a local writer) and this instance's ``writing`` interfaces mirrored there (a
remote writer), forwards messages sent to a mirror to the original writer, keeps the original
timestamps, and writes ``HeartbeatInterface::bbsync/<peer>`` here (alive while the peer is
connected) and ``HeartbeatInterface::bbsync/<this instance>`` on the peer. A peer that goes
away is retried until it comes back. The transport is Zenoh (:class:`~fawkes.net.RemoteBlackBoard`)
or, for C++ Fawkes peers, the Fawkes protocol (``transport: fawkes``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.core.thread import Thread
from fawkes.errors import ConfigError
from fawkes.plugin import Plugin
from fawkes.plugins.bbsync.config import PeerConfig, SyncSpec, interval, parse_peers, parse_spec
from fawkes.plugins.bbsync.sync_thread import BBSyncThread, connect_peer

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = [
    "BBSyncPlugin",
    "BBSyncThread",
    "PeerConfig",
    "SyncSpec",
    "connect_peer",
    "parse_peers",
    "parse_spec",
]


def _instance_name(config: ConfigReader) -> str:
    from fawkes.net.keys import default_instance_name

    name = config.get_value("/fawkes/instance_name", "")
    return str(name or default_instance_name())


class BBSyncPlugin(Plugin):
    """One synchronisation thread per configured peer."""

    description = "Mirror blackboard interfaces between fawkes instances (Zenoh or Fawkes)"

    def threads(self) -> list[Thread]:
        """A :class:`BBSyncThread` per active peer.

        Raises:
            ConfigError: If the bbsync configuration is unusable or names no peer.
        """
        assert self.config is not None  # the plugin manager sets it before threads()
        peers = parse_peers(self.config)
        if not peers:
            raise ConfigError(
                "bbsync: no peers configured (/fawkes/bbsync/peers/<peer>/endpoint ...)",
                path="/fawkes/bbsync/peers",
            )
        local = _instance_name(self.config)
        period = interval(self.config)
        return [BBSyncThread(p, local, period) for p in peers]


PLUGIN = BBSyncPlugin
