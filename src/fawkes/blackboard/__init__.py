"""The blackboard (Fawkes' ``libs/blackboard``): typed interfaces, one writer, many readers.

:class:`LocalBlackBoard` is the in-process blackboard; the remote blackboards (``fawkes.net``,
``fawkes.netcomm``) and the shared-memory blackboard of worker processes
(:class:`SharedMemoryBlackBoard`, served by :class:`SharedMemoryHost`) offer the same
:class:`BlackBoard` API, all built on
:class:`~fawkes.blackboard.core.BlackBoardCore`. Listeners get data, message and
reader/writer events of chosen instances; observers get interface creation and destruction.
"""

from fawkes.blackboard.blackboard import BlackBoard, OwnedBlackBoard
from fawkes.blackboard.core import BlackBoardCore, BlockStorage, HeapStorage
from fawkes.blackboard.interface_info import BlackBoardStatistics, InterfaceInfo
from fawkes.blackboard.interface_listener import (
    BBIL_FLAG_ALL,
    BBIL_FLAG_DATA,
    BBIL_FLAG_MESSAGES,
    BBIL_FLAG_READER,
    BBIL_FLAG_WRITER,
    BlackBoardInterfaceListener,
)
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.blackboard.local import LocalBlackBoard
from fawkes.blackboard.shm import SharedMemoryBlackBoard, SharedMemoryHost

__all__ = [
    "BBIL_FLAG_ALL",
    "BBIL_FLAG_DATA",
    "BBIL_FLAG_MESSAGES",
    "BBIL_FLAG_READER",
    "BBIL_FLAG_WRITER",
    "BlackBoard",
    "BlackBoardCore",
    "BlackBoardInterfaceListener",
    "BlackBoardInterfaceObserver",
    "BlackBoardStatistics",
    "BlockStorage",
    "HeapStorage",
    "InterfaceInfo",
    "LocalBlackBoard",
    "OwnedBlackBoard",
    "SharedMemoryBlackBoard",
    "SharedMemoryHost",
]
