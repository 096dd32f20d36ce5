"""docs/architecture.md draws the floors that pyproject.toml's import-linter contract enforces."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _contract_floors() -> list[str]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (layers,) = [c for c in config["contracts"] if c["type"] == "layers"]
    assert layers["containers"] == ["fawkes"] and layers["exhaustive"] is True
    return [" | ".join(part.strip() for part in floor.split("|")) for floor in layers["layers"]]


def _drawn_floors() -> list[str]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = text.split("## Floors (enforced)", 1)[1].split("```", 2)[1]
    floors = []
    for line in block.strip("\n").splitlines():
        m = re.match(r"^\s*(?:top\s|bottom\s)?\s*(\S.*?)\s{3,}\S", line)
        assert m, f"unreadable floor line in docs/architecture.md: {line!r}"
        floors.append(m.group(1))
    return floors


def test_the_documented_floors_are_the_enforced_ones() -> None:
    assert _drawn_floors() == _contract_floors()


def test_every_room_has_a_floor() -> None:
    floors = {name.strip("()") for f in _contract_floors() for name in f.split(" | ")}
    src = ROOT / "src" / "fawkes"
    rooms = {p.name for p in src.iterdir() if (p / "__init__.py").is_file()}
    rooms |= {p.stem for p in src.glob("*.py") if p.name != "__init__.py"}
    assert rooms <= floors, f"rooms without a floor: {sorted(rooms - floors)}"
