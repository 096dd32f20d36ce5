"""Payloads of the plugin manager component (component 1).

``LOAD``/``LOADED``/``LOAD_FAILED``/``UNLOAD``/``UNLOADED``/``UNLOAD_FAILED`` carry one
``char[32]`` plugin name (:class:`PluginNameMessage`). ``LOADED_LIST`` is a dynamic list of
names (:class:`PluginListMessage`), ``AVAIL_LIST`` a dynamic list in which names and
descriptions alternate (:class:`PluginAvailListMessage`); list elements are not
NUL-terminated. The requests ``LIST_AVAIL``, ``LIST_LOADED``, ``SUBSCRIBE_WATCH`` and
``UNSUBSCRIBE_WATCH`` have empty payloads.
"""

from __future__ import annotations

from dataclasses import dataclass

from fawkes.netcomm._wire import (
    decode_dynamic_list,
    encode_dynamic_list,
    get_fixed,
    need,
    put_fixed,
)

__all__ = [
    "PLUGIN_NAME_SIZE",
    "PluginAvailListMessage",
    "PluginListMessage",
    "PluginNameMessage",
]

#: Size of the plugin name field.
PLUGIN_NAME_SIZE = 32


def _text(raw: bytes) -> str:
    return raw.decode("utf-8", errors="replace")


@dataclass(frozen=True, slots=True)
class PluginNameMessage:
    """A plugin name (``plugin_load_msg_t`` and friends, ``char name[32]``)."""

    name: str

    def encode(self) -> bytes:
        """The 32-byte payload.

        Raises:
            ValueError: If the name is longer than 31 bytes (C++ peers read at most 31).
        """
        return put_fixed(self.name, PLUGIN_NAME_SIZE - 1, "plugin name").ljust(
            PLUGIN_NAME_SIZE, b"\0"
        )

    @classmethod
    def decode(cls, payload: bytes) -> PluginNameMessage:
        """Decode a plugin name payload (exactly 32 bytes)."""
        need(payload, PLUGIN_NAME_SIZE, "plugin name message", exact=True)
        return cls(get_fixed(payload, 0, PLUGIN_NAME_SIZE))


@dataclass(frozen=True, slots=True)
class PluginListMessage:
    """The names of the loaded plugins (``LOADED_LIST``)."""

    names: tuple[str, ...]

    def encode(self) -> bytes:
        """The dynamic list payload."""
        return encode_dynamic_list([n.encode("utf-8") for n in self.names])

    @classmethod
    def decode(cls, payload: bytes) -> PluginListMessage:
        """Decode a ``LOADED_LIST`` payload."""
        return cls(tuple(_text(e) for e in decode_dynamic_list(payload, "plugin list")))


@dataclass(frozen=True, slots=True)
class PluginAvailListMessage:
    """The available plugins as (name, description) pairs (``AVAIL_LIST``)."""

    entries: tuple[tuple[str, str], ...]

    def encode(self) -> bytes:
        """The dynamic list payload: name, description, name, description, ..."""
        items: list[bytes] = []
        for name, desc in self.entries:
            items.append(name.encode("utf-8"))
            items.append(desc.encode("utf-8"))
        return encode_dynamic_list(items)

    @classmethod
    def decode(cls, payload: bytes) -> PluginAvailListMessage:
        """Decode an ``AVAIL_LIST`` payload (an even number of elements).

        Raises:
            ValueError: If the list is malformed or has an odd number of elements.
        """
        items = decode_dynamic_list(payload, "plugin avail list")
        if len(items) % 2:
            raise ValueError(f"plugin avail list: {len(items)} elements, expected pairs")
        return cls(tuple((_text(items[i]), _text(items[i + 1])) for i in range(0, len(items), 2)))
