"""The configuration of ``bbsync``: peers and the interfaces mirrored with each.

Keys (``<peer>`` is a name of your choice, e.g. ``robot2``)::

    /fawkes/bbsync/interval                    float  0.5   seconds between checks/heartbeats
    /fawkes/bbsync/peers/<peer>/endpoint       string       zenoh: "tcp/HOST:PORT";
                                                            fawkes: "HOST[:PORT]"
    /fawkes/bbsync/peers/<peer>/instance       string <peer> instance name (zenoh)
    /fawkes/bbsync/peers/<peer>/transport      string zenoh "zenoh" or "fawkes" (C++ Fawkes)
    /fawkes/bbsync/peers/<peer>/timeout        float  2.0   connect/request timeout (s)
    /fawkes/bbsync/peers/<peer>/active         bool   true  false skips the peer
    /fawkes/bbsync/peers/<peer>/heartbeat      bool   true  write the heartbeat interfaces
    /fawkes/bbsync/peers/<peer>/reading        list         ["Type::id", "Type::remote=local"]
    /fawkes/bbsync/peers/<peer>/writing        list         ["Type::id", "Type::local=remote"]

``reading`` entries are written by the peer and mirrored here (a local writer), ``writing``
entries are written here and mirrored to the peer (a remote writer). ``Type::a=b`` mirrors
``a`` on the side of the writer as ``b`` on the other side; ``Type::a`` keeps the id.
Messages sent to a mirror go to the original writer.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fawkes.blackboard.blackboard import check_names
from fawkes.errors import ConfigError

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["PREFIX", "TRANSPORTS", "PeerConfig", "SyncSpec", "parse_peers", "parse_spec"]

PREFIX = "/fawkes/bbsync"
TRANSPORTS = ("zenoh", "fawkes")
_SPEC_RE = re.compile(r"\s*([^:\s]+)::([^=]+?)\s*(?:=\s*(.+?)\s*)?$")


@dataclass(frozen=True)
class SyncSpec:
    """One mirrored interface.

    Attributes:
        type_name: The interface type.
        source_id: The id on the writer's side.
        target_id: The id of the mirror on the other side.
    """

    type_name: str
    source_id: str
    target_id: str

    def __str__(self) -> str:
        if self.source_id == self.target_id:
            return f"{self.type_name}::{self.source_id}"
        return f"{self.type_name}::{self.source_id}={self.target_id}"


@dataclass(frozen=True)
class PeerConfig:
    """The settings of one peer.

    Attributes:
        name: The peer's name in the configuration.
        endpoint: Where to reach it.
        instance: Its instance name (zenoh transport).
        transport: ``zenoh`` or ``fawkes``.
        timeout: Connect and request timeout in seconds.
        heartbeat: Whether to write the heartbeat interfaces.
        reading: Interfaces written by the peer, mirrored here.
        writing: Interfaces written here, mirrored to the peer.
    """

    name: str
    endpoint: str
    instance: str
    transport: str
    timeout: float
    heartbeat: bool
    reading: tuple[SyncSpec, ...]
    writing: tuple[SyncSpec, ...]


def parse_spec(text: str, where: str) -> SyncSpec:
    """``"Type::id"`` or ``"Type::source=target"`` as a :class:`SyncSpec`.

    Raises:
        ConfigError: Naming ``where`` and the bad entry.
    """
    m = _SPEC_RE.match(text) if isinstance(text, str) else None
    if m is None:
        raise ConfigError(
            f"{where}: expected 'Type::id' or 'Type::id=other_id', got {text!r}", path=where
        )
    type_name, source, target = m.group(1), m.group(2).strip(), (m.group(3) or "").strip()
    target = target or source
    try:
        check_names(type_name, source)
        check_names(type_name, target)
    except ValueError as e:
        raise ConfigError(f"{where}: {e}", path=where) from None
    return SyncSpec(type_name, source, target)


def _get(config: ConfigReader, path: str, default: object) -> object:
    return config.get_value(path, default)


def _specs(config: ConfigReader, path: str) -> tuple[SyncSpec, ...]:
    value = _get(config, path, [])
    if isinstance(value, str):
        value = [v for v in value.split(",") if v.strip()]
    if not isinstance(value, list):
        raise ConfigError(f"{path} must be a list of 'Type::id' strings", path=path)
    specs = tuple(parse_spec(v, path) for v in value)
    seen: set[str] = set()
    for s in specs:
        uid = f"{s.type_name}::{s.target_id}"
        if uid in seen:
            raise ConfigError(f"{path}: {uid} is mirrored twice", path=path)
        seen.add(uid)
    return specs


def _float(config: ConfigReader, path: str, default: float) -> float:
    value = _get(config, path, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value <= 0:
        raise ConfigError(f"{path} must be a positive number of seconds, got {value!r}", path=path)
    return float(value)


def interval(config: ConfigReader) -> float:
    """``/fawkes/bbsync/interval`` (seconds, default 0.5)."""
    return _float(config, f"{PREFIX}/interval", 0.5)


def parse_peers(config: ConfigReader) -> list[PeerConfig]:
    """Every active peer of ``/fawkes/bbsync/peers``, sorted by name.

    Raises:
        ConfigError: If a peer's settings are unusable (the message names the key).
    """
    base = f"{PREFIX}/peers/"
    names = sorted({e.path[len(base) :].split("/", 1)[0] for e in config.search(base)})
    peers: list[PeerConfig] = []
    for name in names:
        p = f"{base}{name}"
        if not bool(_get(config, f"{p}/active", True)):
            continue
        endpoint = _get(config, f"{p}/endpoint", None)
        if not isinstance(endpoint, str) or not endpoint.strip():
            raise ConfigError(f"{p}/endpoint is missing (e.g. tcp/127.0.0.1:7447)", path=p)
        transport = str(_get(config, f"{p}/transport", "zenoh")).lower()
        if transport not in TRANSPORTS:
            raise ConfigError(
                f"{p}/transport must be one of {', '.join(TRANSPORTS)}, got {transport!r}",
                path=f"{p}/transport",
            )
        instance = str(_get(config, f"{p}/instance", name))
        peers.append(
            PeerConfig(
                name=name,
                endpoint=endpoint.strip(),
                instance=instance,
                transport=transport,
                timeout=_float(config, f"{p}/timeout", 2.0),
                heartbeat=bool(_get(config, f"{p}/heartbeat", True)),
                reading=_specs(config, f"{p}/reading"),
                writing=_specs(config, f"{p}/writing"),
            )
        )
    return peers
