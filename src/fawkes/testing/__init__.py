"""Test support for plugin authors: a harness on a real Application, and a fake clock.

:class:`Harness` runs threads or a plugin with all their aspects, the inline executor and a
:class:`FakeClock`; ``step()`` runs iterations deterministically in the test's thread::

    from fawkes.testing import Harness

    def test_my_plugin() -> None:
        with Harness(MyPlugin, tick=0.1) as h:
            h.step(3)
            assert h.read("TestInterface::out").test_int == 3

See ``docs/testing.md`` for a complete example.
"""

from fawkes.testing.clock import FakeClock
from fawkes.testing.harness import Harness, plugin_name_of
from fawkes.testing.wait import wait_until

__all__ = ["FakeClock", "Harness", "plugin_name_of", "wait_until"]
