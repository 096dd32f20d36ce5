"""Aspects: mixins that give a thread framework services, and the manager that wires them.

A thread declares what it needs by its bases (``class T(Thread, BlackBoardAspect,
LoggingAspect)``). For every aspect class there is one *initialiser/finaliser*
(:class:`AspectIniFin`) registered with the :class:`AspectManager`; before a thread's
``init()`` the manager initialises all its aspects in the order of its bases, after
``finalize()`` it finalises them in reverse. Either all aspects and ``init()`` succeed, or
what was initialised is finalised again and the thread never starts (Fawkes' soft
guarantees).

Adding an aspect is local: a mixin class, an ``AspectIniFin`` subclass, and one
``register_inifin`` call where the resource lives (or an ``AspectProviderAspect`` plugin).
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING, Generic, TypeVar, overload

from fawkes._logroute import LogRoute, assign
from fawkes.errors import (
    AspectNotInitializedError,
    CannotFinalizeThreadError,
    CannotInitializeThreadError,
)

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["Aspect", "AspectIniFin", "AspectManager", "AspectResource", "aspects_of"]

_log = logging.getLogger("fawkes.aspect")

T = TypeVar("T")


class Aspect:
    """Base of every aspect mixin (a marker; aspects take no constructor arguments)."""


class AspectResource(Generic[T]):
    """A thread attribute an aspect provides (``self.blackboard``, ``self.config``…).

    Reading it before the aspect is initialised raises
    :class:`~fawkes.errors.AspectNotInitializedError`, which is also an ``AttributeError`` so
    ``hasattr(thread, "blackboard")`` stays False until then.
    """

    def __init__(self, aspect: str) -> None:
        self.aspect = aspect
        self.name = ""
        self.key = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.key = f"_aspect_res_{name}"

    @overload
    def __get__(self, obj: None, objtype: type | None = None) -> AspectResource[T]: ...
    @overload
    def __get__(self, obj: object, objtype: type | None = None) -> T: ...
    def __get__(self, obj: object | None, objtype: type | None = None) -> object:
        if obj is None:
            return self
        try:
            return obj.__dict__[self.key]
        except KeyError:
            tname = getattr(obj, "name", type(obj).__name__)
            raise AspectNotInitializedError(
                f"{self.name} of thread {tname!r} is not available: {self.aspect} is not "
                "initialised (it is set up when the thread is added, before init())",
                thread=tname,
            ) from None

    def __set__(self, obj: object, value: T) -> None:
        obj.__dict__[self.key] = value

    def __delete__(self, obj: object) -> None:
        obj.__dict__.pop(self.key, None)


def aspects_of(thread: object) -> list[type[Aspect]]:
    """The aspect classes of a thread in the order of its bases (its MRO).

    An aspect class is one that derives from :class:`Aspect` directly; classes that merely
    combine aspects (the thread class itself, a user's base with several aspects) are not.
    """
    return [c for c in type(thread).__mro__ if Aspect in c.__bases__]


class AspectIniFin:
    """Initialiser/finaliser of one aspect class.

    Subclasses set ``aspect`` and override :meth:`init` and :meth:`finalize`, and if they
    must, :meth:`prepare_finalize` (False keeps the thread) and :meth:`check` (a constraint
    across threads, raising an exception to refuse).

    Attributes:
        aspect: The aspect class this initialises.
    """

    aspect: type[Aspect] = Aspect

    @property
    def name(self) -> str:
        """The aspect's name (its class name)."""
        return self.aspect.__name__

    def init(self, thread: Thread) -> None:
        """Give ``thread`` the aspect's resource; raise to refuse the thread."""

    def prepare_finalize(self, thread: Thread) -> bool:
        """Whether ``thread`` may be finalised now (False vetoes, e.g. a dependency)."""
        return True

    def finalize(self, thread: Thread) -> None:
        """Take the resource away again; called in reverse order after ``finalize()``."""

    def detach(self, thread: Thread) -> None:
        """Stop involving ``thread`` in the main loop, keeping its resource.

        Called for a thread the framework gives up on (its ``loop()`` does not end at an
        unload, or its ``init()`` does not return in time): the loop must never wait for it
        again, while the thread may still use what the aspect gave it. The default does
        nothing; aspects that register threads with the main loop unregister them here.
        """

    def users(self) -> int:
        """Threads that currently have this aspect initialised (for provider checks)."""
        return 0


class AspectManager:
    """Registry of aspect initialisers; initialises and finalises threads' aspects.

    Attributes:
        log_route: The Logger the framework records of every thread initialised here go
            to (:mod:`fawkes._logroute`; the Application sets its own), or None.
    """

    def __init__(self) -> None:
        self.log_route: LogRoute | None = None
        self._lock = threading.RLock()
        self._inifins: dict[type[Aspect], AspectIniFin] = {}
        self._threads: dict[type[Aspect], list[Thread]] = {}

    # ------------------------------------------------------------------ registry

    def register_inifin(self, inifin: AspectIniFin) -> None:
        """Make the aspect ``inifin.aspect`` available.

        Raises:
            ValueError: If an initialiser for that aspect is registered already.
        """
        with self._lock:
            if inifin.aspect in self._inifins:
                raise ValueError(f"aspect {inifin.name} has an initialiser already")
            self._inifins[inifin.aspect] = inifin
            self._threads.setdefault(inifin.aspect, [])

    def unregister_inifin(self, aspect: type[Aspect]) -> None:
        """Remove the aspect's initialiser.

        Raises:
            CannotFinalizeThreadError: If threads still use the aspect.
        """
        with self._lock:
            users = self._threads.get(aspect, [])
            if users:
                raise CannotFinalizeThreadError(
                    f"aspect {aspect.__name__} is still used by {', '.join(t.name for t in users)}"
                )
            self._inifins.pop(aspect, None)
            self._threads.pop(aspect, None)

    def has_aspect(self, aspect: type[Aspect]) -> bool:
        """True if an initialiser for ``aspect`` is registered."""
        return aspect in self._inifins

    def threads_with(self, aspect: type[Aspect]) -> list[Thread]:
        """The threads whose ``aspect`` is initialised now."""
        with self._lock:
            return list(self._threads.get(aspect, []))

    def inifin(self, aspect: type[Aspect]) -> AspectIniFin | None:
        """The initialiser of ``aspect``, or None."""
        return self._inifins.get(aspect)

    # ------------------------------------------------------------------ threads

    def init_thread(self, thread: Thread) -> None:
        """Initialise every aspect of ``thread`` in base order (all or none).

        Raises:
            CannotInitializeThreadError: Naming the thread and aspect, with the cause chained.
        """
        done: list[AspectIniFin] = []
        assign(thread, self.log_route)  # its Python thread logs for this application
        with self._lock:
            for aspect in aspects_of(thread):
                inifin = self._inifins.get(aspect)
                if inifin is None:
                    self._rollback(thread, done)
                    raise CannotInitializeThreadError(
                        f"thread {thread.name!r}: no initialiser for aspect {aspect.__name__} "
                        "(is the subsystem providing it running?)",
                        thread=thread.name,
                        aspect=aspect.__name__,
                    )
                try:
                    inifin.init(thread)
                except Exception as e:
                    self._rollback(thread, done)
                    raise CannotInitializeThreadError(
                        f"thread {thread.name!r}: aspect {aspect.__name__} failed: {e}",
                        thread=thread.name,
                        aspect=aspect.__name__,
                    ) from e
                done.append(inifin)
                self._threads[aspect].append(thread)

    def _rollback(self, thread: Thread, done: list[AspectIniFin]) -> None:
        for inifin in reversed(done):
            self._threads[inifin.aspect] = [
                t for t in self._threads[inifin.aspect] if t is not thread
            ]
            try:
                inifin.finalize(thread)
            except Exception:  # noqa: BLE001 - aspect (plugin) code in a rollback: logged, the rollback goes on
                _log.exception(
                    "finalising aspect %s of %r during rollback failed", inifin.name, thread.name
                )

    def prepare_finalize(self, thread: Thread) -> str | None:
        """None if every aspect lets ``thread`` go, else the name of the refusing aspect."""
        with self._lock:
            for aspect in reversed(aspects_of(thread)):
                inifin = self._inifins.get(aspect)
                if inifin is not None and not inifin.prepare_finalize(thread):
                    return aspect.__name__
        return None

    def detach_thread(self, thread: Thread) -> None:
        """Detach an abandoned ``thread`` from the main loop (every aspect's ``detach``).

        Errors are logged; every aspect is asked.
        """
        with self._lock:
            for aspect in reversed(aspects_of(thread)):
                inifin = self._inifins.get(aspect)
                if inifin is None:
                    continue
                try:
                    inifin.detach(thread)
                except Exception:  # noqa: BLE001 - aspect (plugin) code: logged, the other aspects still detach
                    _log.exception("detaching %r from aspect %s failed", thread.name, inifin.name)

    def finalize_thread(self, thread: Thread) -> None:
        """Finalise every aspect of ``thread`` in reverse base order.

        Every aspect is finalised even if one raises; the first error is raised afterwards.

        Raises:
            CannotFinalizeThreadError: If an aspect's finaliser raised.
        """
        first: Exception | None = None
        failed = ""
        with self._lock:
            for aspect in reversed(aspects_of(thread)):
                inifin = self._inifins.get(aspect)
                users = self._threads.get(aspect)
                if inifin is None or users is None or all(t is not thread for t in users):
                    continue
                self._threads[aspect] = [t for t in users if t is not thread]
                try:
                    inifin.finalize(thread)
                except Exception as e:  # noqa: BLE001 - aspect (plugin) code: logged and reported, the others still finalise
                    _log.exception("finalising aspect %s of %r failed", inifin.name, thread.name)
                    if first is None:
                        first, failed = e, inifin.name
        if first is not None:
            raise CannotFinalizeThreadError(
                f"thread {thread.name!r}: finalising aspect {failed} failed: {first}",
                thread=thread.name,
            ) from first
