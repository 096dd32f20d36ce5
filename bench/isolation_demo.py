"""The demo's main loop while goals are planned, in-process vs isolated (issue 12's demo check).

Not a ``make bench`` figure (no ``BENCHMARKS``): ``python -m bench.isolation_demo`` runs the
shipped demo config (sim, static_transforms, localization, navigator; no agent, no web view,
no network) twice — once in-process, once with navigator and localization isolated — sends the
same sequence of far ``PlaceGoto`` goals to ``NavigatorInterface::Navigator`` in each, and
prints the main loop's statistics over the measured window: iterations, the mean and maximum
work time of an iteration, and how many iterations took longer than 1.1 x the 33.3 ms period.
"""

from __future__ import annotations

import sys
import time
from typing import Any

from fawkes import Application
from fawkes.config import Configuration, default_config_dir

PLUGINS = "sim,static_transforms,localization,navigator"
GOALS = ["kitchen", "workshop", "office_south", "lab"]


def _run(isolated: bool, seconds_per_goal: float) -> dict[str, Any]:
    cfg = Configuration(defaults_dir=default_config_dir())
    cfg.set_value("/fawkes/network/enable", False)
    cfg.set_value("/fawkes/mainapp/enable_looptime_warnings", False)
    cfg.set_value("/fawkes/logging/level", "warn")
    if isolated:
        for name in ("navigator", "localization"):
            cfg.set_value(f"/fawkes/plugins/{name}/isolated", True)
    app = Application(cfg)
    try:
        app.start()
        app.plugin_manager.load(PLUGINS)
        from fawkes.interfaces import NavigatorInterface

        nav: Any = app.blackboard.open_for_reading(NavigatorInterface, "Navigator", owner="demo")
        time.sleep(2.0)
        before = app.statistics().mainloop
        for place in GOALS:
            msg = NavigatorInterface.PlaceGotoMessage()
            msg.place = place
            nav.msgq_enqueue(msg)
            time.sleep(seconds_per_goal)
        after = app.statistics().mainloop
        from fawkes.interfaces import Position3DInterface

        pose: Any = app.blackboard.open_for_reading(Position3DInterface, "Pose", owner="demo")
        nav.read()
        moved = (round(pose.translation[0], 2), round(pose.translation[1], 2))
        goal = (round(nav.dest_x, 2), round(nav.dest_y, 2))
        app.blackboard.close(pose)
        app.blackboard.close(nav)
        n = after.iterations - before.iterations
        work = after.mean_loop_time * after.iterations - before.mean_loop_time * before.iterations
        return {
            "isolated": isolated,
            "iterations": n,
            "rate_hz": n / (seconds_per_goal * len(GOALS)),
            "mean_work_ms": 1000.0 * work / n if n else 0.0,
            "max_work_ms": 1000.0 * after.max_loop_time,
            "overruns": after.loop_time_overruns - before.loop_time_overruns,
            "jitter_p99_ms": 1000.0 * after.jitter_p99,
            "pose": moved,
            "goal": goal,
        }
    finally:
        app.stop()


def main() -> int:
    """Run both variants and print one line each."""
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 3.0
    for isolated in [v == "isolated" for v in (sys.argv[2:] or ["in-process", "isolated"])]:
        r = _run(isolated, seconds)
        print(
            f"{'isolated  ' if r['isolated'] else 'in-process'}: {r['iterations']} iterations "
            f"({r['rate_hz']:.1f} Hz), work mean {r['mean_work_ms']:.1f} ms, "
            f"max {r['max_work_ms']:.1f} ms, overruns {r['overruns']}, "
            f"jitter p99 {r['jitter_p99_ms']:.1f} ms; robot at {r['pose']}, goal {r['goal']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
