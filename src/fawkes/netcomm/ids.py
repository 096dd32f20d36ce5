"""Component ids, message ids and error codes of the Fawkes network protocol (Fawkes 1.3).

The numbers are those seen on the wire in ``../shared/fawkes-wire`` (and in the C++ headers
``plugin/net/messages.h``, ``blackboard/net/messages.h``, ``config/net_messages.h`` and
``logging/network.h``). Each component's ids are an ``IntEnum``, so a frame's ``msgid`` can be
turned into a name for logs (``BBMsg(8).name == "INTERFACE_MESSAGE"``).
"""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "BBError",
    "BBMsg",
    "ComponentId",
    "ConfigMsg",
    "LogLevelWire",
    "LoggerMsg",
    "PluginMsg",
    "msg_name",
]


class ComponentId(IntEnum):
    """Component ids (``FAWKES_CID_*``): which handler a frame is for."""

    PLUGINMANAGER = 1
    BLACKBOARD = 2
    CONFIGMANAGER = 3
    NETWORKLOGGER = 4


class PluginMsg(IntEnum):
    """Plugin manager messages (component 1)."""

    LOAD = 1
    LOADED = 2
    LOAD_FAILED = 3
    UNLOAD = 4
    UNLOADED = 5
    UNLOAD_FAILED = 6
    LIST_AVAIL = 7
    AVAIL_LIST = 8
    AVAIL_LIST_FAILED = 9
    LIST_LOADED = 10
    LOADED_LIST = 11
    LOADED_LIST_FAILED = 12
    SUBSCRIBE_WATCH = 13
    UNSUBSCRIBE_WATCH = 14


class BBMsg(IntEnum):
    """BlackBoard messages (component 2)."""

    LIST_ALL = 0
    INTERFACE_LIST = 1
    OPEN_FOR_READING = 2
    OPEN_FOR_WRITING = 3
    OPEN_SUCCESS = 4
    OPEN_FAILURE = 5
    CLOSE = 6
    INTERFACE_MESSAGE = 8
    DATA_REFRESHED = 9
    DATA_CHANGED = 10
    READER_ADDED = 11
    READER_REMOVED = 12
    WRITER_ADDED = 13
    WRITER_REMOVED = 14
    INTERFACE_CREATED = 15
    INTERFACE_DESTROYED = 16
    LIST = 17


class BBError(IntEnum):
    """Error codes of ``OPEN_FAILURE`` (``BB_ERR_*``)."""

    UNKNOWN_ERR = 0
    UNKNOWN_TYPE = 1
    HASH_MISMATCH = 2
    WRITER_EXISTS = 3


class ConfigMsg(IntEnum):
    """Configuration messages (component 3)."""

    GET_FLOAT = 1
    GET_UINT = 2
    GET_INT = 3
    GET_BOOL = 4
    GET_STRING = 5
    GET_VALUE = 6
    GET_COMMENT = 7
    GET_DEFAULT_COMMENT = 8
    SET_FLOAT = 10
    SET_UINT = 11
    SET_INT = 12
    SET_BOOL = 13
    SET_STRING = 14
    SET_COMMENT = 15
    SET_DEFAULT_FLOAT = 16
    SET_DEFAULT_UINT = 17
    SET_DEFAULT_INT = 18
    SET_DEFAULT_BOOL = 19
    SET_DEFAULT_STRING = 20
    SET_DEFAULT_COMMENT = 21
    ERASE_VALUE = 22
    FLOAT_VALUE = 30
    UINT_VALUE = 31
    INT_VALUE = 32
    BOOL_VALUE = 33
    STRING_VALUE = 34
    COMMENT_VALUE = 35
    INV_VALUE = 36
    VALUE_ERASED = 37
    LIST = 38
    SUBSCRIBE = 50
    UNSUBSCRIBE = 51


class LoggerMsg(IntEnum):
    """Network logger messages (component 4)."""

    SUBSCRIBE = 1
    UNSUBSCRIBE = 2
    LOGMESSAGE = 3


class LogLevelWire(IntEnum):
    """Log levels as the C++ ``Logger::LogLevel`` numbers them on the wire."""

    DEBUG = 0
    INFO = 1
    WARN = 2
    ERROR = 4
    NONE = 8


_BY_COMPONENT: dict[int, type[IntEnum]] = {
    ComponentId.PLUGINMANAGER: PluginMsg,
    ComponentId.BLACKBOARD: BBMsg,
    ComponentId.CONFIGMANAGER: ConfigMsg,
    ComponentId.NETWORKLOGGER: LoggerMsg,
}


def msg_name(cid: int, msgid: int) -> str:
    """A readable name of a frame kind, e.g. ``"BLACKBOARD/OPEN_SUCCESS"`` or ``"7/3"``."""
    try:
        comp = ComponentId(cid).name
    except ValueError:
        return f"{cid}/{msgid}"
    enum = _BY_COMPONENT[cid]
    try:
        return f"{comp}/{enum(msgid).name}"
    except ValueError:
        return f"{comp}/{msgid}"
