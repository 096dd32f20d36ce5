"""The name rules: what may name a running fawkes instance, and what may name a plugin.

An instance name is a control socket's file name (``fawkes.control``), one Zenoh key chunk
(``fawkes.net``) and the web view's token file name, so every room checks it with the same
rule. The rule lives here, at the bottom of the house next to ``fawkes.errors``, so a low room
(``fawkes.net.keys``) can check a name without importing the control endpoint; the public
names are :func:`fawkes.control.check_instance_name` and :func:`fawkes.control.host_name`.

A plugin name (a dotted Python identifier, never a path; SPEC §24) is checked the same way by
the plugin loader (:func:`fawkes.plugin.check_plugin_name`) and by the launch-file reader in
:mod:`fawkes.config`, which sits below the plugin room.
"""

from __future__ import annotations

import re
import socket

__all__ = [
    "MAX_INSTANCE_NAME",
    "MAX_PLUGIN_NAME_LENGTH",
    "PLUGIN_NAME_RULE",
    "check_instance_name",
    "host_name",
    "is_plugin_name",
]

#: Longest instance name (characters).
MAX_INSTANCE_NAME = 64

_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.@+-]{0,63}")
_BAD_CHARS = re.compile(r"[^A-Za-z0-9_.@+-]")


def check_instance_name(name: str) -> str:
    """Return ``name`` if it can name an instance (and so a socket file or a key chunk).

    Letters, digits and ``_ . @ + -``, at most 64 characters, not starting with ``.`` or
    ``-``.

    Raises:
        ValueError: If the name is not usable; the message names it.
    """
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ValueError(
            f"invalid instance name {name!r}: use at most {MAX_INSTANCE_NAME} letters, digits "
            "and '_.@+-', not starting with '.' or '-'"
        )
    return name


def host_name() -> str:
    """The host name as an instance name (characters a name may not hold become ``_``)."""
    raw = socket.gethostname() or "fawkes"
    return _BAD_CHARS.sub("_", raw)[:MAX_INSTANCE_NAME].lstrip(".-") or "fawkes"


#: The longest plugin name (keeps every derived file name below the file systems' limits).
MAX_PLUGIN_NAME_LENGTH = 200

#: The rule a plugin name follows, as error messages state it.
PLUGIN_NAME_RULE = (
    "a plugin name is a dotted Python identifier "
    "([A-Za-z_][A-Za-z0-9_]* parts joined by '.', at most "
    f"{MAX_PLUGIN_NAME_LENGTH} characters), never a path"
)

_PLUGIN_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*", re.ASCII)


def is_plugin_name(name: object) -> bool:
    """True if ``name`` is a valid plugin name (see :data:`PLUGIN_NAME_RULE`)."""
    return (
        isinstance(name, str)
        and len(name) <= MAX_PLUGIN_NAME_LENGTH
        and _PLUGIN_NAME.fullmatch(name) is not None
    )
