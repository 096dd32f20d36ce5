"""The simulation clock: a time source that runs at a real-time factor or in fixed steps.

:class:`SimClock` is what the application's clock follows while the sim plugin is loaded
(``TimeSourceAspect``). In *real* mode simulated time runs continuously at
``real_time_factor`` times the wall-clock rate; in *step* mode it stands still and the
:class:`SimClockThread` advances it by ``/demo/sim/step`` seconds at PRE_LOOP of every main
loop iteration, so a test can run the world deterministically and faster than real time.
"""

from __future__ import annotations

import time as _time
from typing import TYPE_CHECKING

from fawkes.aspect import (
    BlockedTimingAspect,
    ConfigurableAspect,
    LoggingAspect,
    TimeSourceAspect,
    WakeupHook,
)
from fawkes.clock import Time
from fawkes.config import ConfigurationChangeHandler, ConfigValue
from fawkes.core import Thread
from fawkes.plugins._demo.settings import cfg_float, cfg_int, cfg_str

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["SimClock", "SimClockThread", "stepped_mode"]

_monotonic_ns = _time.monotonic_ns


class SimClock:
    """Simulated time in microseconds, real-time scaled or stepped.

    It starts at the wall-clock time of its creation, in real mode with factor 1.
    ``get_time()`` may be called from any thread; the state is one tuple replaced at once.

    Args:
        start_usec: Start time in microseconds (default: the current system time).
    """

    def __init__(self, start_usec: int | None = None) -> None:
        if start_usec is None:
            start_usec = _time.time_ns() // 1000
        # (real mode?, base time usec, wall-clock anchor ns, factor)
        self._state: tuple[bool, int, int, float] = (True, start_usec, _monotonic_ns(), 1.0)

    def now_usec(self) -> int:
        """The simulated time in microseconds."""
        real, base, anchor, factor = self._state
        if not real:
            return base
        return base + int((_monotonic_ns() - anchor) * factor) // 1000

    def get_time(self) -> Time:
        """The simulated time (the ``TimeSource`` protocol)."""
        return Time(0, self.now_usec())

    @property
    def stepped(self) -> bool:
        """True in step mode."""
        return not self._state[0]

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second in real mode."""
        return self._state[3]

    def set_real_time(self, factor: float) -> None:
        """Run continuously at ``factor`` times real time from now on (no jump in time).

        Raises:
            ValueError: If ``factor`` is not > 0.
        """
        if not factor > 0.0:
            raise ValueError(f"real-time factor must be > 0, got {factor}")
        self._state = (True, self.now_usec(), _monotonic_ns(), float(factor))

    def set_stepped(self) -> None:
        """Stop the time; from now on only :meth:`advance` moves it."""
        self._state = (False, self.now_usec(), 0, self._state[3])

    def catch_up(self, usec: int) -> None:
        """Jump forward to ``usec`` if the clock is behind it (it never goes backwards)."""
        now = self.now_usec()
        if usec > now:
            real, base, anchor, factor = self._state
            self._state = (real, base + (usec - now), anchor, factor)

    def advance(self, seconds: float) -> None:
        """Move the time on by ``seconds`` (step mode only; ignored in real mode)."""
        real, base, anchor, factor = self._state
        if not real and seconds > 0.0:
            self._state = (False, base + round(seconds * 1e6), anchor, factor)


def stepped_mode(config: ConfigReader | None) -> bool:
    """Whether the sim runs in fixed steps per iteration (``/demo/sim/time_mode``).

    ``step``: always; ``real``: never; ``auto`` (default): when the main loop uses the
    inline executor with ``desired_loop_time`` 0 (tests and as-fast-as-possible runs).

    Raises:
        ValueError: For another mode name.
    """
    mode = cfg_str(config, "/demo/sim/time_mode", "auto").strip().lower()
    if mode == "step":
        return True
    if mode == "real":
        return False
    if mode != "auto":
        raise ValueError(f"/demo/sim/time_mode must be auto, real or step, got {mode!r}")
    executor = cfg_str(config, "/fawkes/mainapp/executor", "threaded")
    period = cfg_int(config, "/fawkes/mainapp/desired_loop_time", 33333)
    return executor == "inline" and period == 0


class _FactorHandler(ConfigurationChangeHandler):
    """Follows changes of ``/demo/sim/real_time_factor`` at run time."""

    def __init__(self, thread: SimClockThread) -> None:
        super().__init__("/demo/sim/real_time_factor")
        self._thread = thread

    def config_value_changed(self, path: str, value: ConfigValue) -> None:
        if path == "/demo/sim/real_time_factor":
            self._thread.apply_real_time_factor(value)


class SimClockThread(
    Thread, BlockedTimingAspect, ConfigurableAspect, LoggingAspect, TimeSourceAspect
):
    """Provides the simulation clock and, in step mode, advances it at PRE_LOOP."""

    wakeup_hook = WakeupHook.PRE_LOOP

    def __init__(self) -> None:
        super().__init__("SimClockThread")
        self.sim_clock = SimClock()
        self.step = 0.05
        self._handler: _FactorHandler | None = None

    def get_time(self) -> Time:
        """The simulated time (this thread is the application's time source)."""
        return self.sim_clock.get_time()

    def init(self) -> None:
        self.step = cfg_float(self.config, "/demo/sim/step", 0.05)
        if not self.step > 0.0:
            raise ValueError(f"/demo/sim/step must be > 0, got {self.step}")
        factor = cfg_float(self.config, "/demo/sim/real_time_factor", 1.0)
        if stepped_mode(self.config):
            self.sim_clock.set_stepped()
            self.logger.log_info(self.name, f"simulated time advances {self.step} s per loop")
        else:
            self.sim_clock.set_real_time(factor)
            self.logger.log_info(self.name, f"simulated time runs at {factor} x real time")
        if hasattr(self.config, "add_change_handler"):
            self._handler = _FactorHandler(self)
            self.config.add_change_handler(self._handler)

    def apply_real_time_factor(self, value: object) -> None:
        """Switch to a new real-time factor (ignored in step mode or for bad values)."""
        if self.sim_clock.stepped:
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            self.logger.log_warn(self.name, f"ignoring real_time_factor {value!r} (must be > 0)")
            return
        self.sim_clock.set_real_time(float(value))
        self.logger.log_info(self.name, f"simulated time now runs at {value} x real time")

    def loop(self) -> None:
        self.sim_clock.advance(self.step)

    def finalize(self) -> None:
        if self._handler is not None:
            self.config.remove_change_handler(self._handler)
            self._handler = None
