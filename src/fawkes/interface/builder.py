"""Turning an :class:`~fawkes.interface.definition.InterfaceDef` into a working class.

:func:`finish_interface_class` runs once per interface class, when it is created (from
``Interface.__init_subclass__``): it validates the definition, creates the nested enum and
message classes, sets the constants, computes the C layout and installs one precomputed codec
per field. :func:`build_interface_class` makes a new class from a definition (the XML path).
"""

from __future__ import annotations

from enum import IntEnum
from typing import TYPE_CHECKING

from fawkes.errors import InterfaceDefinitionError
from fawkes.interface.codec import FieldCodec, field_view_type, make_codec
from fawkes.interface.declarative import parse_interface_class
from fawkes.interface.definition import (
    EnumDef,
    FieldDef,
    InterfaceDef,
    check_constant_value,
    validate_definition,
)
from fawkes.interface.field_info import FieldInfo
from fawkes.interface.layout import compute_layout
from fawkes.interface.message import Message, install_init

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface

__all__ = ["build_interface_class", "finish_interface_class"]

_DEF_ATTR = "_fawkes_definition_"


def build_interface_class(
    defn: InterfaceDef, module: str = "fawkes.interface.dynamic"
) -> type[Interface]:
    """A new, unregistered interface class for ``defn``.

    Raises:
        InterfaceDefinitionError: If the definition is invalid.
    """
    from fawkes.interface.interface import Interface

    ns: dict[str, object] = {
        _DEF_ATTR: defn,
        "__module__": module,
        "__qualname__": defn.type_name,
        "__doc__": defn.comment or f"The {defn.type_name} interface.",
        "__slots__": (),
    }
    return type(defn.type_name, (Interface,), ns)


def _codecs(
    owner: type,
    fields: tuple[FieldDef, ...],
    enums: tuple[EnumDef, ...],
    enum_classes: dict[str, type[IntEnum]],
    view: bool = False,
) -> tuple[dict[str, FieldCodec], tuple[FieldInfo, ...], int]:
    layout, size = compute_layout(fields, enums)
    codecs: dict[str, FieldCodec] = {}
    for fl in layout:
        f = fl.field
        codec = make_codec(
            f.name,
            f.type,
            fl.ftype,
            fl.offset,
            f.length,
            f.is_array,
            enum_classes.get(f.type),
            owner.__name__,
            view,
        )
        setattr(owner, f.name, codec)
        codecs[f.name] = codec
    infos = tuple(FieldInfo(f.name, f.type, f.length, f.comment) for f in fields)
    return codecs, infos, size


def finish_interface_class(cls: type[Interface]) -> None:
    """Validate and complete an interface class (XML-built or declarative).

    Raises:
        InterfaceDefinitionError: If the definition is invalid.
    """
    defn = cls.__dict__.get(_DEF_ATTR)
    if not isinstance(defn, InterfaceDef):
        defn = parse_interface_class(cls)
    validate_definition(defn)

    enum_classes: dict[str, type[IntEnum]] = {}
    for e in defn.enums:
        existing = cls.__dict__.get(e.name)
        enum_cls: type[IntEnum]
        if isinstance(existing, type) and issubclass(existing, IntEnum):
            enum_cls = existing
        else:
            try:
                enum_cls = IntEnum(  # type: ignore[misc,no-redef]
                    e.name,
                    [(i.name, i.value) for i in e.items],
                    module=cls.__module__,
                    qualname=f"{cls.__qualname__}.{e.name}",
                )
            except (TypeError, ValueError) as exc:
                raise InterfaceDefinitionError(
                    defn.source, f"enum '{e.name}' cannot be created: {exc}", e.line
                ) from None
            if e.comment:
                enum_cls.__doc__ = e.comment
            setattr(cls, e.name, enum_cls)
        enum_classes[e.name] = enum_cls

    for c in defn.constants:
        setattr(cls, c.name, check_constant_value(defn.source, c.name, c.type, c.value, c.line))

    codecs, infos, size = _codecs(cls, defn.fields, defn.enums, enum_classes, view=True)

    messages: dict[str, type[Message]] = {}
    for md in defn.messages:
        existing = cls.__dict__.get(md.name)
        if isinstance(existing, type) and issubclass(existing, Message):
            owner = existing._interface_cls
            if owner is not None and owner is not cls:
                raise InterfaceDefinitionError(
                    defn.source,
                    f"message class {md.name} belongs to {owner.__qualname__} already; "
                    "define a message class in the body of its own interface",
                    md.line,
                )
            mcls = existing
        else:
            mcls = type(
                md.name,
                (Message,),
                {
                    "__slots__": (),
                    "__module__": cls.__module__,
                    "__qualname__": f"{cls.__qualname__}.{md.name}",
                    "__doc__": md.comment or f"The {md.name} of {defn.type_name}.",
                },
            )
            setattr(cls, md.name, mcls)
        mcodecs, minfos, msize = _codecs(mcls, md.fields, defn.enums, enum_classes)
        mcls._definition = md
        mcls._codecs = mcodecs
        mcls._field_infos = minfos
        mcls._size = msize
        mcls._interface_cls = cls
        install_init(mcls)
        messages[md.name] = mcls

    cls._definition = defn
    cls._hash = defn.hash
    cls._codecs = codecs
    cls._field_infos = infos
    cls._size = size
    cls._view = field_view_type(cls.__name__, size, list(codecs.values()))
    cls._messages = messages
    cls._enums = enum_classes
