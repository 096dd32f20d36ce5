"""KeyValueInterface: one named value of a selectable type."""

from __future__ import annotations

from enum import IntEnum

from fawkes.interface import Interface, field

__all__ = ["KeyValueInterface"]


class KeyValueInterface(Interface):
    """A single key and its value, for publishing ad-hoc data without a dedicated interface type.

    value_type says which value_* field holds the value; the others are unused.
    """

    class ValueType(IntEnum):
        """Type of the value carried."""

        #: A string, in value_string.
        TypeStr = 0
        #: A signed integer, in value_int.
        TypeInt = 1
        #: An unsigned integer, in value_uint.
        TypeUint = 2
        #: A boolean, in value_bool.
        TypeBool = 3
        #: A byte, in value_byte.
        TypeByte = 4
        #: A float, in value_float.
        TypeFloat = 5

    key: str = field("string", "Name of the value.", length=32)
    value_type: ValueType = field("ValueType", "Which value_* field is in use.")
    value_string: str = field("string", "The value if it is a string.", length=32)
    value_uint: int = field("uint32", "The value if it is an unsigned integer.")
    value_int: int = field("int32", "The value if it is a signed integer.")
    value_bool: bool = field("bool", "The value if it is a boolean.")
    value_byte: int = field("byte", "The value if it is a byte.")
    value_float: float = field("float", "The value if it is a float.")
