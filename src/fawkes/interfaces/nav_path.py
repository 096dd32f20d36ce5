"""NavPathInterface: the waypoints of the path a navigator follows."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["NavPathInterface"]


class NavPathInterface(Interface):
    """The path a navigator currently follows, as up to 40 waypoint names.

    Waypoints fill path_node_1 upwards; path_length says how many are in use.
    """

    path_node_1: str = field("string", "Name of waypoint 1 (empty when unused).", length=64)
    path_node_2: str = field("string", "Name of waypoint 2 (empty when unused).", length=64)
    path_node_3: str = field("string", "Name of waypoint 3 (empty when unused).", length=64)
    path_node_4: str = field("string", "Name of waypoint 4 (empty when unused).", length=64)
    path_node_5: str = field("string", "Name of waypoint 5 (empty when unused).", length=64)
    path_node_6: str = field("string", "Name of waypoint 6 (empty when unused).", length=64)
    path_node_7: str = field("string", "Name of waypoint 7 (empty when unused).", length=64)
    path_node_8: str = field("string", "Name of waypoint 8 (empty when unused).", length=64)
    path_node_9: str = field("string", "Name of waypoint 9 (empty when unused).", length=64)
    path_node_10: str = field("string", "Name of waypoint 10 (empty when unused).", length=64)
    path_node_11: str = field("string", "Name of waypoint 11 (empty when unused).", length=64)
    path_node_12: str = field("string", "Name of waypoint 12 (empty when unused).", length=64)
    path_node_13: str = field("string", "Name of waypoint 13 (empty when unused).", length=64)
    path_node_14: str = field("string", "Name of waypoint 14 (empty when unused).", length=64)
    path_node_15: str = field("string", "Name of waypoint 15 (empty when unused).", length=64)
    path_node_16: str = field("string", "Name of waypoint 16 (empty when unused).", length=64)
    path_node_17: str = field("string", "Name of waypoint 17 (empty when unused).", length=64)
    path_node_18: str = field("string", "Name of waypoint 18 (empty when unused).", length=64)
    path_node_19: str = field("string", "Name of waypoint 19 (empty when unused).", length=64)
    path_node_20: str = field("string", "Name of waypoint 20 (empty when unused).", length=64)
    path_node_21: str = field("string", "Name of waypoint 21 (empty when unused).", length=64)
    path_node_22: str = field("string", "Name of waypoint 22 (empty when unused).", length=64)
    path_node_23: str = field("string", "Name of waypoint 23 (empty when unused).", length=64)
    path_node_24: str = field("string", "Name of waypoint 24 (empty when unused).", length=64)
    path_node_25: str = field("string", "Name of waypoint 25 (empty when unused).", length=64)
    path_node_26: str = field("string", "Name of waypoint 26 (empty when unused).", length=64)
    path_node_27: str = field("string", "Name of waypoint 27 (empty when unused).", length=64)
    path_node_28: str = field("string", "Name of waypoint 28 (empty when unused).", length=64)
    path_node_29: str = field("string", "Name of waypoint 29 (empty when unused).", length=64)
    path_node_30: str = field("string", "Name of waypoint 30 (empty when unused).", length=64)
    path_node_31: str = field("string", "Name of waypoint 31 (empty when unused).", length=64)
    path_node_32: str = field("string", "Name of waypoint 32 (empty when unused).", length=64)
    path_node_33: str = field("string", "Name of waypoint 33 (empty when unused).", length=64)
    path_node_34: str = field("string", "Name of waypoint 34 (empty when unused).", length=64)
    path_node_35: str = field("string", "Name of waypoint 35 (empty when unused).", length=64)
    path_node_36: str = field("string", "Name of waypoint 36 (empty when unused).", length=64)
    path_node_37: str = field("string", "Name of waypoint 37 (empty when unused).", length=64)
    path_node_38: str = field("string", "Name of waypoint 38 (empty when unused).", length=64)
    path_node_39: str = field("string", "Name of waypoint 39 (empty when unused).", length=64)
    path_node_40: str = field("string", "Name of waypoint 40 (empty when unused).", length=64)
    path_length: int = field("uint32", "Number of waypoints in use.")
