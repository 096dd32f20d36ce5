"""SkillerDebugInterface: graphs of skill state machines, for debugging."""

from __future__ import annotations

from enum import IntEnum

from fawkes.interface import Interface, Message, field, ref

__all__ = ["SkillerDebugInterface"]


class SkillerDebugInterface(Interface):
    """Debugging view of the skill engine: the state machine graph of a skill in the dot language,
    with the active state highlighted.
    """

    class GraphDirectionEnum(IntEnum):
        """Main layout direction of the graph."""

        #: Downwards.
        GD_TOP_BOTTOM = 0
        #: Upwards.
        GD_BOTTOM_TOP = 1
        #: Rightwards.
        GD_LEFT_RIGHT = 2
        #: Leftwards.
        GD_RIGHT_LEFT = 3

    graph_fsm: str = field("string", "Name of the state machine the graph shows.", length=32)
    graph: str = field("string", "The graph as dot source.", length=8192)
    graph_dir: GraphDirectionEnum = field("GraphDirectionEnum", "Layout direction of the graph.")
    graph_colored: bool = field("bool", "True if the graph uses colours.")

    class SetGraphMessage(Message):
        """Choose the state machine to draw; "ACTIVE" (exactly so) follows the running skill."""

        graph_fsm: str = ref()

    class SetGraphDirectionMessage(Message):
        """Choose the layout direction."""

        graph_dir: SkillerDebugInterface.GraphDirectionEnum = ref()

    class SetGraphColoredMessage(Message):
        """Switch colours in the graph on or off."""

        graph_colored: bool = ref()
