"""Proxy threads: a worker thread's stand-in in the main process.

For each thread of an isolated plugin the main process holds one ordinary
:class:`~fawkes.core.Thread` of the same name. The thread manager initialises, starts,
asks and finalises the proxy as any other thread, and the proxy forwards each step over its
own channel to the worker thread (``init`` → aspects and ``init()`` in the worker, and so on).

A proxy of a ``BlockedTimingAspect`` thread (:class:`HookProxyThread`) sits in the worker
thread's hook: its ``loop()`` wakes the worker thread and waits for its ``done``. So the main
loop's budget, overrun counting and late-thread handling apply to it exactly as to an
in-process thread (a worker thread that overruns makes the proxy late: the hook goes on after
``max_thread_time``, the proxy is not woken again until the worker answered), and its loop
statistics are the worker thread's, measured in the main process (exceptions counted in the
worker are taken over). A proxy of any other thread (:class:`ProxyThread`) starts the worker
thread and then only sleeps until it is stopped.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING

from fawkes.aspect.blocked_timing import BlockedTimingAspect, WakeupHook
from fawkes.core.thread import Thread, ThreadStatistics
from fawkes.isolation import doorbell
from fawkes.isolation.channel import Channel, ChannelClosed
from fawkes.isolation.doorbell import Doorbell

if TYPE_CHECKING:
    from fawkes.isolation.plugin_worker import IsolatedPlugin

__all__ = ["HookProxyThread", "ProxyThread"]

#: How often a waiting proxy looks whether it was asked to stop (seconds).
_POLL = 0.1


class ProxyThread(Thread):
    """The main-process stand-in of one worker thread that is not in a hook.

    Args:
        owner: The isolated plugin (its worker process and timeouts).
        name: The worker thread's name.
        channel: The channel to the worker thread's driver.
    """

    def __init__(self, owner: IsolatedPlugin, name: str, channel: Channel) -> None:
        super().__init__(name)
        self.isolated_plugin = owner
        self._channel = channel
        self._worker_exceptions = 0
        self._worker_failure: str | None = None
        self._initialised = False
        self._refusal: str | None = None

    # ------------------------------------------------------------------ channel

    def _request(self, msg: tuple[object, ...], timeout: float | None) -> tuple[object, ...]:
        """Send ``msg`` and wait for the answer.

        Raises:
            ChannelClosed: If the worker is gone or did not answer within ``timeout``.
        """
        self._channel.send(msg)
        self._sent_control()
        while True:
            answer = self._channel.recv(timeout)
            if answer is None:
                raise ChannelClosed(f"the worker did not answer {msg[0]!r} within {timeout} s")
            if answer[0] != "d":  # a loop's done that arrived after its proxy stopped waiting
                return answer

    def _sent_control(self) -> None:
        """A request frame was sent (a hooked proxy rings its doorbell for it)."""

    def _gone(self) -> str:
        return self.isolated_plugin.describe_death()

    # ------------------------------------------------------------------ life cycle

    def init(self) -> None:
        """Initialise the worker thread (its aspects and ``init()``) in the worker.

        Raises:
            RuntimeError: With the worker's reason (the whole worker is stopped then, so a
                failed load leaves no process behind).
        """
        try:
            answer = self._request(("init",), self.isolated_plugin.init_timeout)
        except ChannelClosed as e:
            self.isolated_plugin.init_failed()
            raise RuntimeError(f"worker thread {self.name!r}: {self._gone() or e}") from None
        if answer[0] != "ok":
            self.isolated_plugin.init_failed()
            raise RuntimeError(f"in the worker process: {answer[1]}")
        self._initialised = True
        self.isolated_plugin.thread_initialised(self)

    def start(self) -> None:
        """Start the proxy (and, for a thread outside the hooks, the worker thread)."""
        super().start()
        if not isinstance(self, BlockedTimingAspect):
            try:
                self._channel.send(("start",))
            except ChannelClosed:
                pass

    def prepare_finalize_user(self) -> bool:
        """Ask the worker thread (and its aspects in the worker) whether it may go."""
        try:
            answer = self._request(("prep",), self.isolated_plugin.stop_timeout)
        except ChannelClosed:
            return True  # a dead worker keeps nothing loaded
        if answer[0] == "ok":
            return True
        self._refusal = str(answer[1])
        return False

    def finalize(self) -> None:
        """Finalise the worker thread in the worker; the last one stops the worker process."""
        try:
            if self._initialised:
                self._initialised = False
                answer = self._request(
                    ("fin", self.isolated_plugin.stop_timeout / 2),
                    self.isolated_plugin.stop_timeout,
                )
                if answer[0] != "ok":
                    self.isolated_plugin.log_error(f"finalising in the worker: {answer[1]}")
        except ChannelClosed:
            pass
        finally:
            self._channel.close()
            self.isolated_plugin.thread_finalised(self)

    def statistics(self) -> ThreadStatistics:
        """The proxy's loop statistics with the worker thread's exception count and failure."""
        st = super().statistics()
        return dataclasses.replace(
            st,
            exceptions=st.exceptions + self._worker_exceptions,
            failed=st.failed or self._worker_failure,
        )

    def close_channel(self) -> None:
        """Close the channel to the worker thread (the worker is gone or going)."""
        self._channel.close()

    def refusal(self) -> str | None:
        """Why the worker thread refused the last unload, if it did."""
        return self._refusal


class HookProxyThread(ProxyThread, BlockedTimingAspect):
    """The main-process stand-in of a worker thread with ``BlockedTimingAspect``.

    Each loop's wake-up and answer go through a :class:`~fawkes.isolation.doorbell.Doorbell`
    (two ``eventfd`` counters and a shared slot, sent to the worker when the proxy is made)
    where the platform has one, else through the channel as pickled frames.

    Args:
        owner: The isolated plugin.
        name: The worker thread's name.
        channel: The channel to the worker thread's driver.
        hook: The worker thread's hook.

    Raises:
        ChannelClosed: If the worker is gone (the doorbell could not be sent).
    """

    def __init__(
        self, owner: IsolatedPlugin, name: str, channel: Channel, hook: WakeupHook
    ) -> None:
        super().__init__(owner, name, channel)
        self.wakeup_hook = hook
        self._sent = False  # the waker sent this loop's wake-up to the worker already
        self._bell: Doorbell | None = None
        self._released = False  # no answer will come any more (stopping, or the worker died)
        if doorbell.supported():
            try:
                bell = Doorbell()
            except OSError:
                bell = None
            if bell is not None:
                try:
                    channel.send_fds(("bell",), bell.fds())
                except ChannelClosed:
                    bell.close()
                    raise
                bell.sent()
                self._bell = bell
        if self._bell is None:
            channel.set_wait_timeout(_POLL)  # loop() waits with one system call

    def _sent_control(self) -> None:
        bell = self._bell
        if bell is not None:
            try:
                bell.ring_control()
            except OSError:
                pass  # closed: the request's receive reports the worker gone

    def _wake_signal(self, signal: Callable[[], object]) -> Callable[[], object]:
        """Wake the worker in the waker's thread, then release this proxy.

        The worker thread starts its loop while the proxy is still being scheduled, so a hook
        round trip costs one thread hand-off in the main process, not two.
        """
        ch = self._channel
        owner = self.isolated_plugin
        bell = self._bell
        if bell is not None:
            ring = bell.ring
            followed = owner.followed_time

            def ring_bell() -> None:
                try:
                    ring(followed())
                    self._sent = True
                except OSError:
                    pass  # closed (the worker is gone): loop() notices
                signal()

            return ring_bell

        def wake() -> None:
            try:
                ch.send(("w", owner.followed_time()))
                self._sent = True
            except ChannelClosed:
                pass  # the worker is gone: loop() notices
            signal()

        return wake

    def loop(self) -> None:
        """Wait until the worker thread's loop is done (or the worker died).

        The wake-up was sent by the waker (:meth:`_wake_signal`); a loop that was not woken
        that way (a wake-up queued before start) sends it here.
        """
        bell = self._bell
        if bell is not None:
            self._loop_bell(bell)
            return
        ch = self._channel
        try:
            if self._sent:
                self._sent = False
            else:
                ch.send(("w", self.isolated_plugin.followed_time()))
            while True:
                answer = ch.recv(_POLL)
                if answer is not None:
                    break
                if self.stop_requested() or not self.isolated_plugin.alive():
                    return
        except ChannelClosed:
            return  # the worker died: the plugin is reported failed and unloaded
        if answer[0] == "d":
            self._worker_exceptions = int(answer[1])
            self._worker_failure = answer[2]

    def _loop_bell(self, bell: Doorbell) -> None:
        """:meth:`loop` over the doorbell: ring (unless the waker did), wait for the answer."""
        if self._released:
            return  # the worker is gone (its plugin is being unloaded) or the proxy stops
        try:
            if self._sent:
                self._sent = False
            else:
                bell.ring(self.isolated_plugin.followed_time())
            if not bell.wait() & doorbell.MASK:
                return  # released: stopping, or the worker is gone
        except OSError:
            return  # closed: the worker is gone
        exceptions, failure_sent = bell.answer()
        self._worker_exceptions = exceptions
        if failure_sent:
            try:
                answer = self._channel.recv(_POLL)  # sent before the answer: there already
            except ChannelClosed:
                return
            if answer is not None and answer[0] == "f":
                self._worker_failure = answer[1]

    def cancel(self) -> None:
        """Ask the proxy to stop; a loop waiting for the worker's answer returns at once."""
        super().cancel()
        self.release()

    def release(self) -> None:
        """Stop waiting for the worker, now and in every later loop (it died, or the proxy
        stops); no-op without a bell."""
        bell = self._bell
        if bell is not None:
            self._released = True
            bell.release()

    def close_channel(self) -> None:
        """Close the channel to the worker thread and release a waiting loop."""
        self.release()
        super().close_channel()

    def finalize(self) -> None:
        """Finalise the worker thread; then close the doorbell (once the proxy's thread ended)."""
        try:
            super().finalize()
        finally:
            bell = self._bell
            if bell is not None and not self.is_running():
                bell.close()
