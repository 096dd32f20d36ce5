%YAML 1.2
%TAG ! tag:fawkesrobotics.org,cfg/
---
# Meta document: more defaults come from every conf.d/*.yaml (read in name order after this
# file; listing the directory here too, as Fawkes' cfg/ does, reads each file only once).
include:
  - !ignore-missing conf.d/
---
# The built-in defaults of fawkes-py. `fawkes run` reads this directory unless --config-dir is
# given; host values set with `fawkes config set` (SQLite) override them. An empty
# Configuration() in tests has none of these: framework code reads each key with a default.

fawkes:
  mainapp:
    # Desired period of one main loop iteration, 0 = as fast as possible; microseconds,
    # 0 to 10000000 (out of range: an error is logged and the default is used)
    desired_loop_time: 33333

    # Time a hook's threads may take before the loop goes on without them, 0 = no limit;
    # microseconds, 0 to 60000000
    max_thread_time: 66666

    # Warn when an iteration takes longer than 1.1 x desired_loop_time
    enable_looptime_warnings: true

    # How hooks are run: threaded (one thread per Fawkes thread, the Fawkes semantics) or
    # inline (loop() called in order in the main loop's thread: simulation, tests)
    executor: threaded

  logging:
    # Log targets used at once: console, file, network, cache (ring buffer for the web view)
    targets: [console, cache]

  plugins:
    # Extra directories searched for plugins (besides the fawkes.plugins entry points)
    paths: []

    # Seconds a plugin load (import, threads(), the threads' init()) may take before it fails
    # and is rolled back; 0.01 to 3600
    init_timeout: 10

    # Per plugin: <name>: {isolated: true} runs it in a worker process of its own (its own
    # core; a crash of it is contained). The demo's CPU-heavy plugins (A* planning, scan
    # matching) run so; see docs/isolation.md.
    navigator:
      isolated: true
    localization:
      isolated: true

    isolation:
      # Seconds an isolated plugin's worker has to finalise its threads and exit before it
      # is killed
      stop_timeout: 5

  # Meta plugins: a name that loads a list of plugins in order (`fawkes run -p demo`).
  meta_plugins:
    # The simulated demo robot with the web view (what `make run` starts)
    demo: sim,static_transforms,localization,navigator,speech,skiller,agent,webview
