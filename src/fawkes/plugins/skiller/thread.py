"""``SkillerThread``: runs skill strings at the SKILL hook, writer of ``SkillerInterface::Skiller``.

Each iteration (SPEC §19):

1. every ``/skiller/reload_interval`` seconds (wall clock), changed skill files of
   ``/skiller/paths`` are re-imported (running skills go on with the code they started with;
   interfaces skills opened stay open);
2. control is released if the exclusive controller's reader was closed;
3. the message queue is processed in order: ``AcquireControlMessage`` (the sender's
   ``source_id()`` becomes ``exclusive_controller`` when there is none, it is the controller
   already, or it steals), ``ReleaseControlMessage`` (only from the controller),
   ``ExecSkillMessage`` and ``StopExecMessage`` (ignored from anyone but the controller while
   there is one; StopExec is also ignored without a controller). Of the ExecSkill/StopExec
   messages of one iteration only the last counts;
4. an accepted ExecSkill resets the running skill string and starts the new one:
   ``skill_string``, ``msgid`` = the message's id, ``status`` RUNNING (written in this
   iteration even if the skill ends at once: its outcome is reported from the next one) — or
   S_FAILED with ``error`` for a syntax error, an unknown skill or a bad argument; StopExec
   resets it, clears ``skill_string``, ``msgid`` 0, status S_INACTIVE;
5. a RUNNING skill string is stepped once; once FINAL or FAILED it is not run again until
   the next ExecSkill;
6. the interface is written when something changed, and ``SkillCatalogInterface::Skiller``
   when the catalogue or the active states changed.
"""

from __future__ import annotations

import json
import threading
import time
import uuid
from typing import Any, cast

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    WakeupHook,
)
from fawkes.aspect.webview import WebviewAspect, WebviewNavEntry
from fawkes.blackboard import BBIL_FLAG_READER, BlackBoardInterfaceListener
from fawkes.core import Thread
from fawkes.errors import SkillStringError
from fawkes.interface.interface import Interface
from fawkes.skiller import (
    CATALOG_ID,
    SkillCatalogInterface,
    SkillContext,
    SkillExecution,
    SkillRegistry,
    SkillStatus,
)
from fawkes.skiller.catalog import register_catalog_type
from fawkes.skiller.dot import graph_dot

__all__ = ["SKILLER_ID", "SkillerThread", "fit"]

SKILLER_ID = "Skiller"
"""The id of the ``SkillerInterface`` the skiller writes."""

_STOP = object()


def fit(text: str, size: int) -> str:
    """``text`` cut to at most ``size - 1`` UTF-8 bytes (a string field of length ``size``)."""
    raw = text.replace("\0", " ").encode("utf-8")
    if len(raw) < size:
        return text.replace("\0", " ")
    return raw[: size - 1].decode("utf-8", errors="ignore")


class _ReaderWatch(BlackBoardInterfaceListener):
    """Collects the serials of closed readers of the skiller interface (any thread)."""

    def __init__(self) -> None:
        super().__init__("skiller")
        self.lock = threading.Lock()
        self.closed: list[uuid.UUID] = []

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        with self.lock:
            self.closed.append(serial)

    def take(self) -> list[uuid.UUID]:
        with self.lock:
            out, self.closed = self.closed, []
        return out


