"""Key expressions of the fawkes network layer: everything lives below ``fawkes/<instance>``.

An instance name is one Zenoh key chunk, with the rules of the control endpoint
(:func:`fawkes._names.check_instance_name`: at most 64 letters, digits and ``_.@+-``, not
starting with ``.`` or ``-``). Interface ids may contain ``/`` and spaces, which a key
chunk cannot, so an id is percent-encoded into one chunk (:func:`encode_id`): every byte outside
``[A-Za-z0-9_.-]`` becomes ``%XX``. Type names need no encoding (``[A-Za-z0-9]``).

The keys (``<i>`` = instance, ``<T>`` = type, ``<id>`` = encoded id, ``<c>`` = client id):

============================== ================== ============================================
key                            kind               what
============================== ================== ============================================
``fawkes/<i>/alive``           liveliness token   the instance's hub is up
``fawkes/<i>/ctl``             queryable          remote control requests (JSON)
``fawkes/<i>/log``             publication        log records (JSON)
``fawkes/<i>/bb/list``         queryable          interface listing (JSON)
``fawkes/<i>/bb/open``         queryable          open a remote instance (JSON)
``fawkes/<i>/bb/close``        queryable          close a remote instance (JSON)
``fawkes/<i>/bb/data/<T>/<id>`` publication       data frames of one interface (hub → clients)
``fawkes/<i>/bb/write/<T>/<id>`` publication      data frames of a remote writer (client → hub)
``fawkes/<i>/bb/msg/<T>/<id>`` publication        message frames of remote readers (→ hub)
``fawkes/<i>/bb/event/<T>/<id>`` publication      reader/writer events with state (JSON)
``fawkes/<i>/bb/obs/<T>/<id>`` publication        interface created/destroyed (JSON)
``fawkes/<i>/bb/client/<c>``   liveliness token   a connected RemoteBlackBoard
``fawkes/<i>/bb/client/<c>/msg`` publication      message frames for the client's writers
``fawkes/<i>/bb/writer/<T>/<id>/<c>`` liveliness  a remote writer's presence
============================== ================== ============================================
"""

from __future__ import annotations

import re

from fawkes import _names

__all__ = [
    "ROOT",
    "Keys",
    "check_instance_name",
    "decode_id",
    "default_instance_name",
    "encode_id",
]

#: The first chunk of every fawkes key expression.
ROOT = "fawkes"

_SAFE = frozenset(b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.-")
_ENCODED_RE = re.compile(r"(?:[A-Za-z0-9_.\-]|%[0-9A-F]{2})+")


def check_instance_name(name: str) -> str:
    """Return ``name`` if it is a valid instance name.

    Raises:
        ValueError: Naming the bad name.
    """
    return _names.check_instance_name(name)


def default_instance_name() -> str:
    """The host name made into a valid instance name (other characters become ``_``)."""
    return _names.host_name()


def encode_id(ident: str) -> str:
    """An interface id as one key chunk: bytes outside ``[A-Za-z0-9_.-]`` become ``%XX``."""
    raw = ident.encode("utf-8")
    if all(b in _SAFE for b in raw) and ident not in (".", ".."):
        return ident
    return "".join(chr(b) if b in _SAFE else f"%{b:02X}" for b in raw)


def decode_id(chunk: str) -> str:
    """The interface id :func:`encode_id` made ``chunk`` from.

    Raises:
        ValueError: If ``chunk`` is not an encoded id.
    """
    if not _ENCODED_RE.fullmatch(chunk):
        raise ValueError(f"not an encoded interface id: {chunk!r}")
    out = bytearray()
    i = 0
    while i < len(chunk):
        c = chunk[i]
        if c == "%":
            out.append(int(chunk[i + 1 : i + 3], 16))
            i += 3
        else:
            out.append(ord(c))
            i += 1
    try:
        return out.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"encoded interface id {chunk!r} is not UTF-8") from None


class Keys:
    """The key expressions of one instance.

    Args:
        instance: The instance name (checked with :func:`check_instance_name`).
    """

    __slots__ = ("base", "instance")

    def __init__(self, instance: str) -> None:
        self.instance = check_instance_name(instance)
        self.base = f"{ROOT}/{instance}"

    @property
    def alive(self) -> str:
        """Liveliness token of the instance's hub."""
        return f"{self.base}/alive"

    @property
    def ctl(self) -> str:
        """Queryable for remote control requests."""
        return f"{self.base}/ctl"

    @property
    def log(self) -> str:
        """Publication of log records."""
        return f"{self.base}/log"

    def bb(self, what: str) -> str:
        """A blackboard request key (``list``, ``open``, ``close``)."""
        return f"{self.base}/bb/{what}"

    def iface(self, kind: str, type_name: str, ident: str) -> str:
        """A per-interface key: ``kind`` is ``data``, ``write``, ``msg``, ``event`` or ``obs``."""
        return f"{self.base}/bb/{kind}/{type_name}/{encode_id(ident)}"

    def iface_all(self, kind: str) -> str:
        """Every per-interface key of ``kind`` (``fawkes/<i>/bb/<kind>/*/*``)."""
        return f"{self.base}/bb/{kind}/*/*"

    def client(self, client_id: str) -> str:
        """Liveliness token of a connected client."""
        return f"{self.base}/bb/client/{client_id}"

    def client_all(self) -> str:
        """Every client token."""
        return f"{self.base}/bb/client/*"

    def client_msg(self, client_id: str) -> str:
        """Message frames for the writers of one client."""
        return f"{self.base}/bb/client/{client_id}/msg"

    def writer(self, type_name: str, ident: str, client_id: str) -> str:
        """Liveliness token of a remote writer."""
        return f"{self.base}/bb/writer/{type_name}/{encode_id(ident)}/{client_id}"

    def writer_all(self) -> str:
        """Every remote writer token."""
        return f"{self.base}/bb/writer/*/*/*"

    def parse_iface(self, key: str, kind: str) -> tuple[str, str]:
        """``(type, id)`` of a per-interface key of ``kind``.

        Raises:
            ValueError: If ``key`` is not such a key of this instance.
        """
        prefix = f"{self.base}/bb/{kind}/"
        if not key.startswith(prefix):
            raise ValueError(f"key {key!r} is not below {prefix!r}")
        parts = key[len(prefix) :].split("/")
        if len(parts) != 2:
            raise ValueError(f"key {key!r} does not name one interface")
        return parts[0], decode_id(parts[1])

    @staticmethod
    def instance_of(key: str) -> str:
        """The instance name in a fawkes key (``fawkes/<instance>/...``).

        Raises:
            ValueError: If ``key`` is not a fawkes key.
        """
        parts = key.split("/")
        if len(parts) < 2 or parts[0] != ROOT:
            raise ValueError(f"{key!r} is not a fawkes key expression")
        return check_instance_name(parts[1])
