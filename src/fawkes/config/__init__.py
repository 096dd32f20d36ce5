"""The configuration database (Fawkes' ``libs/config``).

Values live at paths like ``/fawkes/mainapp/desired_loop_time`` and have one of the types
``int``, ``uint``, ``float``, ``bool``, ``string`` or a list of one of them (``int[]``, ...).
A :class:`Configuration` has two layers: defaults read from YAML files (a config directory
with ``config.yaml`` and ``conf.d/*.yaml``, see :func:`load_defaults`), overridden by host
values stored at once in a SQLite database. :class:`ConfigurationChangeHandler` objects hear
about changes below a path prefix. :func:`default_config_dir` is the directory of the
framework's shipped defaults. :func:`load_launch_file` reads a launch file for
``fawkes run -f`` (instance name, plugins, plugin paths, config values for one run).
:class:`ConfigReader` is the read side as a Protocol: what components that only read settings
take (a ``Configuration`` is one).
"""

from fawkes.config.change_handler import ChangeHandler, ConfigurationChangeHandler
from fawkes.config.configuration import Configuration
from fawkes.config.launch import LaunchFile, load_launch_file
from fawkes.config.locations import default_config_dir, default_db_path
from fawkes.config.reader import ConfigReader
from fawkes.config.values import (
    LIST_TYPES,
    SCALAR_TYPES,
    VALUE_TYPES,
    ConfigEntry,
    ConfigValue,
    TypedValue,
)
from fawkes.config.yaml_loader import load_defaults, parse_value

__all__ = [
    "LIST_TYPES",
    "SCALAR_TYPES",
    "VALUE_TYPES",
    "ChangeHandler",
    "ConfigEntry",
    "ConfigReader",
    "ConfigValue",
    "Configuration",
    "ConfigurationChangeHandler",
    "LaunchFile",
    "TypedValue",
    "default_config_dir",
    "default_db_path",
    "load_defaults",
    "load_launch_file",
    "parse_value",
]
