"""Reading the default layer from YAML files, as Fawkes' ``cfg/`` directory does.

A config directory holds ``config.yaml`` and a ``conf.d/`` directory. The files are read in
this order, each at most once (where it is first named), later files overriding earlier ones
value by value:

1. ``config.yaml``, then every ``conf.d/*.yaml`` in name order (hidden files skipped);
2. right after a file, the files it names in its ``include:`` list, in the order named, each
   followed by its own includes (depth-first);
3. last the ``!host-specific`` file, if one is named and exists.

An ``include:`` list is the top-level ``include`` key of a document, or -- the Fawkes form --
the first of two documents in a file (the *meta document*), the second holding the values::

    %YAML 1.2
    %TAG ! tag:fawkesrobotics.org,cfg/
    ---
    include:
      - !ignore-missing conf.d/      # a directory: its *.yaml files in name order
      - extra/*.yaml                 # a glob (no match is no error)
      - robot-$host.yaml             # $host is replaced by the host name
      - !host-specific host.yaml     # optional, read after all other files
    ---
    fawkes:
      mainapp:
        desired_loop_time: 33333

Include names are relative to the including file. A missing file or directory is an error
unless tagged ``!ignore-missing``. Nested mappings give the paths (``/fawkes/mainapp/...``);
a key may contain ``/`` itself (``ballposlog/log_level: 0``).

Scalars follow the YAML 1.2 core schema, except that ``yes/no/on/off`` are booleans as in
Fawkes and dates stay strings: integers ≥ 0 are ``uint``, negative ones ``int``; ``1.5``,
``1e3``, ``.inf`` are ``float``; quoted scalars are strings. A list holds scalars of one type
(integers mixed with floats give ``float[]``). ``null``, mappings inside lists, lists inside
lists and other tags are errors naming the file, line, path and value. The Fawkes tags
``!tcp-port``/``!udp-port`` (a uint 1..65535), ``!ipv4``/``!ipv6`` (a checked address
string), ``!url`` and ``!frame`` (strings) are understood.
"""

from __future__ import annotations

import glob
import ipaddress
import os
import re
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Union

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from fawkes.config.values import (
    INT_MIN,
    UINT_MAX,
    ConfigValue,
    Scalar,
    TypedValue,
    type_of_list,
)
from fawkes.errors import ConfigError

__all__ = ["load_defaults", "parse_value"]

_FAWKES_TAG = "tag:fawkesrobotics.org,cfg/"
_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
_MERGE = "tag:yaml.org,2002:merge"
_SEQ = "tag:yaml.org,2002:seq"
_MAP = "tag:yaml.org,2002:map"
#: Deepest nesting of mappings and lists a file may have. Fawkes' files nest a handful of
#: levels; the limit keeps PyYAML's recursive composer (and ours) far from Python's
#: recursion limit, so a hostile file is a ConfigError, not a RecursionError.
MAX_DEPTH = 64


class _Loader(yaml.SafeLoader):
    """A YAML loader with Fawkes' scalar resolution (YAML 1.2 core plus yes/no/on/off)."""


_Loader.yaml_implicit_resolvers = {}
_Loader.add_implicit_resolver(
    _BOOL,
    re.compile(r"^(?:true|True|TRUE|false|False|FALSE|yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF)$"),
    list("tTfFyYnNoO"),
)
_Loader.add_implicit_resolver(
    _INT,
    re.compile(r"^(?:[-+]?[0-9][0-9_]*|0x[0-9a-fA-F_]+|0o[0-7_]+|0b[01_]+)$"),
    list("-+0123456789"),
)
_Loader.add_implicit_resolver(
    _FLOAT,
    re.compile(
        r"^(?:[-+]?(?:\.[0-9][0-9_]*|[0-9][0-9_]*\.[0-9_]*|[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+0123456789."),
)
_Loader.add_implicit_resolver(_NULL, re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""])
_Loader.add_implicit_resolver(_MERGE, re.compile(r"^(?:<<)$"), ["<"])

