"""``fawkes run`` keeps the cyclic garbage collector off while it starts and on afterwards.

Each case runs in a fresh interpreter: it changes the collector of its process (and freezes
that process's objects), which the test process must not have done to it.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap


def _python(code: str) -> list[str]:
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=50,
        stdin=subprocess.DEVNULL,
    )
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_the_collector_is_off_during_start_up_then_frozen_and_on() -> None:
    out = _python(
        """
        import gc
        from fawkes.cli.run import _StartupGC
        startup = _StartupGC()
        during = gc.isenabled()
        frozen_before = gc.get_freeze_count()
        made = [[i] for i in range(1000)]  # tracked objects of the start-up
        startup.started()
        print(during, gc.isenabled(), gc.get_freeze_count() >= frozen_before + 1000)
        startup.restore()  # idempotent
        startup.started()
        print(gc.isenabled())
        """
    )
    assert out == ["False", "True", "True", "True"]


def test_a_collector_turned_off_before_stays_off_and_nothing_is_frozen() -> None:
    out = _python(
        """
        import gc
        gc.disable()
        from fawkes.cli.run import _StartupGC
        startup = _StartupGC()
        startup.started()
        print(gc.isenabled(), gc.get_freeze_count())
        """
    )
    assert out == ["False", "0"]


def test_a_start_that_fails_turns_the_collector_on_again() -> None:
    out = _python(
        """
        import gc, sys
        from fawkes.cli.main import main
        status = main(["run", "--config-dir", "/nonexistent/fawkes-config"])
        print(status, gc.isenabled())
        """
    )
    assert out == ["1", "True"]
