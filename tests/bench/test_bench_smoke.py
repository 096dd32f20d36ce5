"""Smoke test of the benchmark harness (``bench/run.py``, SPEC §23).

Runs the runner in quick mode in a subprocess, writing to a temporary results file, and
checks the JSON rows it writes and the merge semantics of ``--only``. Figures are never
compared with targets here: benchmarks measure speed, tests do not.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.bench

REPO = Path(__file__).resolve().parents[2]
RUNNER = REPO / "bench" / "run.py"
LOCAL_IDS = ("P1", "P2", "P3", "P10", "P10open")
KEYS = ("id", "value", "unit", "baseline", "ratio")


def _run(*args: str, timeout: float = 50) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(RUNNER), *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def _rows(path: Path) -> dict[str, dict[str, Any]]:
    data = json.loads(path.read_text(encoding="utf-8"))
    assert isinstance(data, list)
    return {row["id"]: row for row in data}


@pytest.mark.slow
@pytest.mark.timeout(200)
def test_quick_run_writes_every_local_figure(tmp_path: Path) -> None:
    # Every registered module in quick mode (the network, demo and ROS 2 ones spawn processes).
    out = tmp_path / "results.json"
    proc = _run("--quick", "--out", str(out), timeout=190)
    assert proc.returncode == 0, proc.stderr
    rows = _rows(out)
    assert set(LOCAL_IDS) <= set(rows)
    for ident in LOCAL_IDS:
        row = rows[ident]
        for key in KEYS:
            assert key in row, f"{ident} lacks {key}"
        assert row["unit"] == "us"
        assert isinstance(row["value"], float) and math.isfinite(row["value"])
        assert row["value"] > 0
        assert row["baseline"] is not None and row["baseline"] > 0
        assert row["ratio"] == row["value"] / row["baseline"]
        assert row["verdict"] in ("meets", "misses")
        assert row["quick"] is True
        # The one-line report and the table both name the figure.
        assert proc.stdout.count(ident) >= 2


def test_only_replaces_its_rows_and_keeps_the_others(tmp_path: Path) -> None:
    out = tmp_path / "results.json"
    old = [
        {"id": "P1", "value": -1.0, "unit": "us", "baseline": None, "ratio": None},
        {"id": "P99", "value": 42.0, "unit": "us", "baseline": None, "ratio": None},
    ]
    out.write_text(json.dumps(old), encoding="utf-8")
    proc = _run("--quick", "--only", "P1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    rows = _rows(out)
    assert set(rows) == {"P1", "P99"}
    assert rows["P1"]["value"] > 0
    assert rows["P1"]["baseline"] is not None
    assert rows["P99"] == old[1]
    assert "P2 " not in proc.stdout


def test_unknown_id_is_refused_without_writing(tmp_path: Path) -> None:
    out = tmp_path / "results.json"
    proc = _run("--quick", "--only", "P1,Pnope", "--out", str(out))
    assert proc.returncode == 2
    assert "Pnope" in proc.stderr
    assert not out.exists()


def test_list_names_the_registered_figures() -> None:
    proc = _run("--list")
    assert proc.returncode == 0, proc.stderr
    listed = [line.split()[0] for line in proc.stdout.splitlines() if line.strip()]
    assert set(LOCAL_IDS) <= set(listed)


def test_previous_figures_are_printed_and_a_worse_ratio_is_flagged(tmp_path: Path) -> None:
    # The previous run claims P1 had ratio 1e-6 (impossibly good): the new ratio must be
    # flagged as more than 10 % worse; P2's previous ratio 1e6 (impossibly bad) must not be.
    previous = tmp_path / "previous.json"
    old = [
        {"id": "P1", "value": 123.0, "unit": "us", "baseline": 1.0, "ratio": 1e-6},
        {"id": "P2", "value": 456.0, "unit": "us", "baseline": 1.0, "ratio": 1e6},
    ]
    previous.write_text(json.dumps(old), encoding="utf-8")
    out = tmp_path / "results.json"
    proc = _run("--quick", "--only", "P1,P2", "--out", str(out), "--compare", str(previous))
    assert proc.returncode == 0, proc.stderr
    p1 = next(ln for ln in proc.stdout.splitlines() if ln.startswith("P1 "))
    p2 = next(ln for ln in proc.stdout.splitlines() if ln.startswith("P2 "))
    assert "was 123.0" in p1 and "WORSE" in p1
    assert "was 456.0" in p2 and "better" in p2 and "WORSE" not in p2
    assert "more than 10% worse" in proc.stdout and ": P1" in proc.stdout
    # The compare file is only read.
    assert json.loads(previous.read_text(encoding="utf-8")) == old


def test_the_results_file_is_the_default_comparison(tmp_path: Path) -> None:
    out = tmp_path / "results.json"
    first = _run("--quick", "--only", "P1", "--out", str(out))
    assert first.returncode == 0, first.stderr
    assert "was " not in first.stdout
    value = _rows(out)["P1"]["value"]
    second = _run("--quick", "--only", "P1", "--out", str(out))
    assert second.returncode == 0, second.stderr
    p1 = next(ln for ln in second.stdout.splitlines() if ln.startswith("P1 "))
    assert f"comparing with {out}" in second.stdout
    assert "was " in p1
    # The file now holds the second run's figure, not the first's.
    assert _rows(out)["P1"]["value"] != value


def test_a_missing_compare_file_is_refused(tmp_path: Path) -> None:
    proc = _run(
        "--quick",
        "--only",
        "P1",
        "--out",
        str(tmp_path / "r.json"),
        "--compare",
        str(tmp_path / "nope.json"),
    )
    assert proc.returncode == 2
    assert "nope.json" in proc.stderr


@pytest.mark.slow
@pytest.mark.timeout(170)
def test_scaling_prints_every_series_with_a_fit(tmp_path: Path) -> None:
    md = tmp_path / "scaling.md"
    plots = tmp_path / "images"
    args = ("--scaling", "--quick", "--scaling-md", str(md), "--scaling-plots", str(plots))
    proc = _run(*args, timeout=160)
    assert proc.returncode == 0, proc.stderr
    text = md.read_text(encoding="utf-8")
    for name in ("data listeners", "readers", "vs data size", "list_all()", "open_for_reading"):
        assert name in text
    assert "main loop iteration (threaded)" in text and "main loop iteration (inline)" in text
    assert text.count("— seen: ") == 15
    assert "remote readers" in text and "interfaces written at 100 Hz" in text
    # Each series has its points: 4 counts, 4 sizes, 3 interface counts in quick mode, and
    # 10 .. 200 main-loop threads.
    assert "| 65,536 |" in text and "| 10,000 |" in text and "| 100 |" in text
    assert "| 200 |" in text
    pngs = sorted(plots.glob("scaling-*.png"))
    assert len(pngs) == 15
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_a_value_bound_may_be_met_by_the_alternative_ratio() -> None:
    sys.path.insert(0, str(REPO))
    from bench.harness import Target

    t = Target(max_value=1000.0, or_max_ratio=0.5)
    assert t.met_by(900.0, 2.0, None)  # the value bound holds
    assert t.met_by(3000.0, 0.4, None)  # above it, but at most half the baseline
    assert not t.met_by(3000.0, 0.6, None)
    assert not t.met_by(3000.0, None, None)
    assert t.describe("us") == "<= 1000 us or ratio <= 0.5"
    assert not Target(max_value=1000.0).met_by(3000.0, 0.1, None)


def test_a_throughput_may_need_a_minimum_ratio() -> None:
    sys.path.insert(0, str(REPO))
    from bench.harness import Target

    t = Target(min_value=20_000, min_ratio=0.3)
    assert t.met_by(50_000, 0.31, None)
    assert not t.met_by(50_000, 0.24, None)  # fast enough, but too far below raw Zenoh
    assert "ratio >= 0.3" in t.describe("updates/s")
