"""Where the shipped defaults and the host database live."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["default_config_dir", "default_db_path"]


def default_config_dir() -> Path:
    """The config directory shipped with fawkes-py (``fawkes/config/defaults``).

    It holds the framework's defaults (main loop, network, logging, plugins, web view); see
    ``docs/config.md``. ``fawkes run`` reads it unless ``--config-dir`` is given.
    """
    return Path(__file__).resolve().parent / "defaults"


def default_db_path() -> Path:
    """The host database ``fawkes run`` uses without ``--config-db``.

    ``$XDG_STATE_HOME/fawkes/config.db``, i.e. ``~/.local/state/fawkes/config.db`` by default.
    """
    state = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(state) / "fawkes" / "config.db"
