"""TestInterface: a small interface with one of everything, for tests and examples."""

from __future__ import annotations

from enum import IntEnum
from typing import ClassVar

from fawkes.interface import Interface, Message, constant, field, ref

__all__ = ["TestInterface"]


class TestInterface(Interface):
    """A playground interface exercising each kind of definition element.

    The blackboard tests rely on its exact fields, so keep it unchanged.
    """

    TEST_CONSTANT: ClassVar[int] = constant("int32", 5, "An integer constant for tests.")
    TEST_FLOAT_CONSTANT: ClassVar[float] = constant("float", 1.2, "A float constant for tests.")

    class TestEnum(IntEnum):
        """A two-item enum for tests."""

        #: The first item.
        TEST_ENUM_1 = 0
        #: The second item.
        TEST_ENUM_2 = 1

    test_bool: bool = field("bool", "A boolean value.")
    test_int: int = field("int32", "A signed 32-bit value.")
    flags: int = field("byte", "A byte of flags chosen by the writer.")
    test_string: str = field("string", "A short text (at most 29 bytes).", length=30)
    result: int = field("int32", "Sum computed for the last CalculateMessage.")
    test_uint: int = field("uint32", "An unsigned 32-bit value.")

    class SetTestIntMessage(Message):
        """Ask the writer to store a new test_int."""

        test_int: int = ref()

    class SetTestStringMessage(Message):
        """Ask the writer to store a new test_string."""

        test_string: str = ref()

    class CalculateMessage(Message):
        """Ask the writer to add two numbers and publish the sum in result."""

        summand: int = field("int32", "First operand.")
        addend: int = field("int32", "Second operand.")
