"""The one exception hierarchy of fawkes-py.

Every error the framework raises on purpose derives from :class:`FawkesError`, so
``except FawkesError`` catches all of them. Some classes also derive from the builtin
that a Python programmer would expect (``KeyError``, ``TypeError``, ``ConnectionError``,
``AttributeError``) so idiomatic code keeps working::

    FawkesError
    ├── InterfaceError
    │   ├── InterfaceDefinitionError        bad XML / Python definition (.source, .line)
    │   ├── InterfaceNotFoundError          unknown type name (.type_name)
    │   ├── InterfaceVersionMismatchError   same type, other hash (.uid)
    │   ├── InterfaceWriteDeniedError       writer-only operation on a reader (.uid)
    │   ├── InterfaceInvalidError           instance closed or its connection died (.uid)
    │   ├── MessageEnqueueError             enqueue on a writer instance (.uid)
    │   ├── InvalidMessageError             message of another interface type (.uid)
    │   ├── MessageAlreadyQueuedError       the message object is queued already
    │   └── UnknownTypeError                unknown message or enum name
    ├── BlackBoardError
    │   ├── WriterActiveError               second writer for a uid (.uid, .writer)
    │   ├── NoWritingInstanceError          enqueue without a writer (.uid)
    │   ├── BlackBoardOutOfMemoryError      shared memory exhausted
    │   └── SharedMemoryError               a shared-memory block or channel failed (.segment)
    ├── ThreadError                         (.thread)
    │   ├── CannotInitializeThreadError     (.aspect, .__cause__)
    │   ├── CannotFinalizeThreadError
    │   ├── AspectNotInitializedError       also AttributeError
    │   └── DependencyViolationError
    ├── SyncPointError                      (.syncpoint, .component)
    │   ├── SyncPointInvalidIdentifierError
    │   ├── SyncPointInvalidComponentError  empty component name
    │   ├── SyncPointNotRegisteredError     emit/unregister by a non-emitter
    │   ├── SyncPointAlreadyRegisteredError
    │   ├── SyncPointMultipleWaitCallsError waiting twice at once
    │   ├── SyncPointReleasedByOwnerError   release of a syncpoint not held
    │   └── SyncPointTimeoutError           wait timed out (.late_emitters)
    ├── PluginError                         (.plugin)
    │   ├── PluginNotFoundError
    │   ├── PluginLoadError
    │   └── PluginUnloadError
    ├── ConfigError                         (.path)
    │   ├── ConfigEntryNotFoundError        also KeyError
    │   ├── ConfigTypeMismatchError         also TypeError
    │   └── ConfigValueError                also ValueError
    ├── NetworkError                        also ConnectionError
    │   └── AccessDeniedError               a network peer may not do this (.what)
    ├── TransformError                      (.target, .source)
    │   ├── UnknownFrameError               a frame nobody published (.frame), also LookupError
    │   ├── ConnectivityError               the frames are in disconnected trees
    │   └── ExtrapolationError              time outside the buffered range (.time, .earliest,
    │                                       .latest)
    ├── ControlError                        a control request failed in the instance (.kind)
    ├── ApplicationStateError               not possible in the app's state (.state), also
    │                                       RuntimeError
    └── SkillError                          behaviour engine (.skill)
        ├── SkillDefinitionError            a skill class is malformed (unknown state ...)
        └── SkillStringError                bad skill string: syntax, unknown skill, bad argument

Messages say what was wrong and with which value, e.g.
``interface TestInterface::A already has a writer (owner 'MotorThread')``.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "AccessDeniedError",
    "ApplicationStateError",
    "AspectNotInitializedError",
    "BlackBoardError",
    "BlackBoardOutOfMemoryError",
    "CannotFinalizeThreadError",
    "CannotInitializeThreadError",
    "ConfigEntryNotFoundError",
    "ConfigError",
    "ConfigTypeMismatchError",
    "ConfigValueError",
    "ConnectivityError",
    "ControlError",
    "DependencyViolationError",
    "ExtrapolationError",
    "FawkesError",
    "InterfaceDefinitionError",
    "InterfaceError",
    "InterfaceInvalidError",
    "InterfaceNotFoundError",
    "InterfaceVersionMismatchError",
    "InterfaceWriteDeniedError",
    "InvalidMessageError",
    "MessageAlreadyQueuedError",
    "MessageEnqueueError",
    "NetworkError",
    "NoWritingInstanceError",
    "PluginError",
    "PluginLoadError",
    "PluginNotFoundError",
    "PluginUnloadError",
    "SharedMemoryError",
    "SkillDefinitionError",
    "SkillError",
    "SkillStringError",
    "SyncPointAlreadyRegisteredError",
    "SyncPointError",
    "SyncPointInvalidComponentError",
    "SyncPointInvalidIdentifierError",
    "SyncPointMultipleWaitCallsError",
    "SyncPointNotRegisteredError",
    "SyncPointReleasedByOwnerError",
    "SyncPointTimeoutError",
    "ThreadError",
    "TransformError",
    "UnknownFrameError",
    "UnknownTypeError",
]


class FawkesError(Exception):
    """Root of every error raised by fawkes-py."""


# --------------------------------------------------------------------------- interfaces


class InterfaceError(FawkesError):
    """An interface was defined or used wrongly.

    Attributes:
        uid: The interface uid (``"Type::id"``) concerned, if any.
    """

    def __init__(self, message: str, *, uid: str | None = None) -> None:
        super().__init__(message)
        self.uid = uid


class InterfaceDefinitionError(InterfaceError):
    """An interface definition (XML or Python) is invalid.

    Attributes:
        source: The file name, ``"<bytes>"`` or the Python class name.
        line: The line of the problem in the source, or None if unknown.
        problem: The problem alone, without source and line.
    """

    def __init__(self, source: str, problem: str, line: int | None = None) -> None:
        where = f"{source}:{line}" if line is not None else source
        super().__init__(f"{where}: {problem}")
        self.source = source
        self.line = line
        self.problem = problem


class InterfaceNotFoundError(InterfaceError):
    """No interface type of that name is known (registry or blackboard).

    Attributes:
        type_name: The name that was looked up.
    """

    def __init__(self, message: str, *, type_name: str | None = None, uid: str | None = None):
        super().__init__(message, uid=uid)
        self.type_name = type_name


class InterfaceVersionMismatchError(InterfaceError):
    """An interface of that uid exists with another definition (hash)."""


class InterfaceWriteDeniedError(InterfaceError):
    """A writer-only operation was attempted on a reading instance."""


class InterfaceInvalidError(InterfaceError):
    """The instance is no longer valid (closed, or its connection died)."""


class MessageEnqueueError(InterfaceError):
    """A message was enqueued on a writing instance (only readers enqueue)."""


class InvalidMessageError(InterfaceError):
    """The message does not belong to the interface it was enqueued on."""


class MessageAlreadyQueuedError(InterfaceError):
    """The message object is already enqueued; enqueue a copy instead."""


class UnknownTypeError(InterfaceError):
    """An unknown message type or enum name was asked for."""


# --------------------------------------------------------------------------- blackboard


class BlackBoardError(FawkesError):
    """A blackboard rule was violated.

    Attributes:
        uid: The interface uid concerned, if any.
    """

    def __init__(self, message: str, *, uid: str | None = None) -> None:
        super().__init__(message)
        self.uid = uid


class WriterActiveError(BlackBoardError):
    """The interface already has a writer.

    Attributes:
        writer: The owner name of the current writer.
    """

    def __init__(self, message: str, *, uid: str | None = None, writer: str = "") -> None:
        super().__init__(message, uid=uid)
        self.writer = writer


class NoWritingInstanceError(BlackBoardError):
    """A message was enqueued on an interface that has no writer."""


class BlackBoardOutOfMemoryError(BlackBoardError):
    """The (shared-memory) blackboard has no room for another interface."""


class SharedMemoryError(BlackBoardError):
    """A shared-memory data block or the channel to its owner could not be used.

    Raised, e.g., when attaching to a block whose creating process is gone, to a segment
    that does not exist or is not a fawkes block, or when the main process refuses a request.

    Attributes:
        segment: The segment name or channel address concerned ("" if none).
    """

    def __init__(self, message: str, *, uid: str | None = None, segment: str = "") -> None:
        super().__init__(message, uid=uid)
        self.segment = segment


# --------------------------------------------------------------------------- threads


class ThreadError(FawkesError):
    """A thread could not be set up, run or torn down.

    Attributes:
        thread: The name of the thread concerned, if any.
    """

    def __init__(self, message: str, *, thread: str | None = None) -> None:
        super().__init__(message)
        self.thread = thread


class CannotInitializeThreadError(ThreadError):
    """Initialising an aspect or ``init()`` of a thread failed.

    Attributes:
        aspect: The aspect whose initialisation failed, or None for ``init()`` itself.
    """

    def __init__(
        self, message: str, *, thread: str | None = None, aspect: str | None = None
    ) -> None:
        super().__init__(message, thread=thread)
        self.aspect = aspect


class CannotFinalizeThreadError(ThreadError):
    """Finalising a thread failed or was refused.

    Attributes:
        abandoned: Names of the threads that did not stop in time and were abandoned
            (detached from the main loop, not finalised).
    """

    def __init__(
        self, message: str, *, thread: str | None = None, abandoned: Sequence[str] = ()
    ) -> None:
        super().__init__(message, thread=thread)
        self.abandoned = tuple(abandoned)


class AspectNotInitializedError(ThreadError, AttributeError):
    """An aspect's resource was used before the framework initialised the aspect."""

    def __init__(self, message: str, *, thread: str | None = None) -> None:
        ThreadError.__init__(self, message, thread=thread)


