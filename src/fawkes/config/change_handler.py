"""Change handlers: objects told about configuration changes below a path prefix."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from fawkes.config.values import ConfigValue, check_prefix

__all__ = ["ChangeHandler", "ConfigurationChangeHandler"]


@runtime_checkable
class ChangeHandler(Protocol):
    """What :meth:`Configuration.add_change_handler` accepts.

    Attributes:
        prefix: The handler is called for every path that starts with it (plain string
            prefix: end it with ``/`` to mean one subtree; ``""`` means every path).
    """

    prefix: str

    def config_value_changed(self, path: str, value: ConfigValue) -> None:
        """The value at ``path`` is now ``value`` (set, or a default shows again)."""
        ...

    def config_value_erased(self, path: str) -> None:
        """No value is left at ``path``."""
        ...


class ConfigurationChangeHandler:
    """Base class for change handlers (Fawkes' ``ConfigurationChangeHandler``).

    Override the callbacks you need; the defaults do nothing. Callbacks run in the thread
    that changed the configuration, after the change was committed and without the
    configuration's lock held, so they may read the configuration.

    Args:
        prefix: The path prefix to watch; ``""`` (the default) watches everything.

    Raises:
        ValueError: If ``prefix`` is neither empty nor starts with ``/``.
    """

    def __init__(self, prefix: str = "") -> None:
        self.prefix = check_prefix(prefix)

    def config_value_changed(self, path: str, value: ConfigValue) -> None:
        """Called when the value at ``path`` became ``value``; does nothing by default."""

    def config_value_erased(self, path: str) -> None:
        """Called when no value is left at ``path``; does nothing by default."""
