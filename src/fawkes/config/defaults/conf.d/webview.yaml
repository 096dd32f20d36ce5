# Web view plugin (SPEC §17).

webview:
  # Address the web server binds to; loopback only by default
  host: 127.0.0.1

  # TCP port of the web server
  port: !tcp-port 8088
