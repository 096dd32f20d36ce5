"""``ros2``: a fawkes-py robot as a citizen of a ROS 2 graph (SPEC §22).

One rclpy node (name and namespace from ``/fawkes/ros2/...``) bridges blackboard interfaces
and ROS 2 topics, with a default mapping under the names Nav2 and RViz expect:

=================================  ===========  ===========================================
fawkes                             topic        ROS 2 type
=================================  ===========  ===========================================
``Laser360Interface::Laser``       ``/scan``    ``sensor_msgs/LaserScan``
``Position3DInterface::Odometry``  ``/odom``    ``nav_msgs/Odometry``
``Position3DInterface::Pose``      ``/amcl_pose`` ``geometry_msgs/PoseWithCovarianceStamped``
``NavPathInterface::NavPath``      ``/plan``    ``nav_msgs/Path``
``MotorInterface::Motor`` (in)     ``/cmd_vel`` ``geometry_msgs/Twist`` -> TransRotMessage
``NavigatorInterface`` (in)        ``/goal_pose`` ``geometry_msgs/PoseStamped`` -> CartesianGoto
the demo map                       ``/map``     ``nav_msgs/OccupancyGrid`` (transient-local)
the sim clock                      ``/clock``   ``rosgraph_msgs/Clock``
=================================  ===========  ===========================================

and a generic JSON bridge (``std_msgs/String``) for any other interface. rclpy (the ``ros2``
extra) is imported only when the plugin's thread initialises, never by the rest of
fawkes-py. See ``docs/ros2.md``.
"""

from __future__ import annotations

from fawkes.core.thread import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.ros2.settings import (
    DEFAULT_MAPPINGS,
    KINDS,
    Mapping,
    Ros2Settings,
    parse_settings,
    topic_for_interface,
)
from fawkes.plugins.ros2.thread import Ros2Thread, TopicStats

__all__ = [
    "DEFAULT_MAPPINGS",
    "KINDS",
    "Mapping",
    "Ros2Plugin",
    "Ros2Settings",
    "Ros2Thread",
    "TopicStats",
    "parse_settings",
    "topic_for_interface",
]


class Ros2Plugin(Plugin):
    """The ROS 2 bridge: one thread owning one rclpy node."""

    description = "ROS 2 bridge on rclpy: /scan, /odom, /cmd_vel, /goal_pose, ... and JSON"

    def threads(self) -> list[Thread]:
        """The :class:`Ros2Thread`.

        Raises:
            ConfigError: If a ``/fawkes/ros2`` value is unusable.
        """
        assert self.config is not None  # the plugin manager sets it before threads()
        return [Ros2Thread(parse_settings(self.config))]


PLUGIN = Ros2Plugin