class DependencyViolationError(ThreadError):
    """An aspect dependency is not met (e.g. VisionAspect without a VisionMasterAspect)."""


# --------------------------------------------------------------------------- syncpoints


class SyncPointError(FawkesError):
    """A syncpoint was misused.

    Attributes:
        syncpoint: The syncpoint identifier concerned.
        component: The component that misused it, if known.
    """

    def __init__(
        self, message: str, *, syncpoint: str | None = None, component: str | None = None
    ) -> None:
        super().__init__(message)
        self.syncpoint = syncpoint
        self.component = component


class SyncPointInvalidIdentifierError(SyncPointError):
    """The identifier does not start with ``/``, ends with ``/`` or is empty."""


class SyncPointInvalidComponentError(SyncPointError):
    """The component name is empty or not a string."""


class SyncPointNotRegisteredError(SyncPointError):
    """The component emitted or unregistered without being a registered emitter."""


class SyncPointAlreadyRegisteredError(SyncPointError):
    """The component is already a registered emitter or already holds the syncpoint."""


class SyncPointMultipleWaitCallsError(SyncPointError):
    """The component is already waiting on this syncpoint."""


class SyncPointReleasedByOwnerError(SyncPointError):
    """The component released a syncpoint it does not hold."""


class SyncPointTimeoutError(SyncPointError):
    """A wait timed out.

    Attributes:
        late_emitters: The emitters that had not emitted when the wait timed out.
    """

    def __init__(
        self,
        message: str,
        *,
        syncpoint: str | None = None,
        component: str | None = None,
        late_emitters: Sequence[str] = (),
    ) -> None:
        super().__init__(message, syncpoint=syncpoint, component=component)
        self.late_emitters = tuple(late_emitters)


