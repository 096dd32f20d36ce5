"""The two blackboard dialects of the Fawkes network protocol (PROTOCOL-NOTES §7 and §8).

The blackboard component (id 2) changed after release 1.3.0 (upstream commit 60ed5657a,
2020-11-17, in no release): 16-byte UUID serials instead of ``u32`` ones, a ``DATA_REFRESHED``
message (id 9) that moved ``DATA_CHANGED`` … ``LIST`` one id up, and a ``source`` serial in
``INTERFACE_MESSAGE``. Plugin manager, configuration and logger are the same in both.

fawkes-py speaks both. Internally every frame uses the newer numbering (:class:`BBMsg`); a
1.3 peer's message ids are translated at the edge with :func:`bb_msgid_to_wire` and
:func:`bb_msgid_from_wire`.
"""

from __future__ import annotations

import uuid
from enum import StrEnum

from fawkes.netcomm.ids import BBMsg

__all__ = [
    "Dialect",
    "bb_msgid_from_wire",
    "bb_msgid_to_wire",
    "parse_dialect",
    "serial_from_u32",
    "serial_to_u32",
]


class Dialect(StrEnum):
    """Which blackboard dialect a connection speaks.

    ``V1_3``: release 1.3.0 (``u32`` serials, ``DATA_CHANGED`` = 9 … ``LIST`` = 16).
    ``MASTER``: upstream since 60ed5657a (UUID serials, ``DATA_REFRESHED`` = 9, ``LIST`` = 17).
    """

    V1_3 = "1.3"
    MASTER = "master"


def parse_dialect(text: str | Dialect, what: str = "dialect") -> Dialect:
    """``"1.3"`` or ``"master"`` (any case) as a :class:`Dialect`.

    Raises:
        ValueError: If ``text`` names neither, naming ``what``.
    """
    if isinstance(text, Dialect):
        return text
    try:
        return Dialect(str(text).strip().lower())
    except ValueError:
        raise ValueError(f"{what} {text!r}: expected '1.3' or 'master'") from None


# 1.3.0 has no DATA_REFRESHED: from DATA_CHANGED on every id is one lower than in BBMsg.
_TO_13: dict[int, int] = {
    int(m): (int(m) - 1 if m >= BBMsg.DATA_CHANGED else int(m))
    for m in BBMsg
    if m != BBMsg.DATA_REFRESHED
}
_FROM_13: dict[int, int] = {w: m for m, w in _TO_13.items()}
_FROM_13[7] = 7  # WRITE: defined in 1.3.0 (and upstream), sent by nobody


def bb_msgid_to_wire(msgid: int, dialect: Dialect) -> int:
    """The wire id of blackboard message ``msgid`` (a :class:`BBMsg`) in ``dialect``.

    Raises:
        ValueError: For ``DATA_REFRESHED`` in the 1.3 dialect (it has none).
    """
    if dialect is Dialect.MASTER:
        return msgid
    try:
        return _TO_13[msgid]
    except KeyError:
        raise ValueError(f"blackboard message {msgid} does not exist in the 1.3 dialect") from None


def bb_msgid_from_wire(msgid: int, dialect: Dialect) -> int:
    """The :class:`BBMsg` number of wire id ``msgid`` in ``dialect`` (unknown ids unchanged)."""
    if dialect is Dialect.MASTER:
        return msgid
    return _FROM_13.get(msgid, 0x10000 + msgid)


# A 1.3 peer's u32 serials as UUIDs: a fixed 96-bit prefix and the number in the low 32 bits,
# so the mapping is the same in every process, one-to-one and reversible.
_U32_PREFIX = uuid.UUID("f4a7e5c0-0013-4000-8000-000000000000").int & ~0xFFFFFFFF


def serial_from_u32(serial: int) -> uuid.UUID:
    """The UUID that stands for the 1.3 serial ``serial`` (``u32``)."""
    return uuid.UUID(int=_U32_PREFIX | (serial & 0xFFFFFFFF))


def serial_to_u32(serial: uuid.UUID) -> int | None:
    """The 1.3 serial a UUID of :func:`serial_from_u32` stands for, or None for another UUID."""
    n = serial.int
    if n & ~0xFFFFFFFF == _U32_PREFIX:
        return n & 0xFFFFFFFF
    return None
