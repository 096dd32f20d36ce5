# Web view plugin (SPEC §17).

webview:
  # Address the web server binds to; loopback only by default
  host: 127.0.0.1

  # TCP port of the web server
  port: !tcp-port 8088

  # Bearer token for changes through the web view and its REST API; empty: a random token,
  # printed at start-up
  token: ""