class SkillerThread(
    Thread,
    BlockedTimingAspect,
    BlackBoardAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    WebviewAspect,
):
    """The skiller: executes skill strings; see the module documentation.

    Attributes:
        registry: The skills it knows.
        ctx: The context skills run in.
        execution: The current (or last) skill string, None before the first.
        skiller: The writer of ``SkillerInterface::Skiller``.
    """

    wakeup_hook = WakeupHook.SKILL

    def __init__(self) -> None:
        super().__init__("SkillerThread")
        self.lock = threading.RLock()
        self.execution: SkillExecution | None = None
        self._watch = _ReaderWatch()
        self._next_reload = 0.0
        self._catalog_gen = -1
        self._state_key: object = None
        self._exec_count = 0
        self.web_reader: Any = None
        self.messages_ignored = 0
        try:
            from fawkes.plugins.skiller.web import routes

            # per instance (the aspect's contributions are class attributes by default)
            vars(self)["webview_routes"] = routes(self)
            vars(self)["webview_nav"] = [WebviewNavEntry("Skills", "/skiller/")]
        except ImportError:  # the web extra is not installed: no page
            pass

    # ------------------------------------------------------------------ life cycle

    def init(self) -> None:
        cfg = self.config
        paths = list(cfg.get_strings("/skiller/paths", [])) if cfg is not None else []
        interval = cfg.get_float("/skiller/reload_interval", 1.0) if cfg is not None else 1.0
        if not (0.0 <= float(interval) <= 3600.0):
            raise ValueError(f"/skiller/reload_interval must be 0..3600 s, got {interval}")
        self.reload_interval = float(interval)
        self.registry = SkillRegistry()
        for origin, err in self.registry.discover(paths).items():
            self.logger.log_warn(self.name, f"skills of {origin} not loaded: {err}")
        self.ctx = SkillContext(self.blackboard, self.clock, self.registry, self.logger, self.name)
        self.skiller: Any = cast(
            Any, self.blackboard.open_for_writing("SkillerInterface", SKILLER_ID)
        )
        self.skiller.status = SkillStatus.S_INACTIVE
        self.skiller.write()
        register_catalog_type()  # again: a registry reset (tests) forgets it
        self.catalog = self.blackboard.open_for_writing(SkillCatalogInterface, CATALOG_ID)
        self.debug: Any = cast(
            Any, self.blackboard.open_for_writing("SkillerDebugInterface", SKILLER_ID)
        )
        self.debug.graph_fsm = "ACTIVE"
        self.debug.graph_dir = type(self.debug).GraphDirectionEnum.GD_LEFT_RIGHT
        self.debug.graph_colored = True
        self._graph_choice = "ACTIVE"
        self._write_catalog()
        self._watch.bbil_add_reader_interface(self.skiller)
        self.blackboard.register_listener(self._watch, BBIL_FLAG_READER)
        self.web_reader = self.blackboard.open_for_reading(
            "SkillerInterface", SKILLER_ID, owner="webview-skills"
        )
        self._next_reload = time.monotonic() + self.reload_interval
        self.logger.log_info(
            self.name, f"{len(self.registry.names())} skills: {', '.join(self.registry.names())}"
        )

    def finalize(self) -> None:
        self.blackboard.unregister_listener(self._watch)
        with self.lock:
            if self.execution is not None:
                self.execution.reset()
            self.ctx.close()
            for iface in (self.web_reader, self.debug, self.catalog, self.skiller):
                if iface is not None:
                    self.blackboard.close(iface)
            self.web_reader = None

    # ------------------------------------------------------------------ loop

    def loop(self) -> None:
        with self.lock:
            self._loop()

    def _loop(self) -> None:
        sk = self.skiller
        changed = False
        if self.reload_interval > 0 and time.monotonic() >= self._next_reload:
            self._next_reload = time.monotonic() + self.reload_interval
            for path in self.registry.check_reload():
                err = self.registry.errors.get(path)
                if err:
                    self.logger.log_warn(self.name, f"reloading {path} failed: {err}")
                else:
                    self.logger.log_info(self.name, f"reloaded skills of {path}")
        controller = sk.exclusive_controller
        closed = self._watch.take()
        if controller and any(str(s) == controller for s in closed):
            self.logger.log_info(self.name, "the exclusive controller closed its reader: released")
            sk.exclusive_controller = ""
            changed = True
        pending: object = None
        while True:
            msg: Any = sk.msgq_pop()
            if msg is None:
                break
            source = msg.source_id()
            src = str(source) if source is not None else ""
            controller = sk.exclusive_controller
            kind = msg.type_name()
            if kind == "AcquireControlMessage":
                if not controller or controller == src or msg.steal_control:
                    if controller and controller != src:
                        self.logger.log_info(self.name, f"control stolen by {src}")
                    sk.exclusive_controller = src
                    changed = True
                else:
                    self.messages_ignored += 1
            elif kind == "ReleaseControlMessage":
                if controller and controller == src:
                    sk.exclusive_controller = ""
                    changed = True
                else:
                    self.messages_ignored += 1
            elif kind == "ExecSkillMessage":
                if controller and controller != src:
                    self.messages_ignored += 1
                else:
                    pending = msg
            elif kind == "StopExecMessage":
                if controller and controller == src:
                    pending = _STOP
                else:
                    self.messages_ignored += 1
            elif kind == "RestartInterpreterMessage":
                if not controller or controller == src:
                    self._restart()
                    changed = True
        while True:
            tool: Any = self.catalog.msgq_pop()
            if tool is None:
                break
            if tool.type_name() == "StopMessage":
                if sk.exclusive_controller:
                    self.messages_ignored += 1
                else:
                    pending = _STOP
        fresh = False
        if pending is _STOP:
            self._stop()
            changed = True
        elif pending is not None:
            fresh = self._exec(pending)
            changed = True
        ex = self.execution
        if ex is not None and sk.status == SkillStatus.S_RUNNING:
            if ex.status is SkillStatus.S_RUNNING:
                ex.step()
            # an accepted skill string is RUNNING for at least the cycle it was accepted in;
            # its outcome is reported from the next cycle on
            if ex.status is not SkillStatus.S_RUNNING and not fresh:
                self._end(ex)
                changed = True
        if changed:
            sk.write()
        if self._debug_messages():
            self._state_key = None
        self._write_catalog()

    # ------------------------------------------------------------------ actions

    def _exec(self, msg: Any) -> bool:
        """Take an ExecSkill; True if it was accepted (status RUNNING)."""
        sk = self.skiller
        text = str(msg.skill_string)
        if self.execution is not None:
            self.execution.reset()
            self.execution = None
        sk.skill_string = fit(text, 1024)
        sk.msgid = msg.id()
        self._exec_count += 1
        try:
            self.execution = self.ctx.execute(text)
        except SkillStringError as e:
            sk.status = SkillStatus.S_FAILED
            sk.error = fit(str(e), 128)
            self.logger.log_warn(self.name, f"skill string refused: {e}")
            return False
        sk.error = ""
        sk.status = SkillStatus.S_RUNNING
        return True

    def _end(self, ex: SkillExecution) -> None:
        sk = self.skiller
        sk.status = ex.status
        sk.error = fit(ex.error, 128)
        if ex.status is SkillStatus.S_FAILED:
            self.logger.log_info(self.name, f"{ex.text} failed: {ex.error}")

    def _stop(self) -> None:
        sk = self.skiller
        if self.execution is not None:
            self.execution.reset()
        sk.skill_string = ""
        sk.msgid = 0
        sk.error = ""
        sk.status = SkillStatus.S_INACTIVE
        self._exec_count += 1

    def _restart(self) -> None:
        """RestartInterpreterMessage: stop the skill string, forget and re-discover skills."""
        self._stop()
        self.execution = None
        cfg = self.config
        paths = list(cfg.get_strings("/skiller/paths", [])) if cfg is not None else []
        self.registry = SkillRegistry()
        self.registry.discover(paths)
        self.ctx.registry = self.registry
        self.logger.log_info(self.name, "skills re-discovered (RestartInterpreterMessage)")

    # ------------------------------------------------------------------ views

    def _write_catalog(self) -> None:
        ex = self.execution
        key = (
            self.registry.generation,
            self._exec_count,
            None if ex is None else tuple(tuple(s.active_path()) for s in ex.skills),
            None if ex is None else ex.status,
        )
        if key == self._state_key:
            return
        self._state_key = key
        cat = self.catalog
        if self.registry.generation != self._catalog_gen:
            self._catalog_gen = self.registry.generation
            skills = self.registry.describe()
            text = json.dumps(skills, separators=(",", ":"))
            if len(text.encode()) >= 65536:
                text = json.dumps([{**s, "graph": None} for s in skills], separators=(",", ":"))
            cat.catalog = fit(text, 65536)
            cat.generation = self.registry.generation
        state: dict[str, object] = {}
        if ex is not None:
            state = {
                "text": ex.text,
                "status": ex.status.name,
                "error": ex.error,
                "active": [s.active_path() for s in ex.skills],
                "trace": [
                    [
                        {"src": t.src, "dst": t.dst, "reason": t.reason, "time": t.time}
                        for t in list(s.trace)[-10:]
                    ]
                    for s in ex.skills
                ],
            }
        text = json.dumps(state, separators=(",", ":"))
        cat.state = text if len(text.encode()) < 16384 else json.dumps({"truncated": True})
        cat.write()
        self._write_debug()

    def _debug_messages(self) -> bool:
        """SkillerDebugInterface messages: which graph, direction, colours."""
        dbg: Any = self.debug
        changed = False
        while True:
            msg: Any = dbg.msgq_pop()
            if msg is None:
                return changed
            kind = msg.type_name()
            if kind == "SetGraphMessage":
                self._graph_choice = str(msg.graph_fsm) or "ACTIVE"
            elif kind == "SetGraphDirectionMessage":
                dbg.graph_dir = msg.graph_dir
            elif kind == "SetGraphColoredMessage":
                dbg.graph_colored = bool(msg.graph_colored)
            changed = True

    def _write_debug(self) -> None:
        """The chosen (or the running) skill's graph as dot, active state highlighted."""
        dbg: Any = self.debug
        ex = self.execution
        name, active, graph = "", "", None
        if self._graph_choice == "ACTIVE":
            if ex is not None and ex.skills:
                first = ex.skills[0]
                name, active, graph = first.name, first.current, type(first).graph()
        else:
            cls = self.registry.get(self._graph_choice)
            if cls is not None:
                name, graph = cls.name, cls.graph()
                if ex is not None:
                    active = next((s.current for s in ex.skills if s.name == cls.name), "")
        dot = (
            ""
            if graph is None
            else graph_dot(name, graph, active, int(dbg.graph_dir), bool(dbg.graph_colored))
        )
        dbg.graph_fsm = fit(name or self._graph_choice, 32)
        dbg.graph = fit(dot, 8192)
        dbg.write()

    def snapshot(self) -> dict[str, object]:
        """The skiller's state for the web view: interface fields and the execution's graphs."""
        with self.lock:
            sk = self.skiller
            ex = self.execution
            return {
                "skill_string": sk.skill_string,
                "status": SkillStatus(sk.status).name,
                "error": sk.error,
                "msgid": int(sk.msgid),
                "exclusive_controller": sk.exclusive_controller,
                "execution": ex.snapshot() if ex is not None else None,
            }

    def skills(self) -> list[dict[str, object]]:
        """The catalogue (every skill's description)."""
        with self.lock:
            return self.registry.describe()

    def send(self, message: str, **fields: object) -> int:
        """Enqueue a ``message`` (type name) through the web view's reader (its source)."""
        reader = self.web_reader
        if reader is None:
            raise RuntimeError("the skiller is not running")
        return int(reader.msgq_enqueue(reader.create_message(message, **fields)))

    def web_reader_serial(self) -> str:
        """The serial of the web view's reader (its messages' source)."""
        reader = self.web_reader
        return str(reader.serial()) if reader is not None else ""
