"""``NetworkAspect``: gives a thread the application's network hub (SPEC §15).

The thread gets ``self.network``, the :class:`~fawkes.net.NetworkHub` of its application:
``self.network.session`` is the hub's Zenoh session (declare publishers, subscribers,
queryables on it), ``self.network.keys`` the instance's key expressions and
``self.network.instance_name`` its name. The hub is started when the first such thread is
initialised, if the application has not started it yet. A thread with this aspect cannot be
initialised when the network is disabled (``/fawkes/network/enable`` false) or the hub cannot
start.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource
from fawkes.errors import NetworkError

if TYPE_CHECKING:
    from fawkes.core.thread import Thread
    from fawkes.net.hub import NetworkHub

__all__ = ["NetworkAspect", "NetworkAspectIniFin"]


class NetworkAspect(Aspect):
    """Thread aspect: the network hub as ``self.network`` (its session: ``.session``)."""

    network = AspectResource["NetworkHub"]("NetworkAspect")


class NetworkAspectIniFin(AspectIniFin):
    """Hands each thread the hub that ``provider()`` returns (None: the network is off)."""

    aspect = NetworkAspect

    def __init__(self, provider: Callable[[], NetworkHub | None]) -> None:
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