# --------------------------------------------------------------------------- plugins


class PluginError(FawkesError):
    """A plugin could not be found, loaded or unloaded.

    Attributes:
        plugin: The name of the plugin concerned.
    """

    def __init__(self, message: str, *, plugin: str | None = None) -> None:
        super().__init__(message)
        self.plugin = plugin


class PluginNotFoundError(PluginError):
    """No plugin of that name is known."""


class PluginLoadError(PluginError):
    """A plugin failed to import or one of its threads failed to initialise.

    Attributes:
        thread: The thread that failed, if the failure was in a thread.
    """

    def __init__(
        self, message: str, *, plugin: str | None = None, thread: str | None = None
    ) -> None:
        super().__init__(message, plugin=plugin)
        self.thread = thread


class PluginUnloadError(PluginError):
    """A plugin refused to unload (veto) or others depend on it."""


# --------------------------------------------------------------------------- config


class ConfigError(FawkesError):
    """A configuration value could not be read or written.

    Attributes:
        path: The configuration path concerned.
    """

    def __init__(self, message: str, *, path: str | None = None) -> None:
        super().__init__(message)
        self.path = path


class ConfigEntryNotFoundError(ConfigError, KeyError):
    """No value is stored at that path."""

    def __init__(self, message: str, *, path: str | None = None) -> None:
        ConfigError.__init__(self, message, path=path)

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class ConfigTypeMismatchError(ConfigError, TypeError):
    """The value at the path has another type than asked for."""

    def __init__(self, message: str, *, path: str | None = None) -> None:
        ConfigError.__init__(self, message, path=path)


