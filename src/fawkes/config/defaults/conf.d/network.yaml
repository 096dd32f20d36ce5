# Network defaults: the Zenoh hub (SPEC §15) and the Fawkes network protocol (§15.1).
# The instance name (/fawkes/instance_name) defaults to the host name, so it is not set here.

fawkes:
  network:
    # Start the Zenoh hub with the application (blackboard, plugins, config, log remotely)
    enable: true

    # Zenoh session mode: peer, client or router
    mode: peer

    # Endpoints to listen on. "local" is this instance's owner-only Unix socket
    # (unixsock-stream/<runtime dir>/<instance>.zenoh, mode 0600): local tools reach it with
    # -r local/NAME and nobody else on the machine can connect. Add TCP endpoints only when
    # needed, e.g. ["local", "tcp/0.0.0.0:7447"]; a TCP peer then gets the blackboard and the
    # log, and remote control only with credentials (auth below, docs/security.md).
    listen: ["local"]

    # Make the TCP (non-local) data plane read-only: remote writers and messages refused
    read_only: false

    # Remote blackboards on this machine (same user) get their interface data over an
    # owner-only Unix socket instead of Zenoh (<runtime dir>/<instance>.<random>.link, about
    # five times faster; docs/network.md "Same-machine link"); at most this many at a time
    local_link: true
    local_link_max_clients: 32

    # Credentials for network endpoints (see docs/security.md), e.g.
    # auth:
    #   dictionary_file: /etc/fawkes/zenoh-users.txt   # "user:password" lines: peers log in
    #   tls:                                           # mutual TLS on tls/ endpoints
    #     root_ca_certificate: /etc/fawkes/ca.pem
    #     listen_certificate: /etc/fawkes/robot.pem
    #     listen_private_key: /etc/fawkes/robot-key.pem

    # Endpoints to connect to, e.g. ["tcp/192.168.1.10:7447"]
    connect: []

    # Find peers by multicast scouting (off: only listen/connect endpoints are used)
    multicast_scouting: false

  fawkesnet:
    # Address of the Fawkes network protocol server (fawkesnet plugin, for ffplugin,
    # ffconfig, fflogview and C++ RemoteBlackBoard); host:port
    listen: "127.0.0.1:1910"

    # Limits against a flooding client (docs/security.md): clients served at a time,
    # bytes of unfinished incoming frames of all clients together, and instances one
    # client may hold open (one more open gets OPEN_FAILURE)
    max_connections: 128
    max_buffered_bytes: 67108864
    max_interfaces_per_client: 1000
