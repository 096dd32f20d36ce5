"""``WebviewServices``: what the web view reads and drives, handed to :func:`create_app`.

The ``webview`` plugin fills it from its thread's aspects; tests may build one directly
from an Application's parts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from fawkes.aspect.webview import WebviewRegistry
from fawkes.blackboard.blackboard import BlackBoard
from fawkes.errors import FawkesError
from fawkes.logging.logger import ComponentLogger, Logger
from fawkes.webview.token import new_token

if TYPE_CHECKING:
    from fawkes.config.configuration import Configuration
    from fawkes.plugin.manager import PluginManager

__all__ = ["ROBOT_VIEW_DEFAULTS", "WebviewServices", "new_token"]

#: Config keys (below ``/webview/robot/``) and defaults of the interfaces the robot view shows.
ROBOT_VIEW_DEFAULTS: dict[str, str] = {
    "pose": "Position3DInterface::Pose",
    "laser": "Laser360Interface::Laser",
    "path": "NavPathInterface::NavPath",
    "navigator": "NavigatorInterface::Navigator",
    # the "set pose" tool sends SetInitialPoseMessage here (as RViz' "2D Pose Estimate")
    "localization": "LocalizationInterface::Localization",
}


@dataclass
class WebviewServices:
    """The parts of an Application the web view uses.

    Attributes:
        blackboard: Where interfaces are listed, read and sent messages to.
        config: The configuration (``Configuration`` API).
        logger: The application's ``fawkes.logging.Logger`` (cache target and listeners).
        plugin_manager: The ``PluginManager``.
        registry: Pages and routes other plugins added (``WebviewAspect``).
        token: The token mutating requests must carry (``Authorization: Bearer <token>``),
            unless ``token_source`` gives it.
        owner: Owner name of the interfaces the web view opens.
        protected_plugins: Plugins the web view refuses to unload or reload (its own).
        statistics: Returns the Application's statistics; None uses the registry's.
        allowed_hosts: Host names besides the bound address that requests may name
            (``/webview/allowed_hosts``; see :class:`fawkes.webview.guard.HostGuard`).
        token_source: Returns the current token (a :class:`~fawkes.webview.token.TokenStore`
            that may be rotated while the web view runs); None: ``token`` is fixed.
    """

    blackboard: BlackBoard
    config: Configuration
    logger: Logger | ComponentLogger
    plugin_manager: PluginManager
    registry: WebviewRegistry = field(default_factory=WebviewRegistry)
    token: str = field(default_factory=new_token)
    owner: str = "webview"
    protected_plugins: Callable[[], set[str]] = field(default=lambda: set())
    statistics: Callable[[], object] | None = None
    allowed_hosts: tuple[str, ...] = ()
    token_source: Callable[[], str] | None = None

    def app_statistics(self) -> object:
        """The Application's statistics, or None if nobody provides them."""
        fn = self.statistics or self.registry.statistics
        return fn() if fn is not None else None

    def root_logger(self) -> Logger:
        """The application's Logger (``logger`` itself, or the Logger a component view is of)."""
        logger = self.logger
        return logger.logger if isinstance(logger, ComponentLogger) else logger

    def current_token(self) -> str:
        """The token mutating requests must carry now."""
        return self.token_source() if self.token_source is not None else self.token

    def redact(self, text: str) -> str:
        """``text`` with the token replaced by ``(token)`` (for log lines shown to anyone)."""
        token = self.current_token()
        return text.replace(token, "(token)") if token and token in text else text

    def redact_record(self, record: dict[str, object]) -> dict[str, object]:
        """A log record dict (``LogRecord.to_dict()``) with the token redacted."""
        message = record.get("message")
        token = self.current_token()
        if isinstance(message, str) and token and token in message:
            return {**record, "message": self.redact(message)}
        return record

    def config_str(self, path: str, default: str) -> str:
        """A string from the configuration, or ``default`` if missing or not a string."""
        try:
            value = self.config.get_value(path, default)
        except (FawkesError, TypeError, ValueError):  # an unreadable key: the default
            return default
        return value if isinstance(value, str) else default
