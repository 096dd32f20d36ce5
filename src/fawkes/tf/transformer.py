"""``Transformer``: the buffered transform tree and lookups through it (SPEC §20).

Every frame has at most one parent; the transforms from a parent to a child are kept in a
time-ordered cache per child (``cache_time`` seconds, default 10 s, counted back from the
newest entry), static transforms as one value valid at any time. A lookup walks from both
frames up to their common ancestor, takes each link at the requested time (interpolated
between the two neighbouring entries: linear for the translation, slerp for the rotation)
and composes them. Time ``None`` (or zero) means *the latest time all links on the path
have*, as tf2 does.

The transformer is thread-safe. :meth:`Transformer.transforms` gives the newest transform of
every link (what a bridge to ROS' ``/tf`` or Foxglove's ``FrameTransforms`` publishes), and
:meth:`Transformer.add_listener` calls back on every new transform.
"""

from __future__ import annotations

import bisect
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from fawkes.clock import Time
from fawkes.errors import ConnectivityError, ExtrapolationError, UnknownFrameError
from fawkes.tf.types import StampedTransform, Transform, slerp

__all__ = ["DEFAULT_CACHE_TIME", "TimeArg", "Transformer"]

DEFAULT_CACHE_TIME = 10.0
"""Seconds of history kept per link unless configured otherwise."""

TimeArg = Time | float | int | None
"""A lookup time: a :class:`~fawkes.clock.Time`, seconds as a number, or None for latest."""

_MAX_DEPTH = 1000  # longest chain walked (a loop in bad data cannot hang a lookup)


def _usec(t: TimeArg) -> int:
    if t is None:
        return 0
    if isinstance(t, Time):
        return t.in_usec()
    if isinstance(t, bool) or not isinstance(t, (int, float)):
        raise TypeError(f"time must be a Time, seconds or None, got {t!r}")
    return round(float(t) * 1_000_000)


