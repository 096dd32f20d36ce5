"""``TransformPublisher``: writes transforms to the blackboard as ``TransformInterface``.

Each child frame has its own interface with id ``/tf/<child>`` (as C++ Fawkes' tf library),
opened for writing on the first transform of that child. Because transforms are ordinary
interfaces they travel over every blackboard path — Zenoh, fawkesnet, bbsync, recordings —
and any :class:`~fawkes.tf.TransformListener` (in this instance or another) picks them up.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING

from fawkes.clock import Time
from fawkes.interfaces import TransformInterface
from fawkes.tf.types import StampedTransform, Transform

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard

__all__ = ["TF_ID_PREFIX", "TransformPublisher", "tf_interface_id"]

TF_ID_PREFIX = "/tf/"
"""Interface ids of transforms are this prefix plus the child frame."""

_MAX_FRAME = 60  # id limit 64 minus the prefix; the interface's string fields hold 63


def tf_interface_id(child_frame: str) -> str:
    """The ``TransformInterface`` id that carries the transforms of ``child_frame``.

    Raises:
        ValueError: For an empty frame name or one longer than 60 characters.
    """
    if not isinstance(child_frame, str) or not child_frame:
        raise ValueError(f"frame name must be a non-empty string, got {child_frame!r}")
    if len(child_frame) > _MAX_FRAME:
        raise ValueError(
            f"frame name {child_frame!r} is longer than {_MAX_FRAME} characters "
            "(the interface id /tf/<frame> holds 64)"
        )
    return TF_ID_PREFIX + child_frame


class TransformPublisher:
    """Publishes transforms of one or more child frames.

    Args:
        blackboard: Where the ``TransformInterface`` writers are opened.
        owner: Owner name of the writers (None: the calling thread's name).
        static: Mark every published transform static (``static_transform`` True).
        frame: A child frame to open the writer for at once (C++: the aspect's frame id), so
            an id conflict shows at start-up and readers see the interface early.

    Raises:
        WriterActiveError: If ``frame`` is given and someone else writes its transforms.
    """

    def __init__(
        self,
        blackboard: BlackBoard,
        owner: str | None = None,
        *,
        static: bool = False,
        frame: str | None = None,
    ) -> None:
        self._bb = blackboard
        self._owner = owner
        self.static = static
        self._writers: dict[str, TransformInterface] = {}
        self._lock = threading.Lock()
        self.sent = 0
        if frame:
            self._writer(frame)

    def _writer(self, child: str) -> TransformInterface:
        w = self._writers.get(child)
        if w is None:
            w = self._bb.open_for_writing(TransformInterface, tf_interface_id(child), self._owner)
            self._writers[child] = w
        return w

    def send_transform(
        self,
        tf: StampedTransform | Transform,
        stamp: Time | None = None,
        frame: str | None = None,
        child_frame: str | None = None,
    ) -> None:
        """Publish one transform.

        Either ``send_transform(stamped)`` or, as C++ also allows,
        ``send_transform(transform, stamp, frame, child_frame)``. A zero (or missing) stamp
        takes the blackboard clock's time at the write.

        Raises:
            ValueError: For missing or too long frame names, or a frame that is its own
                parent.
            WriterActiveError: If someone else publishes this child frame.
        """
        if isinstance(tf, Transform):
            if not frame or not child_frame:
                raise ValueError("send_transform(transform, ...) needs frame and child_frame")
            tf = StampedTransform(frame, child_frame, stamp or Time(), tf, self.static)
        if not tf.frame or len(tf.frame) > 63:
            raise ValueError(f"parent frame name {tf.frame!r} must have 1..63 characters")
        if tf.frame == tf.child_frame:
            raise ValueError(f"transform from frame {tf.frame!r} to itself")
        with self._lock:
            w = self._writer(tf.child_frame)
            w.frame = tf.frame
            w.child_frame = tf.child_frame
            w.static_transform = bool(tf.static or self.static)
            w.translation = tf.translation
            w.rotation = tf.rotation
            if tf.stamp.is_zero():
                w.set_auto_timestamping(True)
            else:
                w.set_auto_timestamping(False)
                w.set_timestamp(tf.stamp)
            w.write()
            self.sent += 1

    def send(
        self,
        frame: str,
        child_frame: str,
        translation: Sequence[float] = (0.0, 0.0, 0.0),
        rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
        stamp: Time | None = None,
    ) -> None:
        """Publish ``frame -> child_frame`` from plain sequences (see :meth:`send_transform`)."""
        self.send_transform(
            StampedTransform(
                frame,
                child_frame,
                stamp or Time(),
                Transform.create(translation, rotation),
                self.static,
            )
        )

    def frames(self) -> list[str]:
        """The child frames this publisher writes."""
        with self._lock:
            return sorted(self._writers)

    def close(self) -> None:
        """Close every writer (idempotent)."""
        with self._lock:
            writers, self._writers = list(self._writers.values()), {}
        for w in writers:
            if w.is_valid():
                self._bb.close(w)