_CSafeLoader: type[yaml.SafeLoader] | None = getattr(yaml, "CSafeLoader", None)
if _CSafeLoader is not None:

    class _FastLoader(_CSafeLoader):  # type: ignore[valid-type,misc]
        """:class:`_Loader`'s resolution on libyaml's parser (several times faster)."""

    _FastLoader.yaml_implicit_resolvers = _Loader.yaml_implicit_resolvers
    _FAST: type[yaml.SafeLoader] | None = _FastLoader
else:  # pragma: no cover - PyYAML built without libyaml
    _FAST = None


def _compose_documents(text: str, source: str) -> list[Node]:
    """The non-empty documents of ``text`` (depth-checked), on libyaml's parser if PyYAML has
    it: every ``fawkes run`` reads the defaults before it can start anything.

    A text libyaml refuses is read again by PyYAML's own parser, so what is accepted and
    every error message stay exactly those of :class:`_Loader`.

    Raises:
        ConfigError: For nesting deeper than :data:`MAX_DEPTH`.
        yaml.YAMLError: For a syntax error.
    """
    if _FAST is not None:
        try:
            check_depth(text, source, _FAST)
            return [d for d in yaml.compose_all(text, Loader=_FAST) if d is not None]
        except (yaml.YAMLError, ConfigError):
            pass
    check_depth(text, source)
    return [d for d in yaml.compose_all(text, Loader=_Loader) if d is not None]


_TRUE = frozenset({"true", "yes", "on"})
_FALSE = frozenset({"false", "no", "off"})
_DECIMAL = re.compile(r"[-+]?[0-9]+")
_YAML_FILE = re.compile(r"^[^.].*\.yaml$")
_MAX_ENTRIES = 100_000  # per file, counting aliases expanded: a guard against YAML bombs

_Tree = dict[str, Union["_Tree", TypedValue]]


class _Include:
    """One entry of an ``include:`` list."""

    def __init__(self, name: str, ignore_missing: bool, host_specific: bool, where: str) -> None:
        self.name = name
        self.ignore_missing = ignore_missing
        self.host_specific = host_specific
        self.where = where


def _local_tag(tag: str) -> str | None:
    """The name of a Fawkes tag (``!tcp-port`` with or without the %TAG directive)."""
    if tag.startswith(_FAWKES_TAG):
        return tag[len(_FAWKES_TAG) :]
    if tag.startswith("!") and not tag.startswith("!!"):
        return tag[1:]
    return None