def _time(us: int) -> Time:
    return Time(us // 1_000_000, us % 1_000_000)


def _s(us: int) -> str:
    return f"{us / 1e6:.3f} s"


@dataclass
class _Link:
    """The buffered transforms from one parent to one child."""

    parent: str
    static: bool
    stamps: list[int] = field(default_factory=list)
    values: list[Transform] = field(default_factory=list)
    authority: str = ""

    def insert(self, us: int, tf: Transform, cache_us: int) -> bool:
        if self.static:
            self.stamps, self.values = [us], [tf]
            return True
        stamps = self.stamps
        if stamps and us < stamps[-1] - cache_us:
            return False  # older than anything we keep
        i = bisect.bisect_left(stamps, us)
        if i < len(stamps) and stamps[i] == us:
            self.values[i] = tf
        else:
            stamps.insert(i, us)
            self.values.insert(i, tf)
        cut = bisect.bisect_left(stamps, stamps[-1] - cache_us)
        if cut:
            del stamps[:cut]
            del self.values[:cut]
        return True

    def latest(self) -> int:
        return 0 if self.static else self.stamps[-1]

    def at(self, us: int) -> Transform | int:
        """The transform at ``us`` (interpolated), or -1/+1 for before/after the range."""
        if self.static:
            return self.values[0]
        stamps = self.stamps
        if us < stamps[0]:
            return -1
        if us > stamps[-1]:
            return 1
        i = bisect.bisect_left(stamps, us)
        if stamps[i] == us:
            return self.values[i]
        t0, t1 = stamps[i - 1], stamps[i]
        a, b = self.values[i - 1], self.values[i]
        r = (us - t0) / (t1 - t0)
        ta, tb = a.translation, b.translation
        return Transform(
            (
                ta[0] + r * (tb[0] - ta[0]),
                ta[1] + r * (tb[1] - ta[1]),
                ta[2] + r * (tb[2] - ta[2]),
            ),
            slerp(a.rotation, b.rotation, r),
        )


class Transformer:
    """A transform tree with a time-buffered cache per link.

    Args:
        cache_time: Seconds of history kept per (non-static) link, > 0.

    Raises:
        ValueError: For a cache time that is not a positive number.
    """

    def __init__(self, cache_time: float = DEFAULT_CACHE_TIME) -> None:
        if isinstance(cache_time, bool) or not isinstance(cache_time, (int, float)):
            raise ValueError(f"tf cache_time must be seconds > 0, got {cache_time!r}")
        if not cache_time > 0:
            raise ValueError(f"tf cache_time must be > 0 seconds, got {cache_time!r}")
        self.cache_time = float(cache_time)
        self._cache_us = round(self.cache_time * 1_000_000)
        self._links: dict[str, _Link] = {}  # child frame -> link from its parent
        self._lock = threading.RLock()
        self._listeners: list[Callable[[StampedTransform], None]] = []

    # ------------------------------------------------------------------ filling

    def set_transform(self, tf: StampedTransform, authority: str = "") -> bool:
        """Add a transform to the tree.

        A child that gets another parent starts over with the new parent (its history with
        the old one is dropped). A transform older than the buffered range is ignored.

        Args:
            tf: The transform (``static`` ones are valid at any time).
            authority: Who published it (shown by :meth:`frames_text`).

        Returns:
            True if it was stored.

        Raises:
            ValueError: For empty frame names or a frame that is its own parent.
        """
        if not tf.frame or not tf.child_frame:
            raise ValueError(
                f"transform needs both frame names, got {tf.frame!r} -> {tf.child_frame!r}"
            )
        if tf.frame == tf.child_frame:
            raise ValueError(f"transform from frame {tf.frame!r} to itself")
        us = tf.stamp.in_usec()
        with self._lock:
            link = self._links.get(tf.child_frame)
            if link is None or link.parent != tf.frame or link.static != tf.static:
                link = _Link(tf.frame, tf.static)
                self._links[tf.child_frame] = link
            stored = link.insert(us, tf.transform, self._cache_us)
            if stored:
                link.authority = authority
            listeners = list(self._listeners)
        if stored:
            for fn in listeners:
                fn(tf)
        return stored

    def clear(self) -> None:
        """Forget every transform."""
        with self._lock:
            self._links.clear()

    def add_listener(self, fn: Callable[[StampedTransform], None]) -> None:
        """Call ``fn(tf)`` after every stored transform (in the storing thread)."""
        with self._lock:
            self._listeners.append(fn)

    def remove_listener(self, fn: Callable[[StampedTransform], None]) -> None:
        """Stop calling ``fn`` (a no-op if it was not added)."""
        with self._lock:
            self._listeners = [f for f in self._listeners if f != fn]

    # ------------------------------------------------------------------ queries

    def frames(self) -> list[str]:
        """Every frame named by a buffered transform, sorted."""
        with self._lock:
            names = set(self._links)
            names.update(link.parent for link in self._links.values())
        return sorted(names)

    def frame_exists(self, frame: str) -> bool:
        """True if a buffered transform names ``frame``."""
        with self._lock:
            return frame in self._links or any(
                link.parent == frame for link in self._links.values()
            )

    def parent(self, frame: str) -> str | None:
        """The parent of ``frame``, None for a root or an unknown frame."""
        with self._lock:
            link = self._links.get(frame)
            return link.parent if link else None

    def transforms(self) -> list[StampedTransform]:
        """The newest transform of every link (static ones with ``static`` True), by child.

        This is the tree as it is now: publish it as ROS ``/tf`` (and ``/tf_static``) or as
        Foxglove ``FrameTransforms``.
        """
        with self._lock:
            return [
                StampedTransform(
                    link.parent,
                    child,
                    _time(link.stamps[-1]),
                    link.values[-1],
                    static=link.static,
                )
                for child, link in sorted(self._links.items())
            ]

    def time_range(self, child: str) -> tuple[Time, Time] | None:
        """The oldest and newest buffered time of the link to ``child`` (None: no link)."""
        with self._lock:
            link = self._links.get(child)
            if link is None:
                return None
            return _time(link.stamps[0]), _time(link.stamps[-1])

    def frames_text(self) -> str:
        """One line per link: ``parent -> child``, buffered range, rate, publisher."""
        lines = []
        with self._lock:
            for child, link in sorted(self._links.items(), key=lambda kv: (kv[1].parent, kv[0])):
                if link.static:
                    what = "static"
                else:
                    n = len(link.stamps)
                    span = (link.stamps[-1] - link.stamps[0]) / 1e6
                    rate = f", {(n - 1) / span:.1f} Hz" if n > 1 and span > 0 else ""
                    what = f"{n} stamps from {_s(link.stamps[0])} to {_s(link.stamps[-1])}{rate}"
                who = f" (by {link.authority})" if link.authority else ""
                lines.append(f"{link.parent} -> {child}: {what}{who}")
        return "\n".join(lines)

    def _chain(self, frame: str) -> list[str]:
        out = [frame]
        seen = {frame}
        while len(out) < _MAX_DEPTH:
            link = self._links.get(out[-1])
            if link is None or link.parent in seen:
                break
            out.append(link.parent)
            seen.add(link.parent)
        return out

    def can_transform(self, target: str, source: str, time: TimeArg = None) -> bool:
        """True if :meth:`lookup` would succeed."""
        try:
            self.lookup(target, source, time)
        except (UnknownFrameError, ConnectivityError, ExtrapolationError):
            return False
        return True

    def lookup(self, target: str, source: str, time: TimeArg = None) -> StampedTransform:
        """The transform that maps points in ``source`` into ``target`` at ``time``.

        Args:
            target: The frame the result is expressed in.
            source: The frame the data is given in.
            time: When; None or 0 for the latest time every link on the path has.

        Returns:
            A :class:`StampedTransform` with ``frame=target``, ``child_frame=source`` and
            the time used (zero if every link is static).

        Raises:
            UnknownFrameError: If a frame is not in the tree.
            ConnectivityError: If no chain of transforms joins the two frames.
            ExtrapolationError: If the time is outside a link's buffered range (the text
                names the link and its range).
        """
        us = _usec(time)
        where = f"lookup {target!r} <- {source!r}"
        with self._lock:
            for f in (target, source):
                if not self.frame_exists(f):
                    known = ", ".join(self.frames()) or "none"
                    raise UnknownFrameError(
                        f"{where}: unknown frame {f!r} (known frames: {known})",
                        frame=f,
                        target=target,
                        source=source,
                    )
            if target == source:
                return StampedTransform(target, source, _time(us), Transform(), static=us == 0)
            up_s = self._chain(source)
            up_t = self._chain(target)
            in_t = {f: i for i, f in enumerate(up_t)}
            common = next((i for i, f in enumerate(up_s) if f in in_t), None)
            if common is None:
                raise ConnectivityError(
                    f"{where}: the frames are in trees that are not connected ({source!r} has "
                    f"root {up_s[-1]!r}, {target!r} has root {up_t[-1]!r})",
                    target=target,
                    source=source,
                )
            s_links = [(c, self._links[c]) for c in up_s[:common]]
            t_links = [(c, self._links[c]) for c in up_t[: in_t[up_s[common]]]]
            dynamic = [(c, ln) for c, ln in s_links + t_links if not ln.static]
            if us == 0 and dynamic:
                us = min(ln.latest() for _, ln in dynamic)
            at_s = [self._at(c, ln, us, where, target, source) for c, ln in s_links]
            at_t = [self._at(c, ln, us, where, target, source) for c, ln in t_links]
        # common ancestor <- source and <- target: each link maps its child into its parent
        source_in_common = Transform()
        for tf in at_s:
            source_in_common = tf * source_in_common
        target_in_common = Transform()
        for tf in at_t:
            target_in_common = tf * target_in_common
        result = target_in_common.inverse() * source_in_common
        return StampedTransform(target, source, _time(us), result, static=not dynamic)

    def _at(
        self, child: str, link: _Link, us: int, where: str, target: str, source: str
    ) -> Transform:
        got = link.at(us)
        if isinstance(got, Transform):
            return got
        first, last = link.stamps[0], link.stamps[-1]
        way = "past" if got < 0 else "future"
        rng = f"{_s(first)}" if first == last else f"{_s(first)} to {_s(last)}"
        raise ExtrapolationError(
            f"{where} at {_s(us)}: would extrapolate into the {way}: {link.parent!r} -> "
            f"{child!r} is known {'only at' if first == last else 'from'} {rng}",
            time=us / 1e6,
            earliest=first / 1e6,
            latest=last / 1e6,
            target=target,
            source=source,
        )

    def transform_point(
        self,
        target: str,
        point: tuple[float, ...] | list[float],
        source: str,
        time: TimeArg = None,
    ) -> tuple[float, float, float]:
        """``point`` given in ``source`` expressed in ``target`` (see :meth:`lookup`)."""
        return self.lookup(target, source, time).transform.apply(point)
