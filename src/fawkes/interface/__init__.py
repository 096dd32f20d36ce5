"""The interface type system (Fawkes' ``libs/interface`` and its generator).

Interfaces are typed data blocks with one writer and many readers on a blackboard, plus the
messages readers send to the writer. Define them in Fawkes XML (:func:`load_xml`) or in the
declarative Python form (:class:`Interface` with :func:`field`, :func:`ref`, :func:`constant`),
and find them by name through :mod:`fawkes.interface.registry`.
"""

from fawkes.interface import registry
from fawkes.interface.binding import InstanceBinding
from fawkes.interface.declarative import constant, field, ref
from fawkes.interface.definition import InterfaceDef
from fawkes.interface.field_info import FieldInfo
from fawkes.interface.interface import Interface
from fawkes.interface.mediator import InterfaceMediator
from fawkes.interface.message import Message
from fawkes.interface.message_queue import MessageQueue
from fawkes.interface.state import CopyState, Lifecycle
from fawkes.interface.xml_loader import load_xml

__all__ = [
    "CopyState",
    "FieldInfo",
    "InstanceBinding",
    "Interface",
    "InterfaceDef",
    "InterfaceMediator",
    "Lifecycle",
    "Message",
    "MessageQueue",
    "constant",
    "field",
    "load_xml",
    "ref",
    "registry",
]