class _FileReader:
    """Turns the documents of one YAML file into a value tree and a list of includes."""

    def __init__(self, source: str, sources: dict[str, str] | None = None) -> None:
        self.source = source
        self.sources = sources
        self.includes: list[_Include] = []
        self._walking: set[int] = set()
        self._entries = 0

    def error(self, node: Node | None, problem: str, path: str | None = None) -> ConfigError:
        where = self.source if node is None else f"{self.source}:{node.start_mark.line + 1}"
        return ConfigError(f"{where}: {problem}", path=path)

    # ---------------------------------------------------------------- scalars

    def _int(self, node: ScalarNode, path: str) -> TypedValue:
        text = node.value.replace("_", "").strip()
        try:
            value = int(text, 10) if _DECIMAL.fullmatch(text) else int(text, 0)
        except ValueError:
            raise self.error(node, f"{path}: {node.value!r} is not an integer", path) from None
        if not INT_MIN <= value <= UINT_MAX:
            raise self.error(node, f"{path}: integer {value} is out of range", path)
        return TypedValue("int" if value < 0 else "uint", value)

    def _float(self, node: ScalarNode, path: str) -> TypedValue:
        text = node.value.replace("_", "").strip().lower()
        if text.endswith(".inf"):
            return TypedValue("float", float(text[:-4] + "inf"))
        if text == ".nan":
            return TypedValue("float", float("nan"))
        try:
            return TypedValue("float", float(text))
        except ValueError:
            raise self.error(node, f"{path}: {node.value!r} is not a float", path) from None

    def scalar(self, node: ScalarNode, path: str) -> TypedValue:
        """The typed value of a scalar node at ``path``."""
        tag = node.tag
        if tag == _STR:
            return TypedValue("string", node.value)
        if tag == _INT:
            return self._int(node, path)
        if tag == _FLOAT:
            return self._float(node, path)
        if tag == _BOOL:
            text = node.value.strip().lower()
            if text in _TRUE or text in _FALSE:
                return TypedValue("bool", text in _TRUE)
            raise self.error(node, f"{path}: {node.value!r} is not a bool", path)
        if tag == _NULL:
            raise self.error(
                node, f"{path}: null value {node.value!r} is not supported (no type)", path
            )
        local = _local_tag(tag)
        if local in ("tcp-port", "udp-port"):
            port = self._int(node, path)
            if not (isinstance(port.value, int) and 1 <= port.value <= 65535):
                raise self.error(node, f"{path}: port {node.value!r} is not in 1..65535", path)
            return TypedValue("uint", port.value)
        if local in ("ipv4", "ipv6"):
            try:
                if local == "ipv4":
                    ipaddress.IPv4Address(node.value)
                else:
                    ipaddress.IPv6Address(node.value)
            except ValueError:
                raise self.error(
                    node, f"{path}: {node.value!r} is not an {local.upper()} address", path
                ) from None
            return TypedValue("string", node.value)
        if local in ("url", "frame"):
            return TypedValue("string", node.value)
        raise self.error(node, f"{path}: value {node.value!r} has unsupported tag {tag}", path)

    def check_tag(self, node: Node, path: str) -> None:
        """Refuse a list or mapping with an explicit tag (``!!python/object:...``, ``!!set``).

        Only plain YAML lists and mappings carry configuration; any other tag is an error
        (scalars are checked by :meth:`scalar`), never silently read as a string list.
        """
        plain = _SEQ if isinstance(node, SequenceNode) else _MAP
        if isinstance(node, (SequenceNode, MappingNode)) and node.tag != plain:
            kind = "list" if isinstance(node, SequenceNode) else "mapping"
            raise self.error(
                node, f"{path}: {kind} {_excerpt(node)} has unsupported tag {node.tag}", path
            )

    def sequence(self, node: SequenceNode, path: str) -> TypedValue:
        """The typed list value of a sequence node at ``path``."""
        self.check_tag(node, path)
        items: list[TypedValue] = []
        for index, item in enumerate(node.value):
            if not isinstance(item, ScalarNode):
                kind = "mapping" if isinstance(item, MappingNode) else "list"
                raise self.error(
                    item,
                    f"{path}: element {index} is a {kind}; lists hold scalars only "
                    f"(value {_excerpt(item)})",
                    path,
                )
            try:
                items.append(self.scalar(item, f"{path}[{index}]"))
            except ConfigError as exc:
                exc.path = path
                raise
        list_type = type_of_list([item.type for item in items])
        if list_type is None:
            kinds = ", ".join(sorted({item.type for item in items}))
            values = [item.value for item in items]
            raise self.error(node, f"{path}: list {values!r} mixes element types ({kinds})", path)
        values_out: list[Scalar] = []
        for item in items:
            scalar = item.value
            assert not isinstance(scalar, tuple)
            values_out.append(float(scalar) if list_type == "float[]" else scalar)
        return TypedValue(list_type, tuple(values_out))

    def value(self, node: Node, path: str) -> TypedValue:
        """The typed value of a leaf node (scalar or list)."""
        if isinstance(node, ScalarNode):
            return self.scalar(node, path)
        if isinstance(node, SequenceNode):
            return self.sequence(node, path)
        raise self.error(node, f"{path}: unsupported value {_excerpt(node)}", path)

    # ---------------------------------------------------------------- mappings

    def mapping(self, node: MappingNode, parts: list[str], tree: _Tree) -> None:
        """Add the values of a mapping node below ``parts`` to ``tree``."""
        if id(node) in self._walking:
            raise self.error(node, f"/{'/'.join(parts)}: recursive alias")
        self.check_tag(node, "/" + "/".join(parts))
        if len(parts) > MAX_DEPTH:
            raise self.error(node, f"/{'/'.join(parts[:4])}/...: nested deeper than {MAX_DEPTH}")
        self._walking.add(id(node))
        try:
            merges = [(k, v) for k, v in node.value if k.tag == _MERGE]
            plain = [(k, v) for k, v in node.value if k.tag != _MERGE]
            for _key, value in merges:
                sources = value.value if isinstance(value, SequenceNode) else [value]
                for source in sources:
                    if not isinstance(source, MappingNode):
                        raise self.error(source, "'<<' merges mappings only")
                    self.mapping(source, parts, tree)
            for key, value in plain:
                if not isinstance(key, ScalarNode):
                    raise self.error(key, f"/{'/'.join(parts)}: a key must be a scalar")
                sub = [p for p in key.value.split("/") if p]
                if not sub:
                    raise self.error(key, f"/{'/'.join(parts)}: empty key {key.value!r}")
                self.entry(value, [*parts, *sub], tree)
        finally:
            self._walking.discard(id(node))

    def entry(self, node: Node, parts: list[str], tree: _Tree) -> None:
        """Put the value or subtree of ``node`` at ``parts`` into ``tree``."""
        self._entries += 1 + (len(node.value) if isinstance(node, SequenceNode) else 0)
        if self._entries > _MAX_ENTRIES:
            raise self.error(node, f"more than {_MAX_ENTRIES} entries (alias expansion?)")
        here = tree
        for part in parts[:-1]:
            child = here.get(part)
            if not isinstance(child, dict):
                child = {}
                here[part] = child
            here = child
        last = parts[-1]
        if isinstance(node, MappingNode):
            child = here.get(last)
            if not isinstance(child, dict):
                child = {}
                here[last] = child
            self.mapping(node, parts, tree)
        else:
            path = "/" + "/".join(parts)
            here[last] = self.value(node, path)
            if self.sources is not None:
                self.sources[path] = f"{self.source}:{node.start_mark.line + 1}"

    # ---------------------------------------------------------------- documents

    def include_list(self, node: Node) -> None:
        """Record the entries of an ``include:`` value."""
        self.check_tag(node, "include")
        entries = node.value if isinstance(node, SequenceNode) else [node]
        for entry in entries:
            if not isinstance(entry, ScalarNode) or not entry.value.strip():
                raise self.error(entry, "an include entry must be a non-empty file name")
            local = _local_tag(entry.tag)
            if local not in (None, "ignore-missing", "host-specific"):
                raise self.error(entry, f"unsupported tag {entry.tag} on include {entry.value!r}")
            self.includes.append(
                _Include(
                    entry.value.strip(),
                    ignore_missing=local == "ignore-missing",
                    host_specific=local == "host-specific",
                    where=f"{self.source}:{entry.start_mark.line + 1}",
                )
            )

    def document(self, node: Node, tree: _Tree, meta: bool) -> None:
        """Read one document: a meta document (includes only) or a config document."""
        if isinstance(node, ScalarNode) and node.tag == _NULL:
            return
        if not isinstance(node, MappingNode):
            raise self.error(node, "a configuration document must be a mapping")
        rest: list[tuple[Node, Node]] = []
        for key, value in node.value:
            if isinstance(key, ScalarNode) and key.value == "include" and key.tag != _MERGE:
                self.include_list(value)
            elif meta:
                raise self.error(key, f"unexpected key {key.value!r} in the meta document")
            else:
                rest.append((key, value))
        if rest:
            self.mapping(MappingNode(node.tag, rest, node.start_mark, node.end_mark), [], tree)

    def read(self, text: str) -> _Tree:
        """Parse the text of the file and return its value tree."""
        try:
            documents = _compose_documents(text, self.source)
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            problem = exc.problem or exc.context or "invalid YAML"
            if mark is None:
                raise ConfigError(f"{self.source}: YAML syntax error: {problem}") from exc
            raise ConfigError(
                f"{self.source}:{mark.line + 1}:{mark.column + 1}: YAML syntax error: {problem}"
            ) from exc
        except yaml.YAMLError as exc:
            raise ConfigError(f"{self.source}: invalid YAML: {exc}") from exc
        tree: _Tree = {}
        for index, document in enumerate(documents):
            self.document(document, tree, meta=len(documents) > 1 and index == 0)
        return tree


