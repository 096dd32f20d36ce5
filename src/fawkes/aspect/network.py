"""``NetworkAspect``: gives a thread the application's network hub (SPEC §15).

The thread gets ``self.network``, the :class:`~fawkes.net.NetworkHub` of its application
(typed here as the :class:`NetworkPresence` it offers: ``fawkes.aspect`` sits below
``fawkes.net`` and does not import it):
``self.network.session`` is the hub's Zenoh session (declare publishers, subscribers,
queryables on it), ``self.network.keys`` the instance's key expressions and
``self.network.instance_name`` its name. The hub is started when the first such thread is
initialised, if the application has not started it yet. A thread with this aspect cannot be
initialised when the network is disabled (``/fawkes/network/enable`` false) or the hub cannot
start.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource
from fawkes.errors import NetworkError

if TYPE_CHECKING:
    import zenoh

    from fawkes.core.thread import Thread

__all__ = ["InstanceKeys", "NetworkAspect", "NetworkAspectIniFin", "NetworkPresence"]


class InstanceKeys(Protocol):
    """The key expressions of one instance (:class:`fawkes.net.keys.Keys` is one)."""

    @property
    def instance(self) -> str:
        """The instance name."""
        ...

    @property
    def base(self) -> str:
        """``fawkes/<instance>``: the prefix of every key of the instance."""
        ...


class NetworkPresence(Protocol):
    """What a ``NetworkAspect`` thread gets: the application's :class:`~fawkes.net.NetworkHub`."""

    @property
    def instance_name(self) -> str:
        """The instance name (the second chunk of every key)."""
        ...

    @property
    def keys(self) -> InstanceKeys:
        """The instance's key expressions."""
        ...

    @property
    def session(self) -> zenoh.Session:
        """The hub's Zenoh session (declare publishers, subscribers, queryables on it)."""
        ...

    def start(self) -> None:
        """Start the hub if it is not running (idempotent)."""
        ...


class NetworkAspect(Aspect):
    """Thread aspect: the network hub as ``self.network`` (its session: ``.session``)."""

    network = AspectResource[NetworkPresence]("NetworkAspect")


class NetworkAspectIniFin(AspectIniFin):
    """Hands each thread the hub that ``provider()`` returns (None: the network is off)."""

    aspect = NetworkAspect

    def __init__(self, provider: Callable[[], NetworkPresence | None]) -> None:
        self._provider = provider
        self._users = 0

    def init(self, thread: Thread) -> None:
        """Give the thread the (running) hub.

        Raises:
            NetworkError: If the network is disabled or the hub cannot start.
        """
        assert isinstance(thread, NetworkAspect)
        hub = self._provider()
        if hub is None:
            raise NetworkError(
                "the network is disabled (/fawkes/network/enable is false, or its "
                "configuration is unusable: see the log)"
            )
        hub.start()
        thread.network = hub
        self._users += 1

    def finalize(self, thread: Thread) -> None:
        """Take the hub away again."""
        assert isinstance(thread, NetworkAspect)
        if thread.__dict__.pop(NetworkAspect.network.key, None) is not None:
            self._users -= 1

    def users(self) -> int:
        """Threads that have the hub now."""
        return self._users
