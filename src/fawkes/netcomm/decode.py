"""Decoding any frame of the four components into its payload object.

:func:`decode_frame` is what a tool or test uses to look into a frame; the handlers and the
remote blackboard call the payload classes directly. The payload layout depends only on the
component and message id, never on the direction, so one table serves both sides. The
blackboard's layouts and ids also depend on the dialect (release 1.3.0 or newer): give
``dialect`` for a 1.3 peer's frames.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

from fawkes.netcomm import bb_messages as bb
from fawkes.netcomm import config_messages as cfg
from fawkes.netcomm.dialect import Dialect, bb_msgid_from_wire, bb_msgid_to_wire
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.ids import BBMsg, ComponentId, ConfigMsg, LoggerMsg, PluginMsg
from fawkes.netcomm.log_messages import LogMessage
from fawkes.netcomm.plugin_messages import (
    PluginAvailListMessage,
    PluginListMessage,
    PluginNameMessage,
)

__all__ = ["EmptyMessage", "bb_kind", "decode_frame", "is_known", "known_kinds"]


@dataclass(frozen=True, slots=True)
class EmptyMessage:
    """The payload of a frame kind that carries none (requests such as ``LIST_ALL``)."""


_EMPTY = EmptyMessage()


def _empty(_payload: bytes) -> EmptyMessage:
    return _EMPTY


def _cfg_value(msgid: int) -> Callable[[bytes], object]:
    return lambda p: cfg.ConfigValueMessage.decode(msgid, p)


_P = ComponentId.PLUGINMANAGER
_B = ComponentId.BLACKBOARD
_C = ComponentId.CONFIGMANAGER
_L = ComponentId.NETWORKLOGGER

_DECODERS: dict[tuple[int, int], Callable[[bytes], object]] = {
    **{
        (_P, m): PluginNameMessage.decode
        for m in (
            PluginMsg.LOAD,
            PluginMsg.LOADED,
            PluginMsg.LOAD_FAILED,
            PluginMsg.UNLOAD,
            PluginMsg.UNLOADED,
            PluginMsg.UNLOAD_FAILED,
        )
    },
    **{
        (_P, m): _empty
        for m in (
            PluginMsg.LIST_AVAIL,
            PluginMsg.AVAIL_LIST_FAILED,
            PluginMsg.LIST_LOADED,
            PluginMsg.LOADED_LIST_FAILED,
            PluginMsg.SUBSCRIBE_WATCH,
            PluginMsg.UNSUBSCRIBE_WATCH,
        )
    },
    (_P, PluginMsg.AVAIL_LIST): PluginAvailListMessage.decode,
    (_P, PluginMsg.LOADED_LIST): PluginListMessage.decode,
    (_B, BBMsg.LIST_ALL): _empty,
    (_B, BBMsg.INTERFACE_LIST): bb.InterfaceListMessage.decode,
    (_B, BBMsg.OPEN_FOR_READING): bb.OpenMessage.decode,
    (_B, BBMsg.OPEN_FOR_WRITING): bb.OpenMessage.decode,
    (_B, BBMsg.OPEN_SUCCESS): bb.OpenSuccessMessage.decode,
    (_B, BBMsg.OPEN_FAILURE): bb.OpenFailureMessage.decode,
    (_B, BBMsg.CLOSE): bb.SerialMessage.decode,
    (_B, BBMsg.INTERFACE_MESSAGE): bb.InterfaceMessageMessage.decode,
    (_B, BBMsg.DATA_REFRESHED): bb.DataMessage.decode,
    (_B, BBMsg.DATA_CHANGED): bb.DataMessage.decode,
    **{
        (_B, m): bb.EventSerialMessage.decode
        for m in (
            BBMsg.READER_ADDED,
            BBMsg.READER_REMOVED,
            BBMsg.WRITER_ADDED,
            BBMsg.WRITER_REMOVED,
        )
    },
    (_B, BBMsg.INTERFACE_CREATED): bb.InterfaceEventMessage.decode,
    (_B, BBMsg.INTERFACE_DESTROYED): bb.InterfaceEventMessage.decode,
    (_B, BBMsg.LIST): bb.ListRequestMessage.decode,
    **{(_C, m): cfg.ConfigDescriptorMessage.decode for m in range(1, 9)},
    **{(_C, m): _cfg_value(m) for m in cfg.SET_TYPE},
    **{(_C, m): _cfg_value(m) for m in cfg.VALUE_TYPE},
    (_C, ConfigMsg.ERASE_VALUE): cfg.ConfigDescriptorMessage.decode,
    (_C, ConfigMsg.INV_VALUE): cfg.ConfigDescriptorMessage.decode,
    (_C, ConfigMsg.VALUE_ERASED): cfg.ConfigDescriptorMessage.decode,
    (_C, ConfigMsg.LIST): cfg.ConfigListMessage.decode,
    (_C, ConfigMsg.SUBSCRIBE): _empty,
    (_C, ConfigMsg.UNSUBSCRIBE): _empty,
    (_L, LoggerMsg.SUBSCRIBE): _empty,
    (_L, LoggerMsg.UNSUBSCRIBE): _empty,
    (_L, LoggerMsg.LOGMESSAGE): LogMessage.decode,
}


_WITH_SERIALS = (
    bb.OpenSuccessMessage,
    bb.SerialMessage,
    bb.DataMessage,
    bb.InterfaceMessageMessage,
    bb.EventSerialMessage,
)


def _v13(decoder: Callable[[bytes], object]) -> Callable[[bytes], object]:
    owner = getattr(decoder, "__self__", None)
    if owner in _WITH_SERIALS:
        return functools.partial(decoder, dialect=Dialect.V1_3)  # type: ignore[call-arg]
    return decoder


# Release 1.3.0's blackboard, by wire id: no DATA_REFRESHED, u32 serials.
_DECODERS_13: dict[tuple[int, int], Callable[[bytes], object]] = {
    **{k: v for k, v in _DECODERS.items() if k[0] != _B},
    **{
        (_B, bb_msgid_to_wire(m, Dialect.V1_3)): _v13(v)
        for (c, m), v in _DECODERS.items()
        if c == _B and m != BBMsg.DATA_REFRESHED
    },
}


def _table(dialect: Dialect) -> dict[tuple[int, int], Callable[[bytes], object]]:
    return _DECODERS if dialect is Dialect.MASTER else _DECODERS_13


def known_kinds(dialect: Dialect = Dialect.MASTER) -> list[tuple[int, int]]:
    """Every (component id, wire message id) whose payload layout fawkes-py knows, sorted."""
    return sorted(_table(dialect))


def is_known(cid: int, msgid: int, dialect: Dialect = Dialect.MASTER) -> bool:
    """True if fawkes-py knows the payload layout of this frame kind (wire ids)."""
    return (cid, msgid) in _table(dialect)


def decode_frame(frame: Frame, dialect: Dialect = Dialect.MASTER) -> object | None:
    """The payload object of ``frame``, or None for a frame kind fawkes-py does not know.

    Frame kinds without payload give an :class:`EmptyMessage` (a payload sent anyway is
    ignored, as C++ does). ``frame.msgid`` is the wire id of ``dialect``.

    Raises:
        ValueError: If the payload does not have the layout of its frame kind.
    """
    decoder = _table(dialect).get((frame.cid, frame.msgid))
    if decoder is None:
        return None
    return decoder(frame.payload)


def bb_kind(msgid: int, dialect: Dialect) -> BBMsg | None:
    """The :class:`BBMsg` of blackboard wire id ``msgid`` in ``dialect``, None if unknown."""
    try:
        return BBMsg(bb_msgid_from_wire(msgid, dialect))
    except ValueError:
        return None
