"""``PluginReloader``: reload a plugin when one of its source files changes.

The edit-test cycle of ``fawkes run --reload``: the reloader watches the source files of every
loaded plugin (``PluginLoader.source_files``) with `watchfiles`_ in a background thread. When
a file changes it calls ``PluginManager.reload(name)`` for each plugin owning it (unload,
re-import, load, between two main-loop iterations) and logs the outcome; the rest of the
system keeps running either way.

If the new code fails (a syntax error, an exception in ``init()``), the failure and its
traceback are logged and the plugin stays unloaded, but its files stay watched: the next save
that fixes them loads it again. An unload refused by a veto or a dependent plugin leaves the
old code running. A plugin the user unloads is no longer watched; newly loaded plugins are
watched from then on (the reloader is a plugin listener).

.. _watchfiles: https://watchfiles.helpmanual.io/
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from fawkes._service import JOIN_TIMEOUT, Service
from fawkes.errors import PluginError

if TYPE_CHECKING:
    from fawkes.logging.logger import ComponentLogger, Logger
    from fawkes.plugin.manager import PluginManager

__all__ = ["PluginReloader", "ReloadResult"]

_log = logging.getLogger("fawkes.plugin.reloader")

#: Component name of the reloader's log messages.
COMPONENT = "PluginReloader"

#: How many reload results ``results()`` keeps.
HISTORY = 100
#: How long ``start()`` waits for the file watch to be set up by default (seconds); setting
#: up a watch takes milliseconds, so reaching this bound is worth a warning.
READY_TIMEOUT = 5.0
#: How often a watch that failed, or that waits for a deleted directory to come back, is
#: tried again (seconds): a plugin directory restored by hand is watched within a second.
_RETRY_INTERVAL = 1.0


@dataclass(frozen=True, slots=True)
class ReloadResult:
    """The outcome of one reload the reloader attempted.

    Attributes:
        name: The plugin.
        ok: True if it was reloaded with the new code.
        loaded: Whether the plugin is loaded afterwards (old code after a refused unload).
        error: Why it failed (the first line of the error); empty when ``ok``.
        files: The changed files that triggered it.
        time: When it finished (``time.time()``).
    """

    name: str
    ok: bool
    loaded: bool
    error: str
    files: tuple[Path, ...]
    time: float


def _stat(path: Path) -> tuple[int, int] | None:
    """A file's (mtime in ns, size), or None if it cannot be read now."""
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size)


def _key(path: Path) -> Path:
    """A file's name in its resolved directory: the form watchfiles reports changes in."""
    return path.parent.resolve() / path.name


