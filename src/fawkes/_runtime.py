"""The per-user runtime directory: control sockets, the local hub endpoint, shared memory files.

``$XDG_RUNTIME_DIR/fawkes`` or, without ``XDG_RUNTIME_DIR``, ``/tmp/fawkes-<uid>``, mode 0700
and owned by the current user. It lives below every room that needs it (the control sockets in
:mod:`fawkes.control.paths`, which re-exports it, the network hub, the shared-memory
blackboard).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from fawkes.errors import NetworkError

__all__ = ["runtime_dir"]


def runtime_dir(create: bool = False) -> Path:
    """The directory of the control sockets.

    Args:
        create: Create it (mode 0700) if it does not exist.

    Raises:
        NetworkError: If the directory is unsafe (not a directory, a symlink, not owned by
            this user, writable by others) or cannot be created.
    """
    xdg = os.environ.get("XDG_RUNTIME_DIR", "")
    d = Path(xdg) / "fawkes" if xdg else Path("/tmp") / f"fawkes-{os.getuid()}"
    if create:
        try:
            d.mkdir(mode=0o700, parents=bool(xdg), exist_ok=True)
        except OSError as e:
            raise NetworkError(f"cannot create the control directory {d}: {e.strerror}") from e
    try:
        st = os.lstat(d)
    except FileNotFoundError:
        return d
    except OSError as e:
        raise NetworkError(f"cannot use the control directory {d}: {e.strerror}") from e
    if not stat.S_ISDIR(st.st_mode):
        raise NetworkError(f"control directory {d} is not a directory (or is a symlink)")
    if st.st_uid != os.getuid():
        raise NetworkError(f"control directory {d} belongs to uid {st.st_uid}, not to you")
    if st.st_mode & 0o077:
        if not create:
            raise NetworkError(
                f"control directory {d} is accessible to others (mode "
                f"{stat.S_IMODE(st.st_mode):o}); expected 700"
            )
        os.chmod(d, 0o700)
    return d
