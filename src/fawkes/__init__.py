"""fawkes-py: the Fawkes robot software framework in Python.

Plugins of threads in one process, aspects that hand them framework services, a blackboard
of typed interfaces (one writer, many readers, message queues), a sense-think-act main loop,
a configuration database, logging, and tools to look into a running robot.

The :class:`Application` wires it all together; everything else lives in the subpackages
named after Fawkes' libraries (``fawkes.blackboard``, ``fawkes.core``, ``fawkes.aspect``…).
"""

from typing import TYPE_CHECKING

__version__ = "0.1.0"

__all__ = ["Application", "__version__"]

if TYPE_CHECKING:
    from fawkes.app import Application


def __getattr__(name: str) -> object:
    # Lazy, so `import fawkes.interface` does not pull in the whole application stack.
    if name == "Application":
        from fawkes.app import Application

        return Application
    raise AttributeError(f"module 'fawkes' has no attribute {name!r}")