def check_depth(text: str, source: str, loader: type[yaml.SafeLoader] = _Loader) -> None:
    """Refuse YAML nested deeper than :data:`MAX_DEPTH` before it is composed.

    PyYAML's parser is a state machine (no recursion), its composer is recursive: scanning
    the events first turns ``{a: {a: {a: ...}}}`` 5,000 levels deep into one error line.

    Raises:
        ConfigError: Naming the file and line where the limit is crossed.
        yaml.YAMLError: For a syntax error (reported by the caller).
    """
    # One frame per open collection: [is_mapping, expecting_key, last key]; keys give the
    # path named in the error.
    frames: list[list[object]] = []

    def after_value() -> None:
        if frames and frames[-1][0]:
            frames[-1][1] = True

    for event in yaml.parse(text, Loader=loader):
        if isinstance(event, yaml.CollectionStartEvent):
            if len(frames) >= MAX_DEPTH:
                keys = [str(f[2]) for f in frames if f[0] and f[2] is not None]
                shown = "/" + "/".join(keys[:4]) + ("/..." if len(keys) > 4 else "")
                line = event.start_mark.line + 1 if event.start_mark is not None else 0
                raise ConfigError(
                    f"{source}:{line}: {shown}: mappings and lists nested deeper than "
                    f"{MAX_DEPTH} levels",
                    path=shown,
                )
            if frames and frames[-1][0]:
                frames[-1][1] = False  # a collection as a value (or a complex key)
            frames.append([isinstance(event, yaml.MappingStartEvent), True, None])
        elif isinstance(event, yaml.CollectionEndEvent):
            frames.pop()
            after_value()
        elif isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent)):
            if frames and frames[-1][0] and frames[-1][1]:
                frames[-1][1] = False
                frames[-1][2] = getattr(event, "value", "*")
            else:
                after_value()


