"""``AspectProviderAspect``: a plugin adds new aspects at run time.

The thread lists initialisers (:class:`~fawkes.aspect.aspect.AspectIniFin` objects) in
``aspect_provider_inifins``; they are registered with the aspect manager when the thread is
initialised and unregistered when it is finalised. While other threads use a provided
aspect, the provider cannot be finalised (its plugin cannot be unloaded).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectManager

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["AspectProviderAspect", "AspectProviderAspectIniFin"]


class AspectProviderAspect(Aspect):
    """Thread aspect: provides the aspects of ``aspect_provider_inifins``."""

    aspect_provider_inifins: Sequence[AspectIniFin] = ()


class AspectProviderAspectIniFin(AspectIniFin):
    """Registers and unregisters provided aspects."""

    aspect = AspectProviderAspect

    def __init__(self, manager: AspectManager) -> None:
        self._manager = manager

    def init(self, thread: Thread) -> None:
        """Register every provided initialiser (all or none)."""
        assert isinstance(thread, AspectProviderAspect)
        done: list[AspectIniFin] = []
        try:
            for inifin in thread.aspect_provider_inifins:
                self._manager.register_inifin(inifin)
                done.append(inifin)
        except Exception:
            for inifin in done:
                self._manager.unregister_inifin(inifin.aspect)
            raise

    def prepare_finalize(self, thread: Thread) -> bool:
        """Refuse while a provided aspect is in use."""
        assert isinstance(thread, AspectProviderAspect)
        return not any(self._manager.threads_with(i.aspect) for i in thread.aspect_provider_inifins)

    def finalize(self, thread: Thread) -> None:
        """Unregister the provided initialisers."""
        assert isinstance(thread, AspectProviderAspect)
        for inifin in thread.aspect_provider_inifins:
            if self._manager.inifin(inifin.aspect) is inifin:
                self._manager.unregister_inifin(inifin.aspect)
