"""``AspectManager`` and ``AspectResource`` (SPEC §7): order, all-or-nothing, errors."""

from __future__ import annotations

from typing import ClassVar

import pytest

from fawkes.aspect import (
    Aspect,
    AspectIniFin,
    AspectManager,
    AspectResource,
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    aspects_of,
)
from fawkes.core import Thread
from fawkes.errors import (
    AspectNotInitializedError,
    CannotFinalizeThreadError,
    CannotInitializeThreadError,
)


class AlphaAspect(Aspect):
    alpha = AspectResource[str]("AlphaAspect")
    alpha_param: ClassVar[str] = "class default"


class BetaAspect(Aspect):
    beta = AspectResource[int]("BetaAspect")


class GammaAspect(Aspect):
    pass


class Recording(AspectIniFin):
    """An initialiser that records its calls in a shared list (and may fail)."""

    def __init__(self, aspect: type[Aspect], calls: list[str], fail: bool = False) -> None:
        self.aspect = aspect
        self.calls = calls
        self.fail = fail

    def init(self, thread: Thread) -> None:
        self.calls.append(f"init {self.name}")
        if self.fail:
            raise OSError(f"{self.name} unavailable")
        if isinstance(thread, AlphaAspect):
            if self.aspect is AlphaAspect:
                thread.alpha = thread.alpha_param
        if isinstance(thread, BetaAspect) and self.aspect is BetaAspect:
            thread.beta = 7

    def finalize(self, thread: Thread) -> None:
        self.calls.append(f"finalize {self.name}")
        if self.aspect is AlphaAspect and isinstance(thread, AlphaAspect):
            del thread.alpha
        if self.aspect is BetaAspect and isinstance(thread, BetaAspect):
            del thread.beta


class ABG(Thread, AlphaAspect, BetaAspect, GammaAspect):
    pass


def _manager(calls: list[str], failing: type[Aspect] | None = None) -> AspectManager:
    am = AspectManager()
    for a in (AlphaAspect, BetaAspect, GammaAspect):
        am.register_inifin(Recording(a, calls, fail=a is failing))
    return am


def test_aspects_of_follows_the_bases() -> None:
    class Combined(AlphaAspect, GammaAspect):
        """A user's base combining aspects is not an aspect itself."""

    class T(Thread, BetaAspect, Combined):
        pass

    assert aspects_of(T()) == [BetaAspect, AlphaAspect, GammaAspect]
    assert aspects_of(Thread()) == []

    class Full(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect, ConfigurableAspect):
        pass

    assert aspects_of(Full()) == [
        BlockedTimingAspect,
        BlackBoardAspect,
        LoggingAspect,
        ConfigurableAspect,
    ]


def test_init_in_base_order_and_finalize_in_reverse() -> None:
    calls: list[str] = []
    am = _manager(calls)
    t = ABG()
    am.init_thread(t)
    assert calls == ["init AlphaAspect", "init BetaAspect", "init GammaAspect"]
    assert am.threads_with(BetaAspect) == [t]
    assert (t.alpha, t.beta) == ("class default", 7)
    calls.clear()
    am.finalize_thread(t)
    assert calls == ["finalize GammaAspect", "finalize BetaAspect", "finalize AlphaAspect"]
    assert am.threads_with(BetaAspect) == []


def test_a_failing_aspect_rolls_back_the_ones_before_it() -> None:
    calls: list[str] = []
    am = _manager(calls, failing=GammaAspect)
    t = ABG()
    with pytest.raises(CannotInitializeThreadError) as info:
        am.init_thread(t)
    assert info.value.aspect == "GammaAspect"
    assert info.value.thread == "ABG"
    assert isinstance(info.value.__cause__, OSError)
    assert "GammaAspect unavailable" in str(info.value)
    assert calls == [
        "init AlphaAspect",
        "init BetaAspect",
        "init GammaAspect",
        "finalize BetaAspect",
        "finalize AlphaAspect",
    ]
    assert not hasattr(t, "alpha") and not hasattr(t, "beta")
    assert all(am.threads_with(a) == [] for a in (AlphaAspect, BetaAspect, GammaAspect))


def test_an_aspect_without_initialiser_refuses_the_thread() -> None:
    calls: list[str] = []
    am = AspectManager()
    am.register_inifin(Recording(AlphaAspect, calls))
    with pytest.raises(CannotInitializeThreadError, match="no initialiser for aspect BetaAspect"):
        am.init_thread(ABG())
    assert calls == ["init AlphaAspect", "finalize AlphaAspect"]


def test_registry_refuses_duplicates_and_unregistering_a_used_aspect() -> None:
    calls: list[str] = []
    am = _manager(calls)
    with pytest.raises(ValueError, match="AlphaAspect"):
        am.register_inifin(Recording(AlphaAspect, calls))
    t = ABG()
    am.init_thread(t)
    with pytest.raises(CannotFinalizeThreadError, match="ABG"):
        am.unregister_inifin(AlphaAspect)
    assert am.has_aspect(AlphaAspect)
    am.finalize_thread(t)
    am.unregister_inifin(AlphaAspect)
    assert not am.has_aspect(AlphaAspect) and am.inifin(AlphaAspect) is None


def test_finalize_goes_on_after_a_failing_finaliser_and_reports_it() -> None:
    calls: list[str] = []

    class Grumpy(Recording):
        def finalize(self, thread: Thread) -> None:
            super().finalize(thread)
            raise RuntimeError("cannot let go")

    am = AspectManager()
    am.register_inifin(Recording(AlphaAspect, calls))
    am.register_inifin(Grumpy(BetaAspect, calls))
    am.register_inifin(Recording(GammaAspect, calls))
    t = ABG()
    am.init_thread(t)
    calls.clear()
    with pytest.raises(CannotFinalizeThreadError, match="BetaAspect"):
        am.finalize_thread(t)
    assert calls == ["finalize GammaAspect", "finalize BetaAspect", "finalize AlphaAspect"]


def test_resources_are_not_available_before_init_and_after_finalize() -> None:
    calls: list[str] = []
    am = _manager(calls)
    t = ABG()
    with pytest.raises(AspectNotInitializedError) as info:
        _ = t.alpha
    assert isinstance(info.value, AttributeError)
    assert "AlphaAspect" in str(info.value) and "ABG" in str(info.value)
    assert not hasattr(t, "alpha")
    am.init_thread(t)
    assert hasattr(t, "alpha")
    am.finalize_thread(t)
    assert not hasattr(t, "alpha")
    # The descriptor on the class is itself reachable (for introspection).
    assert isinstance(ABG.alpha, AspectResource)


@pytest.mark.parametrize(
    ("aspect", "attr"),
    [
        (BlackBoardAspect, "blackboard"),
        (ConfigurableAspect, "config"),
        (LoggingAspect, "logger"),
        (ClockAspect, "clock"),
    ],
)
def test_builtin_resources_raise_before_init(aspect: type[Aspect], attr: str) -> None:
    cls = type("T", (Thread, aspect), {})
    t = cls()
    with pytest.raises(AspectNotInitializedError):
        getattr(t, attr)
    assert not hasattr(t, attr)


def test_aspect_parameters_are_class_attributes_overridable_per_instance() -> None:
    calls: list[str] = []
    am = _manager(calls)
    a, b = ABG("a"), ABG("b")
    b.alpha_param = "instance value"  # type: ignore[misc]
    am.init_thread(a)
    am.init_thread(b)
    assert (a.alpha, b.alpha) == ("class default", "instance value")
