"""Coordinate frames and transforms (SPEC §20), in the spirit of tf2 and C++ Fawkes' tf.

- :class:`Transformer`: the transform tree with a time-buffered cache per link (default 10 s),
  lookups through the tree at a time with interpolation (slerp for the rotation) and clear
  errors (:class:`~fawkes.errors.UnknownFrameError`, :class:`~fawkes.errors.ConnectivityError`,
  :class:`~fawkes.errors.ExtrapolationError`); :meth:`Transformer.transforms` gives the newest
  transform of every link.
- :class:`TransformPublisher` writes transforms to ``TransformInterface`` instances with ids
  ``/tf/<child>``; :class:`TransformListener` fills a transformer from them (on any
  blackboard: local, remote, synced or replayed).
- :func:`static_transforms_from_config` reads ``/fawkes/tf/static/...``.
- Threads use :class:`fawkes.aspect.TransformAspect` (``tf_listener``, ``tf_publisher``).
"""

from fawkes.tf.listener import TransformListener, stamped_from_interface
from fawkes.tf.publisher import TF_ID_PREFIX, TransformPublisher, tf_interface_id
from fawkes.tf.static import STATIC_PREFIX, static_transforms_from_config
from fawkes.tf.transformer import DEFAULT_CACHE_TIME, TimeArg, Transformer
from fawkes.tf.types import (
    IDENTITY_ROTATION,
    Quaternion,
    StampedTransform,
    Transform,
    Vector3,
    quaternion_from_rpy,
    quaternion_from_yaw,
    quaternion_multiply,
    quaternion_normalize,
    quaternion_rotate,
    quaternion_to_yaw,
    slerp,
)

__all__ = [
    "DEFAULT_CACHE_TIME",
    "IDENTITY_ROTATION",
    "STATIC_PREFIX",
    "TF_ID_PREFIX",
    "Quaternion",
    "StampedTransform",
    "TimeArg",
    "Transform",
    "TransformListener",
    "TransformPublisher",
    "Transformer",
    "Vector3",
    "quaternion_from_rpy",
    "quaternion_from_yaw",
    "quaternion_multiply",
    "quaternion_normalize",
    "quaternion_rotate",
    "quaternion_to_yaw",
    "slerp",
    "stamped_from_interface",
    "static_transforms_from_config",
    "tf_interface_id",
]
