"""Where control sockets live: one Unix socket per running instance in the runtime dir.

The directory is ``$XDG_RUNTIME_DIR/fawkes`` or, without ``XDG_RUNTIME_DIR``,
``/tmp/fawkes-<uid>``; it is created with mode 0700 and must belong to the current user (a
directory of someone else, a symlink or one others can write to is refused). An instance
named ``robot1`` listens on ``<dir>/robot1.sock``. The name rule itself
(:func:`check_instance_name`, :func:`host_name`) lives in :mod:`fawkes._names` and is
re-exported here.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from fawkes._names import check_instance_name, host_name
from fawkes._runtime import runtime_dir
from fawkes.errors import NetworkError

__all__ = [
    "MAX_SOCKET_PATH",
    "SOCKET_SUFFIX",
    "check_instance_name",
    "host_name",
    "runtime_dir",
    "socket_path",
    "socket_paths",
]

#: File name suffix of control sockets.
SOCKET_SUFFIX = ".sock"

#: Longest socket path the kernel accepts (``sun_path`` is 108 bytes with the final NUL).
MAX_SOCKET_PATH = 107


def socket_path(instance: str, directory: Path | None = None) -> Path:
    """The control socket of the instance ``instance``.

    Raises:
        ValueError: If the instance name is invalid.
        NetworkError: If the path is too long for a Unix socket, or the directory unsafe.
    """
    check_instance_name(instance)
    d = directory if directory is not None else runtime_dir()
    path = d / f"{instance}{SOCKET_SUFFIX}"
    if len(os.fsencode(path)) > MAX_SOCKET_PATH:
        raise NetworkError(
            f"control socket path {str(path)!r} is longer than {MAX_SOCKET_PATH} bytes; "
            "set XDG_RUNTIME_DIR to a shorter directory"
        )
    return path


def socket_paths(directory: Path | None = None) -> dict[str, Path]:
    """Every control socket file in the runtime dir, by instance name (sorted by name).

    Stale sockets of instances that died are included; see
    :func:`fawkes.control.client.running_instances` for the ones that answer.
    """
    d = directory if directory is not None else runtime_dir()
    found: dict[str, Path] = {}
    try:
        entries = sorted(d.iterdir())
    except OSError:
        return found
    for p in entries:
        if p.suffix != SOCKET_SUFFIX:
            continue
        try:
            if not stat.S_ISSOCK(os.lstat(p).st_mode):
                continue
        except OSError:
            continue
        found[p.name[: -len(SOCKET_SUFFIX)]] = p
    return found
