"""The control endpoint: how ``fawkes`` tools talk to a running instance.

:class:`ControlHandlers` answers JSON requests about a :class:`ControlTarget` (the services
of an :class:`~fawkes.app.Application`: plugins, blackboard, configuration, log, statistics)
independently of any transport;
:class:`UnixControlServer` serves them on a Unix socket in the runtime dir
(``$XDG_RUNTIME_DIR/fawkes/<instance>.sock``, else ``/tmp/fawkes-<uid>/<instance>.sock``) and
:class:`UnixControlClient` is its client. The protocol is in :mod:`fawkes.control.protocol`;
``docs/cli.md`` describes it for users.
"""

from fawkes.control.client import (
    DEFAULT_TIMEOUT,
    UnixControlClient,
    find_instance,
    running_instances,
)
from fawkes.control.handlers import (
    OPERATIONS,
    STREAM_OPERATIONS,
    ControlHandlers,
    ControlTarget,
    handle_request,
)
from fawkes.control.paths import (
    check_instance_name,
    host_name,
    runtime_dir,
    socket_path,
    socket_paths,
)
from fawkes.control.protocol import MAX_REQUEST_BYTES, PROTOCOL_VERSION, jsonable
from fawkes.control.server import UnixControlServer
from fawkes.control.streams import BlackBoardWatch, ConfigWatch, LogFollow, Stream, StreamEnd

__all__ = [
    "DEFAULT_TIMEOUT",
    "MAX_REQUEST_BYTES",
    "OPERATIONS",
    "PROTOCOL_VERSION",
    "STREAM_OPERATIONS",
    "BlackBoardWatch",
    "ConfigWatch",
    "ControlHandlers",
    "ControlTarget",
    "LogFollow",
    "Stream",
    "StreamEnd",
    "UnixControlClient",
    "UnixControlServer",
    "check_instance_name",
    "find_instance",
    "handle_request",
    "host_name",
    "jsonable",
    "running_instances",
    "runtime_dir",
    "socket_path",
    "socket_paths",
]
