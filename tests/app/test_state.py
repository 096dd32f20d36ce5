"""``Application``'s life-cycle state: one state at a time, clear errors for what it refuses."""

from __future__ import annotations

import pytest

from fawkes.app import Application, ApplicationState
from fawkes.config import Configuration
from fawkes.errors import ApplicationStateError, FawkesError


def _app() -> Application:
    config = Configuration()
    config.set_default_uint("/fawkes/mainapp/desired_loop_time", 5_000)
    return Application(config)


def test_new_stepping_running_stopped() -> None:
    app = _app()
    assert app.state is ApplicationState.NEW
    assert not app.is_running()
    app.step()
    assert app.state is ApplicationState.STEPPING
    assert not app.is_running()
    app.start()
    assert app.state is ApplicationState.RUNNING
    assert app.is_running()
    app.stop()
    assert app.state is ApplicationState.STOPPED
    assert not app.is_running()


def test_start_and_stop_straight_from_new() -> None:
    app = _app()
    app.stop()
    assert app.state is ApplicationState.STOPPED
    with pytest.raises(ApplicationStateError, match="stopped; create a new one") as info:
        app.start()
    assert info.value.state == "stopped"
    assert isinstance(info.value, FawkesError)
    assert isinstance(info.value, RuntimeError)


def test_step_is_refused_while_running_and_once_stopped() -> None:
    app = _app()
    app.start()
    try:
        with pytest.raises(ApplicationStateError, match="not started") as info:
            app.step()
        assert info.value.state == "running"
        assert app.state is ApplicationState.RUNNING
    finally:
        app.stop()
    with pytest.raises(ApplicationStateError, match="stopped") as info:
        app.step()
    assert info.value.state == "stopped"
    assert app.state is ApplicationState.STOPPED
