"""``TokenStore``: the web view's token, stable per instance, kept in an owner-only file.

The token of instance ``NAME`` lives in ``$XDG_STATE_HOME/fawkes/webview-NAME.token``
(``~/.local/state/fawkes/...``; the directory is created 0700, the file 0600), so a browser
that once received it keeps working across restarts. ``fawkes webview token`` prints it,
``fawkes webview token --new`` replaces it; a running web view notices the new file at the
next request (one ``stat`` per check), so the old token stops working at once.

A file that others may read, that is not the user's, or that holds no token is replaced by a
new token. This module needs only the standard library (the CLI imports it without the web
stack).
"""

from __future__ import annotations

import logging
import os
import re
import secrets
import stat
import threading
from pathlib import Path

__all__ = ["TOKEN_PATTERN", "TokenStore", "new_token", "state_dir", "token_path"]

_log = logging.getLogger("fawkes.webview")

#: What a stored token must look like (URL-safe characters, at least 16 of them).
TOKEN_PATTERN = re.compile(r"[A-Za-z0-9_\-.~]{16,256}")


def new_token() -> str:
    """A fresh random access token (URL-safe, 128 bits)."""
    return secrets.token_urlsafe(16)


def state_dir() -> Path:
    """fawkes-py's state directory: ``$XDG_STATE_HOME/fawkes`` (``~/.local/state/fawkes``)."""
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "fawkes"


def token_path(instance: str, directory: Path | None = None) -> Path:
    """The token file of ``instance`` (in ``directory``, default :func:`state_dir`)."""
    return (directory or state_dir()) / f"webview-{instance}.token"


class TokenStore:
    """The token in one file: read when it changed, created (0600) when missing.

    Args:
        path: The token file (see :func:`token_path`).
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self._key: tuple[int, int, int] | None = None
        self._token = ""

    def current(self) -> str:
        """The token now in the file (a new one is stored if there is none).

        Raises:
            OSError: If the directory or file cannot be created or read.
        """
        with self._lock:
            try:
                st = os.stat(self.path, follow_symlinks=False)
            except FileNotFoundError:
                return self._write(new_token())
            key = (st.st_ino, st.st_mtime_ns, st.st_size)
            if key == self._key and self._token:
                return self._token
            token = self._read()
            if token is None:
                return self._write(new_token())
            self._key, self._token = key, token
            return token

    def rotate(self) -> str:
        """Store a new token (the old one stops working) and return it."""
        with self._lock:
            return self._write(new_token())

    def _read(self) -> str | None:
        """The stored token, or None if the file is unsafe or holds no token."""
        try:
            fd = os.open(self.path, os.O_RDONLY | os.O_NOFOLLOW)
        except OSError as e:
            _log.warning(
                "web view token file %s cannot be read (%s): made a new token",
                self.path,
                e.strerror,
            )
            return None
        with os.fdopen(fd, "rb") as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid():
                _log.warning(
                    "web view token file %s is not the user's file: made a new token", self.path
                )
                return None
            if st.st_mode & 0o077:
                _log.warning(
                    "web view token file %s could be read by others: made a new token", self.path
                )
                return None
            text = f.read(1024).decode("utf-8", "replace").strip()
        return text if TOKEN_PATTERN.fullmatch(text) else None

    def _write(self, token: str) -> str:
        directory = self.path.parent
        directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        tmp = directory / f".{self.path.name}.{os.getpid()}.{secrets.token_hex(4)}"
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(token.encode("ascii") + b"\n")
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        st = os.stat(self.path, follow_symlinks=False)
        self._key, self._token = (st.st_ino, st.st_mtime_ns, st.st_size), token
        return token