class PluginReloader:
    """Watches loaded plugins' source files and reloads a plugin when its files change.

    Args:
        plugin_manager: The application's plugin manager (``app.plugin_manager``).
        logger: A fawkes logger (``app.logger``) for the outcome of reloads; None logs to
            the stdlib logger ``fawkes.plugin.reloader``.
        debounce: Seconds to group changes over (an editor's save is several events).
        force_polling: Poll the file system instead of using OS notifications (None: let
            watchfiles decide, e.g. from ``WATCHFILES_FORCE_POLLING``).

    Use it as a context manager or call :meth:`start` and :meth:`stop`.
    """

    def __init__(
        self,
        plugin_manager: PluginManager,
        logger: Logger | ComponentLogger | None = None,
        debounce: float = 0.3,
        *,
        force_polling: bool | None = None,
    ) -> None:
        if debounce < 0:
            raise ValueError(f"debounce must be >= 0 seconds, got {debounce!r}")
        self._pm = plugin_manager
        self._logger = logger
        self.debounce = debounce
        self._force_polling = force_polling
        self._lock = threading.RLock()
        self._files: dict[str, frozenset[Path]] = {}
        self._accepted: frozenset[Path] = frozenset()
        self._stamps: dict[Path, tuple[int, int]] = {}
        self._pending: dict[Path, tuple[int, int]] = {}
        self._reloading: set[str] = set()
        self._results: deque[ReloadResult] = deque(maxlen=HISTORY)
        self._stop = threading.Event()
        self._interrupt = threading.Event()
        self._ready = threading.Event()
        self._thread: Service | None = None

    # ------------------------------------------------------------------ life cycle

    def start(self, timeout: float = READY_TIMEOUT) -> None:
        """Start watching; returns once the watch is set up (or after ``timeout`` seconds).

        Raises:
            ImportError: If ``watchfiles`` is not installed (the ``reload`` extra).
            RuntimeError: If the reloader was started before.
        """
        try:
            import watchfiles  # noqa: F401
        except ImportError as e:
            raise ImportError(
                "reloading plugins on change needs watchfiles: pip install 'fawkes-py[reload]'"
            ) from e
        with self._lock:
            if self._thread is not None:
                raise RuntimeError("this PluginReloader was started already")
            self._pm.add_listener(self)
            for name in self._pm.loaded():
                self._refresh(name)
            self._thread = Service("fawkes-plugin-reloader", self._run)
            self._thread.start()
        if not self._ready.wait(timeout):
            self._emit(logging.WARNING, f"file watch not set up after {timeout:.1f} s")

    def stop(self, timeout: float = JOIN_TIMEOUT) -> None:
        """Stop watching and join the watcher thread (idempotent)."""
        self._pm.remove_listener(self)
        self._stop.set()
        self._interrupt.set()
        t = self._thread
        if t is not None:
            t.stop(timeout)

    def __enter__(self) -> PluginReloader:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def is_running(self) -> bool:
        """True while the watcher thread runs."""
        t = self._thread
        return t is not None and t.is_alive() and not self._stop.is_set()

    def wait_ready(self, timeout: float | None = None) -> bool:
        """Wait until the current set of files is being watched; False on timeout."""
        return self._ready.wait(timeout)

    # ------------------------------------------------------------------ queries

    def watched(self) -> dict[str, list[Path]]:
        """The watched files by plugin name (also plugins whose last reload failed)."""
        with self._lock:
            return {n: sorted(f) for n, f in self._files.items()}

    def results(self) -> list[ReloadResult]:
        """The outcomes of the latest reloads, oldest first."""
        with self._lock:
            return list(self._results)

    # ------------------------------------------------------------------ plugin listener

    def plugin_loaded(self, name: str) -> None:
        """Watch the files of a newly loaded plugin."""
        self._refresh(name)

    def plugin_unloaded(self, name: str) -> None:
        """Stop watching an unloaded plugin, unless the reloader is reloading it."""
        with self._lock:
            if name in self._reloading:
                return
            if self._files.pop(name, None) is not None:
                self._changed()

    def _refresh(self, name: str) -> None:
        files = frozenset(_key(p) for p in self._pm.loader.source_files(name))
        with self._lock:
            if not files:
                if self._files.pop(name, None) is not None:
                    self._changed()
                return
            if self._files.get(name) != files:
                self._files[name] = files
                self._changed()

    def _changed(self) -> None:
        """The file set changed (lock held): restart the watch if the directories did."""
        accepted = frozenset().union(*self._files.values())
        dirs_before = {p.parent for p in self._accepted}
        self._accepted = accepted
        for p in accepted - self._stamps.keys():
            stamp = _stat(p)
            if stamp is not None:
                self._stamps[p] = stamp
        for p in self._stamps.keys() - accepted:
            del self._stamps[p]
            self._pending.pop(p, None)
        if {p.parent for p in accepted} != dirs_before:
            self._ready.clear()
            self._interrupt.set()

    # ------------------------------------------------------------------ watching

    def _run(self) -> None:
        import watchfiles

        quiet = logging.getLogger("watchfiles.main")  # "1 change detected": ours says more
        if quiet.level == logging.NOTSET:
            quiet.setLevel(logging.WARNING)
        debounce_ms = max(1, int(self.debounce * 1000))
        last_error = ""
        while not self._stop.is_set():
            with self._lock:
                self._interrupt.clear()
                wanted = sorted({p.parent for p in self._accepted})
                if self._stop.is_set():
                    break
            # a directory that is gone (its plugin deleted or moved) is watched again once
            # it is back; until then the others are watched
            dirs = [d for d in wanted if d.is_dir()]
            missing = [d for d in wanted if d not in dirs]
            if not dirs:
                with self._lock:
                    if not self._interrupt.is_set():
                        self._ready.set()
                self._interrupt.wait(_RETRY_INTERVAL if missing else None)
                continue
            try:
                for changes in watchfiles.watch(
                    *dirs,
                    watch_filter=self._accept,
                    debounce=debounce_ms,
                    step=50,
                    stop_event=self._interrupt,
                    rust_timeout=200,
                    yield_on_timeout=True,
                    recursive=False,
                    force_polling=self._force_polling,
                ):
                    with self._lock:
                        if not self._interrupt.is_set():
                            self._ready.set()
                    due = self._due({Path(p) for _, p in changes})
                    if due:
                        self.handle_changes(due)
                    if any(d.is_dir() for d in missing):
                        break  # watch it again
            except Exception as e:  # noqa: BLE001 - e.g. a watched directory was deleted: logged, retried
                text = f"watching {', '.join(map(str, dirs))} failed: {e}; retrying every second"
                if text != last_error:  # once per distinct failure, not every second
                    self._emit(logging.ERROR, text)
                    last_error = text
                self._stop.wait(_RETRY_INTERVAL)
            else:
                last_error = ""

    def _accept(self, change: object, path: str) -> bool:
        return Path(path) in self._accepted

    def _due(self, reported: set[Path]) -> list[Path]:
        """The watched files whose contents changed since they were last handled.

        A file counts as changed when its (mtime in ns, size) differs from the one recorded
        when it was last handled: at once if watchfiles reported it, else when the new stamp
        held for one more tick (``rust_timeout``), so a half-written file is not loaded. This
        also catches what a polling watcher misses (it compares mtimes in whole seconds).
        Files that do not exist right now (an editor's save in progress) wait.
        """
        due: list[Path] = []
        with self._lock:
            for f in sorted(self._accepted):
                now = _stat(f)
                if now is None:
                    continue
                if now == self._stamps.get(f):
                    self._pending.pop(f, None)
                elif f in reported or self._pending.get(f) == now:
                    self._stamps[f] = now
                    self._pending.pop(f, None)
                    due.append(f)
                else:
                    self._pending[f] = now
        return due

    def handle_changes(self, paths: Iterable[Path]) -> list[ReloadResult]:
        """Reload the plugins owning any of ``paths`` (in load order); their results.

        The watcher thread calls this; it is public so a tool can trigger the same reaction.
        """
        changed = {_key(Path(p)) for p in paths}
        with self._lock:
            for f in changed & self._accepted:
                stamp = _stat(f)
                if stamp is not None:
                    self._stamps[f] = stamp
            owners = {n: tuple(sorted(f & changed)) for n, f in self._files.items() if f & changed}
        order = [n for n in self._pm.loaded() if n in owners]
        order += [n for n in owners if n not in order]
        return [self._reload(name, owners[name]) for name in order]

    def _reload(self, name: str, files: tuple[Path, ...]) -> ReloadResult:
        shown = ", ".join(p.name for p in files)
        with self._lock:
            self._reloading.add(name)
        try:
            self._pm.reload(name)
        except PluginError as e:
            loaded = self._pm.is_loaded(name)
            what = (
                "it keeps running the old code"
                if loaded
                else "it stays unloaded until its files change again"
            )
            self._emit(logging.ERROR, f"reloading plugin {name!r} ({shown}) failed, {what}: {e}")
            result = ReloadResult(name, False, loaded, str(e).splitlines()[0], files, time.time())
        except Exception as e:  # noqa: BLE001 - plugin code: logged and reported in the result
            loaded = self._pm.is_loaded(name)
            self._emit(
                logging.ERROR,
                f"reloading plugin {name!r} ({shown}) failed: {type(e).__name__}: {e}",
                exc=e,
            )
            result = ReloadResult(
                name, False, loaded, f"{type(e).__name__}: {e}", files, time.time()
            )
        else:
            self._emit(logging.INFO, f"reloaded plugin {name!r} ({shown} changed)")
            result = ReloadResult(name, True, True, "", files, time.time())
        finally:
            with self._lock:
                self._reloading.discard(name)
        with self._lock:
            self._results.append(result)
        return result

    def _emit(self, level: int, message: str, exc: BaseException | None = None) -> None:
        logger = self._logger
        if logger is None:
            _log.log(level, "%s", message, exc_info=exc)
            return
        try:
            if level >= logging.ERROR:
                if exc is not None:
                    logger.log_exception(COMPONENT, exc, message)
                else:
                    logger.log_error(COMPONENT, message)
            elif level >= logging.WARNING:
                logger.log_warn(COMPONENT, message)
            else:
                logger.log_info(COMPONENT, message)
        except Exception:  # noqa: BLE001 - a closed or broken logger: the stdlib logger gets it
            _log.log(level, "%s", message, exc_info=exc)
