"""``Message``: the base class of every interface message type.

A message is a command from a reader to the writer of an interface (``SetTestIntMessage``,
``CartesianGotoMessage``). Like interface data, its fields live in one C-layout ``bytearray``
(two ``int64`` for the time it was enqueued, then its own fields, then its ``<ref>`` fields)
and are reached through the precomputed codecs of :mod:`fawkes.interface.codec`.

Message classes are nested in their interface class and created with it, from XML or from the
declarative Python form::

    class TestInterface(Interface):
        test_int: int = field("int32")

        class SetTestIntMessage(Message):
            test_int: int = ref()
"""

from __future__ import annotations

import keyword
import uuid
from typing import TYPE_CHECKING, Any, ClassVar

from fawkes import _context
from fawkes._context import current_fawkes_thread_name
from fawkes.clock.time import Time
from fawkes.interface._field_access import FieldAccess
from fawkes.interface.codec import FieldCodec
from fawkes.interface.declarative import DefinitionMeta
from fawkes.interface.field_info import FieldInfo
from fawkes.interface.layout import TIMESTAMP

if TYPE_CHECKING:
    from fawkes.interface.definition import MessageDef
    from fawkes.interface.interface import Interface

__all__ = ["Message", "install_init"]

_TS = TIMESTAMP
#: The per-Python-thread cache behind ``current_fawkes_thread_name`` (read inline on the hot
#: path of message construction: one attribute lookup instead of a function call).
_thread_local = _context._local


class Message(FieldAccess, metaclass=DefinitionMeta):
    """Base class of interface messages.

    Construct with keyword values (``SetTestIntMessage(test_int=5)``); fields not given are
    zero. Fields are attributes with the same checks as on interfaces, and also reachable with
    :meth:`get`, :meth:`set`, :meth:`get_element` and :meth:`set_element`.
    """

    # Set per message class when its interface class is created.
    _definition: ClassVar[MessageDef]
    _codecs: ClassVar[dict[str, FieldCodec]] = {}
    _field_infos: ClassVar[tuple[FieldInfo, ...]] = ()
    _size: ClassVar[int] = 16
    _interface_cls: ClassVar[type[Interface] | None] = None
    _decls: ClassVar[list[tuple[str, Any]]] = []

    _data: bytearray
    _set_called: bool

    __slots__ = (
        "_data",
        "_enqueued",
        "_hops",
        "_id",
        "_sender_id",
        "_sender_thread",
        "_set_called",
        "_source_id",
    )

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        from fawkes.interface.declarative import collect_message_decls

        cls._decls = collect_message_decls(cls)
        cls._interface_cls = None

    def __init__(self, **values: Any) -> None:
        cls = type(self)
        if cls._interface_cls is None:
            raise TypeError(
                f"message class {cls.__name__} is not part of a finished interface class"
            )
        self._data = bytearray(cls._size)
        self._id = 0
        self._enqueued = False
        self._sender_id: uuid.UUID | None = None
        self._source_id: uuid.UUID | None = None
        self._hops = 0
        self._sender_thread = _sender_thread_name()
        self._set_called = False
        if values:
            codecs = cls._codecs
            for name, value in values.items():
                codec = codecs.get(name)
                if codec is None:
                    raise TypeError(f"{cls.__name__} has no field '{name}'")
                codec.encode_into(self._data, value)

    # ------------------------------------------------------------------ class introspection

    @classmethod
    def type_name(cls) -> str:
        """The message type name, with the ``Message`` suffix (``"SetTestIntMessage"``)."""
        return cls.__name__

    @classmethod
    def fields(cls) -> list[FieldInfo]:
        """The message's fields in layout order (own fields, then referenced ones)."""
        return list(cls._field_infos)

    @classmethod
    def data_size(cls) -> int:
        """Size of the message's C-layout block in bytes (time header included)."""
        return cls._size

    @classmethod
    def interface_type(cls) -> type[Interface]:
        """The interface class this message type belongs to."""
        if cls._interface_cls is None:
            raise TypeError(f"message class {cls.__name__} has no interface class yet")
        return cls._interface_cls

    # ------------------------------------------------------------------ identity

    def id(self) -> int:
        """The id given at enqueue (per reader instance, from 1); 0 before."""
        return self._id

    def enqueued(self) -> bool:
        """True once the message was enqueued on an interface."""
        return self._enqueued

    def sender_id(self) -> uuid.UUID | None:
        """The ``serial()`` of the reader instance that enqueued the message."""
        return self._sender_id

    def source_id(self) -> uuid.UUID | None:
        """The ``serial()`` of the original sender (differs from the sender when forwarded)."""
        return self._source_id

    def sender_thread_name(self) -> str:
        """Name of the fawkes thread that constructed the message, else ``"Unknown"``."""
        return self._sender_thread

    def time_enqueued(self) -> Time:
        """The time the message was enqueued (the zero time before)."""
        sec, usec = _TS.unpack_from(self._data, 0)
        return Time(sec, usec)

    def hops(self) -> int:
        """How many network hops the message took (0 for a local message)."""
        return self._hops

    # ------------------------------------------------------------------ values

    def from_bytes(self, b: bytes | bytearray | memoryview) -> None:
        """Replace the whole block, e.g. with one received from the network.

        Raises:
            ValueError: If ``b`` does not have exactly ``data_size()`` bytes.
        """
        if len(b) != self._size:
            raise ValueError(
                f"{type(self).__name__}.from_bytes: expected {self._size} bytes, got {len(b)}"
            )
        self._data[:] = b

    def clone(self) -> Message:
        """A copy of the values with ``id() == 0`` and ``enqueued() == False``."""
        cls = type(self)
        other = cls.__new__(cls)
        other._data = bytearray(self._data)
        other._id = 0
        other._enqueued = False
        other._sender_id = self._sender_id
        other._source_id = self._source_id
        other._hops = self._hops
        other._sender_thread = self._sender_thread
        other._set_called = False
        return other

    # ------------------------------------------------------------------ used by blackboards

    def _mark_enqueued(
        self,
        msgid: int,
        sender: uuid.UUID | None,
        sec: int,
        usec: int,
        source: uuid.UUID | None = None,
    ) -> None:
        """Stamp id, sender, source (the sender unless forwarded) and time enqueued."""
        self._id = msgid
        self._enqueued = True
        self._sender_id = sender
        self._source_id = source if source is not None else sender
        _TS.pack_into(self._data, 0, sec, usec)

    def __repr__(self) -> str:
        vals = ", ".join(f"{k}={v!r}" for k, v in self.to_dict().items())
        return f"{type(self).__name__}({vals})"


