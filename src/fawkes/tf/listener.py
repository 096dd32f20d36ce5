"""``TransformListener``: fills a :class:`Transformer` from the blackboard's transforms.

It opens a reader on every ``TransformInterface`` whose id starts with ``/tf/`` — those that
exist and, through a blackboard observer, those created later — and stores each written
transform (the interface timestamp is the transform's time). Works on any blackboard: local,
remote over Zenoh, fawkesnet.

On a local blackboard new interfaces are opened in the observer's callback, so a lookup right
after the first ``send_transform`` sees it. Other blackboards call observers from their
network threads, where opening an interface (a request to the peer) must not happen: there a
daemon worker opens them.
"""

from __future__ import annotations

import logging
import queue
import threading
from typing import Any

from fawkes._service import Service
from fawkes.blackboard import (
    BBIL_FLAG_DATA,
    BlackBoardInterfaceListener,
    BlackBoardInterfaceObserver,
    LocalBlackBoard,
    OwnedBlackBoard,
)
from fawkes.errors import FawkesError
from fawkes.interface import Interface
from fawkes.interfaces import TransformInterface
from fawkes.tf.publisher import TF_ID_PREFIX
from fawkes.tf.transformer import Transformer
from fawkes.tf.types import StampedTransform, Transform

__all__ = ["TransformListener", "stamped_from_interface"]

_log = logging.getLogger(__name__)
_TYPE = "TransformInterface"
_PATTERN = TF_ID_PREFIX + "*"


def stamped_from_interface(iface: Any) -> StampedTransform | None:
    """The transform a ``TransformInterface`` holds (its data as last read).

    Returns:
        None if it holds no usable transform (never written, missing frame names, a zero
        quaternion).
    """
    if iface.timestamp().is_zero() or not iface.frame or not iface.child_frame:
        return None
    try:
        tf = Transform.create(iface.translation, iface.rotation)
    except ValueError:
        return None
    return StampedTransform(
        iface.frame, iface.child_frame, iface.timestamp(), tf, bool(iface.static_transform)
    )


class _DataListener(BlackBoardInterfaceListener):
    def __init__(self, owner: TransformListener, iface: Interface) -> None:
        super().__init__(f"tf listener {iface.id()}")
        self._owner = owner
        self.bbil_add_data_interface(iface)

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        self._owner._take(iface)


class _Observer(BlackBoardInterfaceObserver):
    def __init__(self, owner: TransformListener) -> None:
        super().__init__()
        self._owner = owner
        self.bbio_add_observed_create(_TYPE, _PATTERN)

    def bb_interface_created(self, type: str, id: str) -> None:
        self._owner._created(id)


class TransformListener:
    """Keeps a :class:`Transformer` up to date with every ``/tf/...`` interface.

    Args:
        blackboard: The blackboard to listen on.
        transformer: The tree to fill (None: a new one with the default cache time).
        owner: Owner name of the readers.

    Attributes:
        transformer: The tree being filled; look transforms up there.
    """

    def __init__(
        self, blackboard: Any, transformer: Transformer | None = None, owner: str = "tf"
    ) -> None:
        self._bb = blackboard
        self.transformer = transformer if transformer is not None else Transformer()
        self._owner = owner
        self._lock = threading.Lock()
        self._readers: dict[str, tuple[Interface, _DataListener]] = {}
        self._closed = False
        inner = blackboard
        while isinstance(inner, OwnedBlackBoard):
            inner = inner.blackboard
        self._inline = isinstance(inner, LocalBlackBoard)
        self._queue: queue.SimpleQueue[str | None] = queue.SimpleQueue()
        self._worker: Service | None = None
        if not self._inline:
            self._worker = Service("tf-listener", self._work, wake=lambda: self._queue.put(None))
            self._worker.start()
        self._observer = _Observer(self)
        blackboard.register_observer(self._observer)
        for info in blackboard.list(_TYPE, _PATTERN):
            self._open(info.id)

    # ------------------------------------------------------------------ internals

    def _created(self, ident: str) -> None:
        if self._inline:
            self._open(ident)
        else:
            self._queue.put(ident)

    def _work(self) -> None:
        while True:
            ident = self._queue.get()
            if ident is None:
                return
            self._open(ident)

    def _open(self, ident: str) -> None:
        with self._lock:
            if self._closed or ident in self._readers:
                return
            try:
                iface = self._bb.open_for_reading(TransformInterface, ident, self._owner)
            except FawkesError as e:  # a peer that went away, another definition: skip it
                _log.debug("tf listener: cannot open %s: %s", ident, e)
                return
            listener = _DataListener(self, iface)
            self._readers[ident] = (iface, listener)
        self._bb.register_listener(listener, BBIL_FLAG_DATA)
        self._take(iface)

    def _take(self, iface: Interface) -> None:
        try:
            iface.read()
        except FawkesError:  # invalid (peer gone): nothing to take
            return
        tf = stamped_from_interface(iface)
        if tf is not None:
            try:
                self.transformer.set_transform(tf, authority=iface.writer())
            except ValueError as e:
                _log.debug("tf listener: %s: %s", iface.uid(), e)

    # ------------------------------------------------------------------ public

    def interfaces(self) -> list[str]:
        """The ids of the ``TransformInterface`` instances read now."""
        with self._lock:
            return sorted(self._readers)

    def close(self) -> None:
        """Unregister, close every reader and stop the worker (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            readers = list(self._readers.values())
            self._readers.clear()
        try:
            self._bb.unregister_observer(self._observer)
        except Exception:  # noqa: BLE001 - cleanup: logged, the rest is still released
            _log.debug("tf listener: unregistering the observer failed", exc_info=True)
        for iface, listener in readers:
            try:
                self._bb.unregister_listener(listener)
                if iface.is_valid():
                    self._bb.close(iface)
            except Exception:  # noqa: BLE001 - cleanup: logged, the rest is still released
                _log.debug("tf listener: closing %s failed", iface.uid(), exc_info=True)
        if self._worker is not None:
            self._worker.stop()
            self._worker = None

    def __enter__(self) -> TransformListener:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
