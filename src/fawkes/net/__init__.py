"""The network layer on Zenoh (SPEC §15): remote blackboard, remote control, log, bbsync.

- :class:`NetworkHub` puts one :class:`~fawkes.app.Application` on the network (started by
  ``Application.start()`` when ``/fawkes/network/enable`` is true): its blackboard, control
  requests and log below ``fawkes/<instance>/...``.
- :class:`RemoteBlackBoard` is the blackboard API against another instance;
  :func:`local_endpoint` is the owner-only local socket of an instance on this machine.
- :class:`ZenohControlClient` is the ``fawkes`` tools' client of a remote instance;
  :func:`parse_remote` reads a ``-r`` argument, :func:`list_instances` lists the instances up.
- :mod:`fawkes.net.frames` is the wire format, :mod:`fawkes.net.keys` the key expressions.

See ``docs/network.md``.
"""

from fawkes.net.control import ZenohControlClient, list_instances, parse_remote
from fawkes.net.hub import NetworkHub, NetworkSettings, local_endpoint
from fawkes.net.keys import Keys
from fawkes.net.remote import RemoteBlackBoard

__all__ = [
    "Keys",
    "NetworkHub",
    "NetworkSettings",
    "RemoteBlackBoard",
    "ZenohControlClient",
    "list_instances",
    "local_endpoint",
    "parse_remote",
]
