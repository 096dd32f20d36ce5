"""One scan of the installed entry points serves every group (the plugin loader's and the
skiller's) for :data:`fawkes._entry_points.CACHE_S` seconds of the same ``sys.path``."""

from __future__ import annotations

import sys
from importlib import metadata
from pathlib import Path
from typing import Any

import pytest

from fawkes import _entry_points
from fawkes.plugin.loader import ENTRY_POINT_GROUP
from fawkes.skiller.registry import ENTRY_POINT_GROUP as SKILLS_GROUP


@pytest.fixture
def scans(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts the scans; the cache starts empty."""
    monkeypatch.setattr(_entry_points, "_cache", None)
    count: list[int] = []
    real = metadata.entry_points

    def counting() -> Any:
        count.append(1)
        return real()

    monkeypatch.setattr(_entry_points.metadata, "entry_points", counting)
    return count


def _dist(root: Path) -> None:
    dist = root / "scan_probe-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: scan-probe\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\nprobe_plugin = m:P\n[{SKILLS_GROUP}]\nprobe_skill = m:S\n"
    )


def test_one_scan_answers_both_groups_and_a_new_path_scans_again(
    scans: list[int], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _dist(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    plugins = _entry_points.entry_points(ENTRY_POINT_GROUP)
    skills = _entry_points.entry_points(SKILLS_GROUP)
    assert "probe_plugin" in {e.name for e in plugins}
    assert {e.name for e in skills} >= {"probe_skill"}
    assert "probe_plugin" not in {e.name for e in skills}
    assert len(scans) == 1
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p != str(tmp_path)])
    assert "probe_plugin" not in {e.name for e in _entry_points.entry_points(ENTRY_POINT_GROUP)}
    assert len(scans) == 2


def test_a_scan_older_than_the_cache_time_is_made_again(scans: list[int]) -> None:
    _entry_points.entry_points(ENTRY_POINT_GROUP)
    _entry_points.entry_points(SKILLS_GROUP)
    assert len(scans) == 1
    cached = _entry_points._cache
    assert cached is not None
    _entry_points._cache = (cached[0] - _entry_points.CACHE_S, *cached[1:])  # made 2 s ago
    _entry_points.entry_points(SKILLS_GROUP)
    assert len(scans) == 2