class ConfigValueError(ConfigError, ValueError):
    """A value has the right type but one the framework cannot use (``executor: bogus``)."""

    def __init__(self, message: str, *, path: str | None = None) -> None:
        ConfigError.__init__(self, message, path=path)


# --------------------------------------------------------------------------- network


class NetworkError(FawkesError, ConnectionError):
    """A network peer could not be reached, or the connection failed."""


class AccessDeniedError(NetworkError):
    """A network peer asked for something its endpoint does not allow.

    An instance's TCP data plane can be read-only (``/fawkes/network/read_only``); opening a
    writer or sending a message through it is refused with this error.

    Attributes:
        what: What was refused (``"open for writing"``, ``"plugin.load"``).
    """

    def __init__(self, message: str, *, what: str = "") -> None:
        super().__init__(message)
        self.what = what


# --------------------------------------------------------------------------- transforms


class TransformError(FawkesError):
    """A transform between two coordinate frames could not be found (``fawkes.tf``).

    Attributes:
        target: The frame the result was asked in, if known.
        source: The frame the data is given in, if known.
    """

    def __init__(self, message: str, *, target: str = "", source: str = "") -> None:
        super().__init__(message)
        self.target = target
        self.source = source


class UnknownFrameError(TransformError, LookupError):
    """A frame that no transform names (not published, or expired from the buffer).

    Attributes:
        frame: The unknown frame.
    """

    def __init__(self, message: str, *, frame: str, target: str = "", source: str = "") -> None:
        super().__init__(message, target=target, source=source)
        self.frame = frame


class ConnectivityError(TransformError):
    """Both frames are known, but they lie in trees that no transform connects."""


class ExtrapolationError(TransformError):
    """The requested time lies outside the buffered range of a transform on the path.

    Attributes:
        time: The requested time, seconds (float).
        earliest: The oldest buffered time of the offending link, seconds.
        latest: The newest buffered time of the offending link, seconds.
    """

    def __init__(
        self,
        message: str,
        *,
        time: float,
        earliest: float,
        latest: float,
        target: str = "",
        source: str = "",
    ) -> None:
        super().__init__(message, target=target, source=source)
        self.time = time
        self.earliest = earliest
        self.latest = latest


# --------------------------------------------------------------------------- control


class ControlError(FawkesError):
    """A request to a running instance (``fawkes plugin``, ``fawkes bb`` ...) failed there.

    The control endpoint reports errors by class name and message; the client raises this
    with the instance's message, so a CLI tool prints what the instance said.

    Attributes:
        kind: The name of the error class raised in the instance (``"PluginNotFoundError"``),
            or ``"BadRequest"`` for a request the instance could not understand.
        detail: The full message (e.g. with a traceback) if it has more than one line.
    """

    def __init__(self, message: str, *, kind: str = "ControlError", detail: str = "") -> None:
        super().__init__(message)
        self.kind = kind
        self.detail = detail


# --------------------------------------------------------------------------- application


class ApplicationStateError(FawkesError, RuntimeError):
    """An ``Application`` call that its life-cycle state does not allow.

    For example ``start()`` after ``stop()`` (applications are not restartable) or ``step()``
    while the main loop runs in the background. Also a ``RuntimeError``, as before.

    Attributes:
        state: The name of the state the application was in (``"running"``, ``"stopped"``).
    """

    def __init__(self, message: str, *, state: str) -> None:
        super().__init__(message)
        self.state = state


# --------------------------------------------------------------------------- skiller


class SkillError(FawkesError):
    """The behaviour engine (``fawkes.skiller``) refused a skill or a skill string.

    Attributes:
        skill: The skill's name, or ``""`` if none is concerned.
    """

    def __init__(self, message: str, *, skill: str = "") -> None:
        super().__init__(message)
        self.skill = skill


class SkillDefinitionError(SkillError):
    """A skill class is malformed: a transition names an unknown state, a name is missing ..."""


class SkillStringError(SkillError):
    """A skill string cannot be run: a syntax error, an unknown skill or a bad argument.

    Attributes:
        text: The skill string.
    """

    def __init__(self, message: str, *, text: str, skill: str = "") -> None:
        super().__init__(message, skill=skill)
        self.text = text
