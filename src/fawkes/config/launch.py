"""Launch files: one YAML file that describes a deployment for ``fawkes run -f FILE``.

A launch file names the instance, the plugins to load (in order), extra plugin directories
and configuration values for this run; nothing in it is written to the host database::

    # robot.yaml
    name: robot1                  # the instance name (fawkes run --name overrides it)
    plugin_paths: [plugins]       # directories searched for plugins, relative to this file
    plugins: [demo, counter]      # or "demo,counter"; loaded after /fawkes/mainapp/plugins
    config:                       # values for this run, as in a config file
      webview:
        port: 8090
      /demo/agent/enabled: false  # a key may be a whole path

Every key is optional; an unknown key is an error naming the file and line. ``isolated:``
names plugins that run in their own worker process (SPEC §16): each becomes the value
``/fawkes/plugins/<name>/isolated: true`` of this run (the plugin is loaded by ``plugins``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from fawkes._names import PLUGIN_NAME_RULE, is_plugin_name
from fawkes.config.values import TypedValue
from fawkes.config.yaml_loader import _STR, _FileReader, _flatten, _Loader, _Tree, check_depth
from fawkes.errors import ConfigError

__all__ = ["ISOLATED_KEY", "LAUNCH_KEYS", "LaunchFile", "load_launch_file"]

#: The config key that runs plugin ``{name}`` in a worker process (SPEC §16).
ISOLATED_KEY = "/fawkes/plugins/{name}/isolated"

#: The top-level keys a launch file may have.
LAUNCH_KEYS = ("name", "plugins", "plugin_paths", "config", "isolated")


@dataclass(frozen=True)
class LaunchFile:
    """What a launch file asks for.

    Attributes:
        path: The file.
        name: The instance name, or None.
        plugins: Plugin names to load, in order.
        plugin_paths: Plugin directories (absolute; relative ones are resolved against the
            file's directory).
        values: Configuration values for this run, by path.
        sources: ``path -> "file:line"`` of each value, for error messages.
    """

    path: Path
    name: str | None = None
    plugins: list[str] = field(default_factory=list)
    plugin_paths: list[Path] = field(default_factory=list)
    values: dict[str, TypedValue] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)


def _strings(reader: _FileReader, node: Node, key: str, split_commas: bool) -> list[str]:
    """A string or a list of strings (``"a,b"`` splits if ``split_commas``)."""
    if isinstance(node, ScalarNode) and node.tag == _STR:
        items = node.value.split(",") if split_commas else [node.value]
        return [i.strip() for i in items if i.strip()]
    if isinstance(node, SequenceNode):
        reader.check_tag(node, key)
        out = []
        for item in node.value:
            if not (isinstance(item, ScalarNode) and item.tag == _STR and item.value.strip()):
                raise reader.error(item, f"{key}: expected a name, got {_text(item)}", key)
            out.append(item.value.strip())
        return out
    raise reader.error(node, f"{key}: expected a string or a list of strings", key)


def _text(node: Node) -> str:
    return repr(node.value) if isinstance(node, ScalarNode) else "a list or mapping"


def load_launch_file(path: str | os.PathLike[str]) -> LaunchFile:
    """Read a launch file (see the module documentation).

    Raises:
        ConfigError: If the file cannot be read, is not valid YAML, has an unknown key, a
            value of the wrong kind, a config value the config files would refuse, or an
            isolated plugin name that is not a plugin name; the message names the file and
            line.
    """
    file = Path(path)
    source = str(file)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"launch file {source}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"launch file {source}: cannot read it: {exc}") from exc
    sources: dict[str, str] = {}
    reader = _FileReader(source, sources)
    try:
        check_depth(text, source)
        root = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = source if mark is None else f"{source}:{mark.line + 1}:{mark.column + 1}"
        raise ConfigError(f"{where}: YAML syntax error: {exc.problem or exc.context}") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: invalid YAML: {exc}") from exc
    if root is None:
        return LaunchFile(file)
    if not isinstance(root, MappingNode):
        raise reader.error(root, "a launch file must be a mapping (name, plugins, config, ...)")
    reader.check_tag(root, "/")
    name: str | None = None
    plugins: list[str] = []
    paths: list[Path] = []
    tree: _Tree = {}
    seen: set[str] = set()
    isolated: list[str] = []
    for key_node, value in root.value:
        key = key_node.value if isinstance(key_node, ScalarNode) else None
        if key not in LAUNCH_KEYS:
            raise reader.error(
                key_node,
                f"unknown key {key if key is not None else _text(key_node)!r} "
                f"(a launch file has: {', '.join(LAUNCH_KEYS)})",
            )
        if key in seen:
            raise reader.error(key_node, f"key {key!r} is given twice")
        seen.add(key)
        if key == "name":
            if not (isinstance(value, ScalarNode) and value.tag == _STR and value.value.strip()):
                raise reader.error(value, f"name: expected an instance name, got {_text(value)}")
            name = value.value.strip()
        elif key == "plugins":
            plugins = _strings(reader, value, "plugins", split_commas=True)
        elif key == "plugin_paths":
            for entry in _strings(reader, value, "plugin_paths", split_commas=False):
                d = Path(entry).expanduser()
                paths.append(d if d.is_absolute() else (file.parent / d).resolve())
        elif key == "config":
            if not isinstance(value, MappingNode):
                raise reader.error(value, "config: expected a mapping of configuration values")
            reader.mapping(value, [], tree)
        else:  # isolated
            for entry in _strings(reader, value, "isolated", split_commas=True):
                if not is_plugin_name(entry):
                    raise reader.error(value, f"isolated: {entry!r} is not a plugin name: "
                                       f"{PLUGIN_NAME_RULE}")  # fmt: skip
                isolated.append(entry)
    values: dict[str, TypedValue] = {}
    _flatten(tree, "", values)
    for entry in isolated:
        key = ISOLATED_KEY.format(name=entry)
        values[key] = TypedValue("bool", True)
        sources.setdefault(key, source)
    return LaunchFile(file, name, plugins, paths, values, sources)
