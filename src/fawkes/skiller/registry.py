"""``SkillRegistry``: the skills the skiller knows, and where they come from.

Three sources, later ones replacing earlier skills of the same name:

1. the built-in skills of :mod:`fawkes.skiller.skills` (``wait``, ``say``, ``goto``,
   ``relgoto``, ``stop``);
2. entry points of the group ``fawkes.skills`` (value ``module:Class`` for one skill, or
   ``module`` for every skill class defined in it);
3. the ``*.py`` files in the directories of ``/skiller/paths`` (every skill class defined in a
   file). :meth:`SkillRegistry.check_reload` re-imports a file whose modification time or
   size changed and drops the skills of a deleted one.

A module that fails to import does not stop the others: its error is kept in
:attr:`SkillRegistry.errors` (path → message) and returned by :meth:`discover`.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from fawkes._entry_points import entry_points
from fawkes.errors import SkillDefinitionError
from fawkes.skiller.hsm import Skill

__all__ = ["BUILTIN_MODULES", "ENTRY_POINT_GROUP", "SkillRegistry", "SkillSource"]

ENTRY_POINT_GROUP = "fawkes.skills"
"""The entry point group of skill packages."""

BUILTIN_MODULES = (
    "fawkes.skiller.skills.basic",
    "fawkes.skiller.skills.navigation",
)
"""Modules of the built-in skills."""


@dataclass(frozen=True, slots=True)
class SkillSource:
    """Where a skill came from.

    Attributes:
        kind: ``"builtin"``, ``"entry_point"`` or ``"path"``.
        origin: The module name or file path.
    """

    kind: str
    origin: str


def skills_of(module: ModuleType) -> list[type[Skill]]:
    """The skill classes defined in ``module`` (not imported into it), in definition order."""
    out = []
    for obj in vars(module).values():
        if (
            inspect.isclass(obj)
            and issubclass(obj, Skill)
            and obj is not Skill
            and obj.__module__ == module.__name__
            and obj.name
            and obj.states
        ):
            out.append(obj)
    return out


class SkillRegistry:
    """Skill classes by name.

    Attributes:
        errors: Modules or files that failed to load: origin → error text.
        sources: Where each skill came from.
    """

    def __init__(self) -> None:
        self._skills: dict[str, type[Skill]] = {}
        self.sources: dict[str, SkillSource] = {}
        self.errors: dict[str, str] = {}
        self._shadowed: dict[str, list[tuple[type[Skill], SkillSource]]] = {}
        self._paths: list[Path] = []
        self._files: dict[Path, tuple[int, int, list[str]]] = {}
        self.generation = 0

    @classmethod
    def with_builtins(cls) -> SkillRegistry:
        """A registry of the built-in skills only."""
        r = cls()
        r._load_builtins()
        return r

    # ------------------------------------------------------------------ lookup

    def get(self, name: str) -> type[Skill] | None:
        """The skill class called ``name``, or None."""
        return self._skills.get(name)

    def names(self) -> list[str]:
        """Every skill name, sorted."""
        return sorted(self._skills)

    def add(self, cls: type[Skill], source: SkillSource | None = None) -> None:
        """Register (or replace) a skill class.

        Raises:
            SkillDefinitionError: If ``cls`` is not a complete skill class.
        """
        if not (inspect.isclass(cls) and issubclass(cls, Skill) and cls.name and cls.states):
            raise SkillDefinitionError(f"{cls!r} is not a skill class with a name and states")
        src = source or SkillSource("added", cls.__module__)
        old = self._skills.get(cls.name)
        if old is not None and self.sources[cls.name].origin != src.origin:
            self._shadowed.setdefault(cls.name, []).append((old, self.sources[cls.name]))
        self._skills[cls.name] = cls
        self.sources[cls.name] = src
        self.generation += 1

    def remove(self, name: str) -> None:
        """Forget skill ``name`` (a no-op if unknown); a skill it replaced comes back."""
        if self._skills.pop(name, None) is not None:
            self.sources.pop(name, None)
            shadowed = self._shadowed.get(name)
            if shadowed:
                cls, src = shadowed.pop()
                self._skills[name] = cls
                self.sources[name] = src
            self.generation += 1

    def describe(self) -> list[dict[str, object]]:
        """Every skill's description (:meth:`Skill.describe`) with its source, by name."""
        out: list[dict[str, object]] = []
        for name in self.names():
            d: dict[str, object] = dict(self._skills[name].describe())
            src = self.sources[name]
            d["source"] = f"{src.kind}: {src.origin}"
            out.append(d)
        return out

    # ------------------------------------------------------------------ discovery

    def discover(self, paths: list[str] | tuple[str, ...] = ()) -> dict[str, str]:
        """Load the built-ins, the entry points and the files in ``paths``.

        Returns:
            The load errors (origin → message); empty if everything loaded.
        """
        self._load_builtins()
        for ep in entry_points(ENTRY_POINT_GROUP):  # the process's shared scan (2 s)
            origin = f"{ep.name} = {ep.value}"
            try:
                obj = ep.load()
                classes = skills_of(obj) if isinstance(obj, ModuleType) else [obj]
                for c in classes:
                    self.add(c, SkillSource("entry_point", origin))
            except Exception as e:  # noqa: BLE001 - a skill module's import (user code): kept in errors
                self.errors[origin] = f"{type(e).__name__}: {e}"
        self._paths = [Path(p).expanduser() for p in paths]
        for d in self._paths:
            if not d.is_dir():
                self.errors[str(d)] = "not a directory"
                continue
            for f in sorted(d.glob("*.py")):
                if not f.name.startswith("_"):
                    self._load_file(f)
        return dict(self.errors)

    def _load_builtins(self) -> None:
        for mod_name in BUILTIN_MODULES:
            mod = importlib.import_module(mod_name)
            for c in skills_of(mod):
                self.add(c, SkillSource("builtin", mod_name))

    @staticmethod
    def _module_name(path: Path) -> str:
        digest = hashlib.sha1(str(path.resolve()).encode()).hexdigest()[:10]
        return f"fawkes_skills_{digest}_{path.stem}"

    def _load_file(self, path: Path) -> list[str]:
        try:
            st = path.stat()
        except OSError as e:
            self.errors[str(path)] = str(e)
            return []
        old = self._files.get(path, (0, 0, []))[2]
        self._files[path] = (st.st_mtime_ns, st.st_size, old)
        name = self._module_name(path)
        try:
            spec = importlib.util.spec_from_file_location(name, path)
            if spec is None or spec.loader is None:
                raise ImportError(f"cannot load {path}")
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            try:
                spec.loader.exec_module(module)
            finally:
                sys.modules.pop(name, None)
            classes = skills_of(module)
        except Exception as e:  # noqa: BLE001 - a skill module's import (user code): kept in errors
            self.errors[str(path)] = f"{type(e).__name__}: {e}"
            return []
        self.errors.pop(str(path), None)
        for n in old:
            self.remove(n)
        names = []
        for c in classes:
            self.add(c, SkillSource("path", str(path)))
            names.append(c.name)
        self._files[path] = (st.st_mtime_ns, st.st_size, names)
        return names

    def check_reload(self) -> list[str]:
        """Re-import changed files of the skill paths, load new ones, drop deleted ones.

        Returns:
            The files reloaded, added or dropped (paths as text).
        """
        changed: list[str] = []
        present: set[Path] = set()
        for d in self._paths:
            if d.is_dir():
                present.update(f for f in d.glob("*.py") if not f.name.startswith("_"))
        for path in list(self._files):
            if path not in present:
                for n in self._files.pop(path)[2]:
                    if self.sources.get(n, SkillSource("", "")).origin == str(path):
                        self.remove(n)
                self.errors.pop(str(path), None)
                changed.append(str(path))
        for path in sorted(present):
            try:
                st = path.stat()
            except OSError:
                continue
            known = self._files.get(path)
            if known is None or (known[0], known[1]) != (st.st_mtime_ns, st.st_size):
                self._load_file(path)
                changed.append(str(path))
        return changed
