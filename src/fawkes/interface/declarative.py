"""The declarative Python form of interface definitions.

Write an interface as a class; annotations give IDEs and mypy the Python types, the
``field()`` / ``ref()`` / ``constant()`` markers give the Fawkes types::

    from enum import IntEnum
    from typing import ClassVar
    from fawkes.interface import Interface, Message, constant, field, ref

    class TestInterface(Interface):
        \"\"\"Test interface.\"\"\"

        TEST_CONSTANT: ClassVar[int] = constant("int32", 5, "Just a test constant")

        class TestEnum(IntEnum):
            \"\"\"Demonstrating enums.\"\"\"
            TEST_ENUM_1 = 0
            TEST_ENUM_2 = 1

        test_bool: bool = field("bool", "Test bool")
        test_int: int = field("int32", "Test integer")
        test_string: str = field("string", "A test string", length=30)
        history: tuple[float, ...] = field("float", "Last values", length=4)
        mode: TestEnum = field("TestEnum", "An enum field")

        class SetTestIntMessage(Message):
            \"\"\"Set the test int.\"\"\"
            test_int: int = ref()

The class is checked when it is created: an unknown type, a duplicate or reserved name, a
string without length all raise :class:`~fawkes.errors.InterfaceDefinitionError`. Enums are
nested ``IntEnum`` classes; messages are nested :class:`Message` subclasses whose names end
in ``Message``; a message's own fields come first in its layout, then its ``ref()`` fields.
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import MutableMapping
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from fawkes.errors import InterfaceDefinitionError
from fawkes.interface.definition import (
    ConstantDef,
    EnumDef,
    EnumItemDef,
    FieldDef,
    InterfaceDef,
    MessageDef,
    canonical_hash,
    check_constant_value,
)

__all__ = ["DefinitionMeta", "constant", "field", "ref"]


@dataclass(frozen=True, slots=True)
class _FieldDecl:
    type: str
    comment: str
    length: int | None
    line: int | None = None


@dataclass(frozen=True, slots=True)
class _RefDecl:
    name: str | None
    comment: str
    line: int | None = None


@dataclass(frozen=True, slots=True)
class _ConstDecl:
    type: str
    value: Any
    comment: str
    line: int | None = None


builtin_type = type


def _caller_line() -> int:
    """The line of the class body statement that called a declaration function."""
    return sys._getframe(2).f_lineno


def field(type: str | type[IntEnum], comment: str = "", *, length: int | None = None) -> Any:
    """Declare a field of the data block or of a message.

    Args:
        type: The Fawkes type name (``"int32"``, ``"string"``…), or an enum nested in the
            interface (its class or its name).
        comment: What the field means.
        length: Array length; for ``string`` the buffer size (at most ``length-1`` bytes).
    """
    tname = type.__name__ if isinstance(type, builtin_type) else type
    if not isinstance(tname, str):
        raise InterfaceDefinitionError("<python>", f"field type must be a str, got {type!r}")
    return _FieldDecl(tname, comment, length, _caller_line())


def ref(name: str | None = None, comment: str = "") -> Any:
    """Declare a message field that refers to the data field of the same (or given) name."""
    return _RefDecl(name, comment, _caller_line())


def constant(type: str, value: Any, comment: str = "") -> Any:
    """Declare a typed constant; the class attribute becomes the plain value."""
    return _ConstDecl(type, value, comment, _caller_line())


def _is_definition_item(value: object) -> bool:
    """True for what a class body contributes to an interface definition."""
    if isinstance(value, (_FieldDecl, _RefDecl, _ConstDecl)):
        return True
    if isinstance(value, builtin_type) and issubclass(value, IntEnum):
        return True
    from fawkes.interface.message import Message

    return isinstance(value, builtin_type) and issubclass(value, Message)


class _ClassBody(dict[str, object]):
    """The namespace of an interface or message class body.

    A plain class body silently keeps the last of two assignments to one name; this one
    refuses to bind a name twice when either binding is a field, ref, constant, enum or
    message, so a duplicate declaration is an error instead of a lost field.
    """

    def __setitem__(self, key: str, value: Any) -> None:
        if key in self:
            old = dict.__getitem__(self, key)
            if _is_definition_item(old) or _is_definition_item(value):
                frame = sys._getframe(1)
                qualname = dict.get(self, "__qualname__", key)
                raise InterfaceDefinitionError(
                    f"<class {qualname}>",
                    f"duplicate name '{key}' (declared twice in the class body)",
                    frame.f_lineno,
                )
        dict.__setitem__(self, key, value)


class DefinitionMeta(type):
    """Metaclass of :class:`~fawkes.interface.Interface` and :class:`~fawkes.interface.Message`.

    It gives class bodies a namespace that rejects duplicate declarations, and gives every
    class without its own ``__slots__`` an empty one, so instances keep only their data block
    and a mistyped field name (``iface.tset_int = 5``) raises ``AttributeError`` instead of
    being stored on the side. It adds nothing else (no ``__call__``, no attribute hooks).
    """

    @classmethod
    def __prepare__(
        mcls, name: str, bases: tuple[type, ...], /, **kwds: Any
    ) -> MutableMapping[str, object]:
        return _ClassBody()

    def __new__(
        mcls, name: str, bases: tuple[type, ...], namespace: dict[str, object], /, **kwds: Any
    ) -> DefinitionMeta:
        if "__slots__" not in namespace:
            namespace["__slots__"] = ()
        return super().__new__(mcls, name, bases, dict(namespace), **kwds)


def _doc(obj: object) -> str:
    d = obj.__doc__
    if not d or d is IntEnum.__doc__ or d is getattr(type(obj), "__doc__", None):
        return ""
    return inspect.cleandoc(d)


def collect_message_decls(cls: type) -> list[tuple[str, Any]]:
    """The field and ref declarations of a message class body, in order."""
    return [
        (name, value)
        for name, value in cls.__dict__.items()
        if isinstance(value, (_FieldDecl, _RefDecl))
    ]


def _field_def(src: str, name: str, decl: _FieldDecl, what: str) -> FieldDef:
    if decl.type == "string":
        if decl.length is None:
            raise InterfaceDefinitionError(
                src, f"{what} '{name}': string needs a length", decl.line
            )
        return FieldDef(name, "string", decl.length, decl.comment, line=decl.line)
    if decl.length is None:
        return FieldDef(name, decl.type, 1, decl.comment, line=decl.line)
    return FieldDef(name, decl.type, decl.length, decl.comment, is_array=True, line=decl.line)


def _check_own_name(src: str, what: str, name: str, value: type) -> None:
    if value.__name__ != name:
        raise InterfaceDefinitionError(
            src,
            f"{what} class {value.__name__} is bound to the name '{name}'; "
            f"define it in the class body under its own name",
        )


def parse_interface_class(cls: type) -> InterfaceDef:
    """Build the definition of a declarative interface class from its body.

    Raises:
        InterfaceDefinitionError: For a definition error the body shows directly.
    """
    from fawkes.interface.message import Message

    src = f"<class {cls.__qualname__}>"
    fields: list[FieldDef] = []
    constants: list[ConstantDef] = []
    enums: list[EnumDef] = []
    message_classes: list[type[Message]] = []
    for name, value in cls.__dict__.items():
        if isinstance(value, _FieldDecl):
            fields.append(_field_def(src, name, value, "data field"))
        elif isinstance(value, _RefDecl):
            raise InterfaceDefinitionError(
                src, f"ref() '{name}' is only allowed in messages", value.line
            )
        elif isinstance(value, _ConstDecl):
            v = check_constant_value(src, name, value.type, value.value, value.line)
            constants.append(ConstantDef(name, value.type, v, value.comment, value.line))
        elif isinstance(value, builtin_type) and issubclass(value, IntEnum):
            _check_own_name(src, "enum", name, value)
            items = tuple(  # __members__ keeps aliases (items sharing a value) too
                EnumItemDef(n, int(m.value), _doc(m)) for n, m in value.__members__.items()
            )
            enums.append(EnumDef(value.__name__, items, _doc(value)))
        elif isinstance(value, builtin_type) and issubclass(value, Message):
            _check_own_name(src, "message", name, value)
            message_classes.append(value)
    data_by_name = {f.name: f for f in fields}
    messages: list[MessageDef] = []
    for mcls in message_classes:
        own: list[FieldDef] = []
        refs: list[FieldDef] = []
        for fname, decl in mcls._decls:
            if isinstance(decl, _FieldDecl):
                own.append(_field_def(src, fname, decl, f"field of {mcls.__name__}"))
            else:
                target = decl.name or fname
                df = data_by_name.get(target)
                if df is None:
                    raise InterfaceDefinitionError(
                        src,
                        f"message {mcls.__name__}: ref to unknown data field '{target}'",
                        decl.line,
                    )
                if target != fname:
                    raise InterfaceDefinitionError(
                        src,
                        f"message {mcls.__name__}: ref '{fname}' must have the name of the "
                        f"field it refers to ('{target}')",
                        decl.line,
                    )
                refs.append(df)
        messages.append(MessageDef(mcls.__name__, tuple(own + refs), _doc(mcls)))
    defn = InterfaceDef(
        type_name=cls.__name__,
        fields=tuple(fields),
        messages=tuple(messages),
        constants=tuple(constants),
        enums=tuple(enums),
        source=src,
        comment=_doc(cls),
    )
    return _with_hash(defn)


def _with_hash(defn: InterfaceDef) -> InterfaceDef:
    from dataclasses import replace

    return replace(defn, hash=canonical_hash(defn))
