"""``TransformAspect``: a thread looks transforms up and/or publishes them (SPEC §20).

As C++ Fawkes' TransformAspect: ``tf_mode`` chooses what the thread gets —

- ``self.tf_listener``: the application's :class:`~fawkes.tf.Transformer`, filled from every
  ``/tf/...`` interface on the blackboard (one listener per application, shared by all
  threads; its cache length is ``/fawkes/tf/cache_time``, default 10 s);
- ``self.tf_publisher``: a :class:`~fawkes.tf.TransformPublisher` of this thread
  (``send_transform``); with ``tf_frame_id`` set its writer ``/tf/<tf_frame_id>`` is opened
  at initialisation, so a second publisher of the same frame fails there. ``tf_static``
  publishes static transforms.

::

    class OdomThread(Thread, BlockedTimingAspect, TransformAspect):
        wakeup_hook = WakeupHook.SENSOR_PROCESS
        tf_mode = TransformAspectMode.BOTH
        tf_frame_id = "base_link"

        def loop(self) -> None:
            self.tf_publisher.send_transform(
                StampedTransform("odom", "base_link", self.clock.now(), Transform.from_2d(x, y, a)))
            laser_in_map = self.tf_listener.lookup("map", "laser")
"""

from __future__ import annotations

import threading
from enum import Enum
from typing import TYPE_CHECKING, ClassVar

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard
    from fawkes.config.reader import ConfigReader
    from fawkes.core.thread import Thread
    from fawkes.tf.listener import TransformListener
    from fawkes.tf.publisher import TransformPublisher
    from fawkes.tf.transformer import Transformer

__all__ = ["TransformAspect", "TransformAspectIniFin", "TransformAspectMode"]


class TransformAspectMode(Enum):
    """What a :class:`TransformAspect` thread gets (C++ ``TransformAspect::Mode``)."""

    ONLY_LISTENER = "listener"
    """``tf_listener`` only."""
    ONLY_PUBLISHER = "publisher"
    """``tf_publisher`` only."""
    BOTH = "both"
    """``tf_listener`` and ``tf_publisher``."""


class TransformAspect(Aspect):
    """Thread aspect: ``self.tf_listener`` (lookups) and/or ``self.tf_publisher``.

    Attributes:
        tf_mode: A :class:`TransformAspectMode` (default ``ONLY_LISTENER``).
        tf_frame_id: Child frame whose writer is opened at init (publisher modes; optional).
        tf_static: The publisher marks its transforms static.
        tf_listener: The application's transformer (listener modes).
        tf_publisher: This thread's publisher (publisher modes).
    """

    tf_mode: ClassVar[TransformAspectMode] = TransformAspectMode.ONLY_LISTENER
    tf_frame_id: ClassVar[str | None] = None
    tf_static: ClassVar[bool] = False
    tf_listener = AspectResource["Transformer"]("TransformAspect")
    tf_publisher = AspectResource["TransformPublisher"]("TransformAspect")


class TransformAspectIniFin(AspectIniFin):
    """Gives threads the shared transformer and their own publishers.

    Args:
        blackboard: The application's blackboard.
        config: The configuration (``/fawkes/tf/cache_time``).
    """

    aspect = TransformAspect

    def __init__(self, blackboard: BlackBoard, config: ConfigReader | None = None) -> None:
        self._bb = blackboard
        self._config = config
        self._lock = threading.Lock()
        self._transformer: Transformer | None = None
        self._listener: TransformListener | None = None
        self._listening: list[Thread] = []
        self._publishing: dict[int, TransformPublisher] = {}

    @property
    def transformer(self) -> Transformer:
        """The application's transformer (created on first use)."""
        from fawkes.tf.transformer import DEFAULT_CACHE_TIME, Transformer

        with self._lock:
            if self._transformer is None:
                cache = DEFAULT_CACHE_TIME
                if self._config is not None:
                    cache = float(self._config.get_float("/fawkes/tf/cache_time", cache))
                self._transformer = Transformer(cache)
            return self._transformer

    def init(self, thread: Thread) -> None:
        """Hand out the listener and/or publisher the thread's ``tf_mode`` asks for.

        Raises:
            ValueError: For a ``tf_mode`` that is not a TransformAspectMode, or a bad cache
                time.
            WriterActiveError: If ``tf_frame_id`` is published by someone else.
        """
        from fawkes.tf.listener import TransformListener
        from fawkes.tf.publisher import TransformPublisher

        assert isinstance(thread, TransformAspect)
        mode = thread.tf_mode
        if not isinstance(mode, TransformAspectMode):
            raise ValueError(
                f"tf_mode of {thread.name!r} must be a TransformAspectMode, got {mode!r}"
            )
        if mode is not TransformAspectMode.ONLY_PUBLISHER:
            transformer = self.transformer
            with self._lock:
                if self._listener is None:
                    self._listener = TransformListener(self._bb, transformer, owner="tf")
                self._listening.append(thread)
            thread.tf_listener = transformer
        if mode is not TransformAspectMode.ONLY_LISTENER:
            try:
                pub = TransformPublisher(
                    self._bb, thread.name, static=thread.tf_static, frame=thread.tf_frame_id
                )
            except BaseException:
                self._drop_listener(thread)
                raise
            with self._lock:
                self._publishing[id(thread)] = pub
            thread.tf_publisher = pub

    def _drop_listener(self, thread: Thread) -> None:
        listener = None
        with self._lock:
            if any(t is thread for t in self._listening):
                self._listening = [t for t in self._listening if t is not thread]
                if not self._listening:
                    listener, self._listener = self._listener, None
        if listener is not None:
            listener.close()
        thread.__dict__.pop(TransformAspect.tf_listener.key, None)

    def finalize(self, thread: Thread) -> None:
        """Close the thread's publisher; the listener closes with its last user."""
        with self._lock:
            pub = self._publishing.pop(id(thread), None)
        if pub is not None:
            pub.close()
        thread.__dict__.pop(TransformAspect.tf_publisher.key, None)
        self._drop_listener(thread)

    def users(self) -> int:
        """Threads that have a listener or publisher now."""
        with self._lock:
            ids = {id(t) for t in self._listening} | set(self._publishing)
            return len(ids)
