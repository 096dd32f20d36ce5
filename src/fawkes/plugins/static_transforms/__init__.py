"""``static_transforms``: publishes the static transforms of ``/fawkes/tf/static/...``.

Each configured entry (format in :mod:`fawkes.tf.static` and ``docs/tf.md``) becomes a static
``TransformInterface`` ``/tf/<child_frame>``, written once at load; the data stays on the
blackboard (and reaches remote listeners) until the plugin is unloaded. The demo configures
``base_link -> laser`` this way.
"""

from __future__ import annotations

from fawkes.aspect import ConfigurableAspect, LoggingAspect, TransformAspect, TransformAspectMode
from fawkes.core import OpMode, Thread
from fawkes.errors import ConfigError
from fawkes.plugin import Plugin
from fawkes.tf import StampedTransform, static_transforms_from_config

__all__ = ["StaticTransformsPlugin", "StaticTransformsThread"]


class StaticTransformsThread(Thread, ConfigurableAspect, LoggingAspect, TransformAspect):
    """Publishes the configured static transforms at initialisation; then it only waits.

    Attributes:
        published: The transforms published.
    """

    tf_mode = TransformAspectMode.ONLY_PUBLISHER
    tf_static = True

    def __init__(self) -> None:
        super().__init__("StaticTransformsThread", opmode=OpMode.WAIT_FOR_WAKEUP)
        self.published: list[StampedTransform] = []

    def init(self) -> None:
        """Read ``/fawkes/tf/static/`` and publish every entry.

        Raises:
            ConfigError: For an unusable entry (nothing is published then).
        """
        transforms = static_transforms_from_config(self.config)
        children = [t.child_frame for t in transforms]
        dup = sorted({c for c in children if children.count(c) > 1})
        if dup:
            raise ConfigError(
                f"/fawkes/tf/static: child frame(s) {', '.join(dup)} configured more than once "
                "(a frame has one parent)",
                path="/fawkes/tf/static",
            )
        for tf in transforms:
            self.tf_publisher.send_transform(tf)
        self.published = transforms
        self.logger.log_debug(
            self.name, f"{len(transforms)} static transforms: {', '.join(children) or 'none'}"
        )


class StaticTransformsPlugin(Plugin):
    """Static transforms from the configuration."""

    description = "Publish the static transforms configured below /fawkes/tf/static/"

    def threads(self) -> list[Thread]:
        return [StaticTransformsThread()]


PLUGIN = StaticTransformsPlugin
