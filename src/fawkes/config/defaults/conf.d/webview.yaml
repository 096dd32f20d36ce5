# Web view plugin (SPEC §17).

webview:
  # Address the web server binds to; loopback only by default
  host: 127.0.0.1

  # TCP port of the web server
  port: !tcp-port 8088

  # Bearer token for changes through the web view and its REST API; empty: the instance's
  # token, stored 0600 in ~/.local/state/fawkes/webview-<instance>.token and kept across
  # restarts ('fawkes webview token' prints it, '--new' replaces it)
  token: ""

  # Host names besides 127.0.0.1, localhost and [::1] under which the web view answers
  # (e.g. robot.local, or robot.example.org:443 behind a proxy); requests naming any other
  # Host are refused (DNS rebinding)
  allowed_hosts: []