def _sender_thread_name() -> str:
    """The name a new message records as its sender thread (``"Unknown"`` outside fawkes)."""
    name: str | None = getattr(_thread_local, "name", None)
    if name is None:
        name = current_fawkes_thread_name()
    return name or "Unknown"


def _unknown_field(cls: type[Message], extra: dict[str, Any]) -> TypeError:
    name = next(iter(extra))
    return TypeError(f"{cls.__name__} has no field '{name}'")


_UNSET: Any = object()


def install_init(cls: type[Message]) -> None:
    """Give the finished message class ``cls`` an ``__init__`` made for its fields.

    The generic :meth:`Message.__init__` takes ``**values`` and looks each name up in the
    codec table; the generated one has one keyword-only parameter per field (the same
    call forms, checks and errors) and packs a scalar number of the field's exact Python
    type in range directly: constructing a message is the largest part of
    ``msgq_enqueue(SetTestIntMessage(test_int=i))`` (SPEC §23 P3). Classes with a field
    name that is not a plain public identifier (a keyword, a leading underscore), or that
    define their own ``__init__``, keep the generic one. An instance of a subclass of
    ``cls`` is handed to the generic one (which knows what that subclass may be). One
    difference: given several bad values, the generic one reports the first in the call,
    the generated one the first in definition order (an unknown name before any value).
    """
    if "__init__" in cls.__dict__:
        return
    from fawkes.interface.codec import scalar_fast_path

    names = list(cls._codecs)
    if any(not n.isidentifier() or keyword.iskeyword(n) or n.startswith("_") for n in names):
        return
    env: dict[str, Any] = {
        "_UNSET": _UNSET,
        # A zero block copied by one C method call: about half the cost of bytearray(size),
        # whose argument parsing dominates for a small block. Never changed itself.
        "_new_block": bytearray(cls._size).copy,
        "_cls": cls,
        "_sender": _sender_thread_name,
        "_tl": _thread_local,
        "_unknown": _unknown_field,
        "_type": type,
    }
    params = "".join(f"{n}=_UNSET, " for n in names)
    lines = [
        f"def __init__(_self, {'*, ' if names else ''}{params}**_extra):",
        "    if _type(_self) is not _cls:",
        "        return _Message_init(_self, **{k: v for k, v in (",
        *(f"            ({n!r}, {n})," for n in names),
        "        ) if v is not _UNSET}, **_extra)",
        "    _self._data = _data = _new_block()",
        "    _self._id = 0",
        "    _self._enqueued = False",
        "    _self._sender_id = None",
        "    _self._source_id = None",
        "    _self._hops = 0",
        # _sender_thread_name(), inlined: the attribute is cached per thread, so it is
        # nearly always there (a plain attribute load beats a getattr() call)
        "    try:",
        "        _self._sender_thread = _tl.name or 'Unknown'",
        "    except AttributeError:",
        "        _self._sender_thread = _sender()",
        "    _self._set_called = False",
        "    if _extra:",
        "        raise _unknown(_cls, _extra)",
    ]
    env["_Message_init"] = Message.__init__
    for i, n in enumerate(names):
        codec = cls._codecs[n]
        env[f"_c{i}"] = codec
        fast = scalar_fast_path(codec)
        lines.append(f"    if {n} is not _UNSET:")
        if fast is None:
            lines.append(f"        _c{i}.encode_into(_data, {n})")
        else:
            pytype, lo, hi, pack, offset = fast
            env[f"_t{i}"], env[f"_p{i}"] = pytype, pack
            env[f"_lo{i}"], env[f"_hi{i}"] = lo, hi
            lines.append(f"        if _type({n}) is _t{i} and _lo{i} <= {n} <= _hi{i}:")
            lines.append(f"            _p{i}(_data, {offset}, {n})")
            lines.append("        else:")
            lines.append(f"            _c{i}.encode_into(_data, {n})")
    ns: dict[str, Any] = {}
    exec("\n".join(lines), env, ns)  # the source is built above from checked identifiers
    init = ns["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__doc__ = f"A new {cls.__name__}; keyword values set its fields, the rest are zero."
    cls.__init__ = init  # type: ignore[method-assign]