def _excerpt(node: Node) -> str:
    """A short text of a node for error messages."""
    if isinstance(node, ScalarNode):
        return repr(node.value)
    if isinstance(node, SequenceNode):
        return "[" + ", ".join(_excerpt(item) for item in node.value[:4]) + "]"
    if isinstance(node, MappingNode):
        pairs = [f"{_excerpt(k)}: {_excerpt(v)}" for k, v in node.value[:4]]
        return "{" + ", ".join(pairs) + "}"
    return repr(node)


def _merge(into: _Tree, tree: _Tree) -> None:
    """Merge ``tree`` into ``into``; values of ``tree`` win, mappings merge key by key."""
    for key, value in tree.items():
        existing = into.get(key)
        if isinstance(value, dict) and isinstance(existing, dict):
            _merge(existing, value)
        else:
            into[key] = value


def _flatten(tree: _Tree, prefix: str, out: dict[str, TypedValue]) -> None:
    for key, value in tree.items():
        path = f"{prefix}/{key}"
        if isinstance(value, dict):
            _flatten(value, path, out)
        else:
            out[path] = value


def _yaml_files(directory: Path) -> list[Path]:
    """The ``*.yaml`` files of a directory in name order, hidden files skipped."""
    return sorted(
        (p for p in directory.iterdir() if _YAML_FILE.match(p.name) and p.is_file()),
        key=lambda p: p.name,
    )


def _resolve(include: _Include, base: Path) -> list[Path]:
    """The files an include entry names (relative to ``base``)."""
    name = include.name.replace("$host", socket.gethostname())
    target = base / name
    if name.endswith("/"):
        if not target.is_dir():
            if include.ignore_missing:
                return []
            raise ConfigError(f"{include.where}: included directory {target} does not exist")
        return _yaml_files(target)
    if any(c in name for c in "*?["):
        return [Path(p) for p in sorted(glob.glob(os.fspath(target))) if Path(p).is_file()]
    if not target.is_file():
        if include.ignore_missing:
            return []
        raise ConfigError(f"{include.where}: included file {target} does not exist")
    return [target]


