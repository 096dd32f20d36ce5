"""Opening by type name: the registry first, else the class an existing interface has."""

import pytest

from fawkes.blackboard import LocalBlackBoard
from fawkes.errors import InterfaceNotFoundError
from fawkes.interface import Interface, field


class PluginOwnInterface(Interface):
    """A type only a plugin knows (not registered)."""

    value: int = field("int32", "A value")


def test_existing_interface_of_unregistered_type_opens_by_name() -> None:
    bb = LocalBlackBoard()
    w = bb.open_for_writing(PluginOwnInterface, "X")
    w.value = 3
    w.write()
    r = bb.open_for_reading("PluginOwnInterface", "X")
    assert isinstance(r, PluginOwnInterface) and r.value == 3
    bb.close_all()


def test_unregistered_type_name_without_interface_is_not_found() -> None:
    bb = LocalBlackBoard()
    bb.open_for_writing(PluginOwnInterface, "X")
    with pytest.raises(InterfaceNotFoundError):
        bb.open_for_reading("PluginOwnInterface", "Y")
    bb.close_all()
