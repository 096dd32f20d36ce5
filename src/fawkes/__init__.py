"""fawkes-py: the Fawkes robot software framework in Python.

Plugins of threads in one process, aspects that hand them framework services, a blackboard
of typed interfaces (one writer, many readers, message queues), a sense-think-act main loop,
a configuration database, logging, and tools to look into a running robot.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