def load_defaults(
    location: str | os.PathLike[str], sources: dict[str, str] | None = None
) -> dict[str, TypedValue]:
    """Read the default layer from a config directory (or a single YAML file).

    Args:
        location: A directory with ``config.yaml`` and/or ``conf.d/``, or one YAML file.
        sources: If given, filled with ``path -> "file:line"`` of the value that won, so
            that a later error about a value can name where it was written.

    Returns:
        The values by path (``/a/b/c``).

    Raises:
        ConfigError: If the location does not exist, a file cannot be read, has a YAML
            syntax error (message: ``file:line:column``), holds an unsupported value
            (message names file, line, path and value) or names a missing include.
    """
    root = Path(location)
    top: list[tuple[Path, bool]] = []
    if root.is_dir():
        main = root / "config.yaml"
        if main.is_file():
            top.append((main, False))
        conf_d = root / "conf.d"
        if conf_d.is_dir():
            top.extend((p, False) for p in _yaml_files(conf_d))
    elif root.is_file():
        top.append((root, False))
    else:
        raise ConfigError(f"config directory {root} does not exist")

    seen: set[Path] = set()
    host_file: _Include | None = None
    host_base = root
    tree: _Tree = {}

    def read_file(file: Path, ignore_missing: bool) -> list[_Include]:
        try:
            text = file.read_text(encoding="utf-8")
        except FileNotFoundError:
            if ignore_missing:
                return []
            raise ConfigError(f"{file}: cannot read config file: no such file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{file}: cannot read config file: {exc}") from exc
        reader = _FileReader(str(file), sources)
        _merge(tree, reader.read(text))
        return reader.includes

    # Depth-first: a file, then each file it includes (with that file's includes) in order.
    # An explicit stack of pending file lists keeps long include chains off the call stack.
    stack: list[Iterator[tuple[Path, bool]]] = [iter(top)]
    while stack:
        pending = next(stack[-1], None)
        if pending is None:
            stack.pop()
            continue
        file, ignore_missing = pending
        resolved = file.resolve()
        if resolved in seen:
            continue
        seen.add(resolved)
        targets: list[tuple[Path, bool]] = []
        for include in read_file(file, ignore_missing):
            if include.host_specific:
                if host_file is not None:
                    raise ConfigError(
                        f"{include.where}: only one host-specific file may be named "
                        f"(already {host_file.name!r} at {host_file.where})"
                    )
                host_file, host_base = include, file.parent
                continue
            targets.extend((t, include.ignore_missing) for t in _resolve(include, file.parent))
        stack.append(iter(targets))
    if host_file is not None:
        host_file.ignore_missing = True
        for target in _resolve(host_file, host_base):
            if target.resolve() not in seen:
                read_file(target, True)

    out: dict[str, TypedValue] = {}
    _flatten(tree, "", out)
    return out


def parse_value(text: str) -> ConfigValue:
    """Parse one value written in YAML (a scalar or a flow list) with the rules above.

    For tools such as ``fawkes config set``: ``"5"`` gives uint 5, ``"-1"`` int,
    ``"[1, 2]"`` uint[], ``"true"`` bool, ``"abc"`` and ``"'5'"`` strings.

    Raises:
        ConfigError: If the text is not a scalar or a list of scalars.
    """
    try:
        check_depth(text, f"value {text[:40]!r}")
        node = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        raise ConfigError(f"value {text!r} is not valid YAML: {exc.problem}") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"value {text!r} is not valid YAML: {exc}") from exc
    if node is None or isinstance(node, MappingNode):
        raise ConfigError(f"value {text!r} is not a scalar or a list")
    try:
        return _FileReader("<value>").value(node, "<value>").public()
    except ConfigError as exc:
        problem = str(exc).split("<value>: ", 1)[-1]
        raise ConfigError(f"value {text!r}: {problem}") from None
