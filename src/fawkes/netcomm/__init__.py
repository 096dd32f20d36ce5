"""The Fawkes network protocol (C++ Fawkes' ``libs/netcomm/fawkes``), spoken by fawkes-py.

A fawkes-py instance serves C++ tools (``ffplugin``, ``ffconfig``, ``fflogview``, a C++
``RemoteBlackBoard``) through the ``fawkesnet`` plugin, which runs a
:class:`FawkesNetworkServer` with the four component handlers of
:mod:`fawkes.netcomm.handlers`; and it uses a C++ Fawkes through :class:`FawkesNetworkClient`
and :class:`FawkesRemoteBlackBoard` (SPEC §15.1).

Wire format: :mod:`fawkes.netcomm.frame` (framing), :mod:`fawkes.netcomm.ids` (component and
message ids) and one payload module per component (``plugin_messages``, ``bb_messages``,
``config_messages``, ``log_messages``); :func:`decode_frame` decodes any frame. Both
blackboard dialects are spoken (release 1.3.0 and newer upstream, :class:`Dialect`).
"""

from fawkes.netcomm.client import FawkesNetworkClient
from fawkes.netcomm.control import FawkesProtocolControlClient
from fawkes.netcomm.decode import EmptyMessage, decode_frame, is_known, known_kinds
from fawkes.netcomm.dialect import Dialect
from fawkes.netcomm.frame import Frame, FrameDecoder, encode_frame
from fawkes.netcomm.handler import FawkesNetworkClientHandler, FawkesNetworkHandler
from fawkes.netcomm.ids import (
    BBError,
    BBMsg,
    ComponentId,
    ConfigMsg,
    LoggerMsg,
    PluginMsg,
    msg_name,
)
from fawkes.netcomm.remote_blackboard import FawkesRemoteBlackBoard
from fawkes.netcomm.server import (
    DEFAULT_PORT,
    ClientInfo,
    Endpoint,
    FawkesNetworkServer,
    parse_address,
)

__all__ = [
    "DEFAULT_PORT",
    "BBError",
    "BBMsg",
    "ClientInfo",
    "ComponentId",
    "ConfigMsg",
    "Dialect",
    "EmptyMessage",
    "Endpoint",
    "FawkesNetworkClient",
    "FawkesNetworkClientHandler",
    "FawkesNetworkHandler",
    "FawkesNetworkServer",
    "FawkesProtocolControlClient",
    "FawkesRemoteBlackBoard",
    "Frame",
    "FrameDecoder",
    "LoggerMsg",
    "PluginMsg",
    "decode_frame",
    "encode_frame",
    "is_known",
    "known_kinds",
    "msg_name",
    "parse_address",
]
