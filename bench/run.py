"""Run the fawkes-py benchmarks (``make bench``) and write ``.bench/results.json``.

Usage::

    python bench/run.py [--only P1,P2] [--quick] [--out PATH] [--compare FILE] [--list]

Every module ``bench/<name>.py`` (not ``run.py``, not starting with ``_``) that assigns a
top-level ``BENCHMARKS`` list is a benchmark module (see :mod:`bench.harness`); modules without
one (helpers) are not imported. Results are merged into the JSON file: rows of the ids measured
in this run replace the old ones, rows of other ids are kept.

Before writing, each new figure is printed beside the previous one of the same id from
``--compare FILE`` (default: the results file about to be overwritten, if it exists), and a
figure whose ratio (or value, if either run has no ratio) got more than
:data:`REGRESSION_LIMIT` worse is flagged ``WORSE``.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import json
import platform
import re
import sys
import time
import traceback
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parent
REPO = BENCH_DIR.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from bench.harness import Benchmark, Context, Result  # noqa: E402

DEFAULT_OUT = REPO / ".bench" / "results.json"

#: A figure whose ratio got worse by more than this fraction of the previous one is flagged.
REGRESSION_LIMIT = 0.10


# ====================================================================== discovery


def _registers(path: Path) -> bool:
    """True if the module at ``path`` assigns ``BENCHMARKS`` at top level."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in tree.body:
        targets: list[ast.expr] = []
        if isinstance(node, ast.Assign):
            targets = list(node.targets)
        elif isinstance(node, ast.AnnAssign):
            targets = [node.target]
        if any(isinstance(t, ast.Name) and t.id == "BENCHMARKS" for t in targets):
            return True
    return False


def discover(bench_dir: Path = BENCH_DIR) -> list[Benchmark]:
    """Every registered benchmark, module by module (sorted by file name).

    Raises:
        ValueError: If two benchmarks share an id, or ``BENCHMARKS`` holds something else.
    """
    found: list[Benchmark] = []
    seen: dict[str, str] = {}
    for path in sorted(bench_dir.glob("*.py")):
        if path.name in ("run.py", "harness.py", "__init__.py") or path.name.startswith("_"):
            continue
        if not _registers(path):
            continue
        module = importlib.import_module(f"bench.{path.stem}")
        for b in module.BENCHMARKS:
            if not isinstance(b, Benchmark):
                raise ValueError(f"{path.name}: BENCHMARKS holds {b!r}, not a Benchmark")
            if b.id in seen:
                raise ValueError(f"benchmark id {b.id} in {path.name} and in {seen[b.id]}")
            seen[b.id] = path.name
            found.append(b)
    return found


def _id_key(ident: str) -> tuple[int, str]:
    m = re.match(r"P(\d+)(.*)", ident)
    return (int(m.group(1)), m.group(2)) if m else (10**6, ident)


# ====================================================================== output


def fmt(v: float | None) -> str:
    """A number with a sensible count of digits (``-`` for None)."""
    if v is None:
        return "-"
    a = abs(v)
    if a >= 1000:
        return f"{v:,.0f}"
    if a >= 100:
        return f"{v:.1f}"
    if a >= 10:
        return f"{v:.2f}"
    return f"{v:.3f}"


def load_previous(path: Path) -> dict[str, dict[str, Any]]:
    """The rows of an earlier results file by id (empty if absent or unreadable)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, list):
        return {}
    return {
        row["id"]: row for row in data if isinstance(row, dict) and isinstance(row.get("id"), str)
    }


def _number(v: object) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def worsening(r: Result, prev: dict[str, Any] | None) -> float | None:
    """How much worse ``r`` is than the previous row, as a fraction (0.15 = 15 % worse).

    The ratio (value / in-run baseline) is compared when both runs have one, because it
    cancels most of the machine's load; otherwise the value. Negative means better; None
    means there is nothing comparable (no previous row, or zero/missing numbers).
    """
    if prev is None:
        return None
    old_ratio = _number(prev.get("ratio"))
    if r.ratio is not None and old_ratio is not None:
        new, old = r.ratio, old_ratio
    else:
        old_value = _number(prev.get("value"))
        if old_value is None:
            return None
        new, old = r.value, old_value
    if new <= 0 or old <= 0:
        return None
    return old / new - 1.0 if r.higher_is_better else new / old - 1.0


def change(r: Result, prev: dict[str, Any] | None) -> str:
    """The comparison column: previous value (ratio), the change and a WORSE flag."""
    if prev is None:
        return "-"
    old_value = _number(prev.get("value"))
    old_ratio = _number(prev.get("ratio"))
    text = f"was {fmt(old_value)}" + (f" ({fmt(old_ratio)}x)" if old_ratio is not None else "")
    w = worsening(r, prev)
    if w is not None:
        text += f" {'worse' if w > 0 else 'better'} {abs(w) * 100:.0f}%"
        if w > REGRESSION_LIMIT:
            text += " WORSE"
    return text


def line(r: Result, prev: dict[str, Any] | None = None) -> str:
    """The one-line report of a result (with the previous figure when there is one)."""
    extras = ", ".join(f"{k}={fmt(v) if isinstance(v, float) else v}" for k, v in r.extra.items())
    base = f"{fmt(r.baseline)} {r.unit}" if r.baseline is not None else "none"
    if r.baseline_name:
        base += f" ({r.baseline_name})"
    p99 = f"  p99 {fmt(r.p99)} {r.unit}" if r.p99 is not None else ""
    ratio = f"{fmt(r.ratio)}x" if r.ratio is not None else "-"
    return (
        f"{r.id:<8} {fmt(r.value)} {r.unit}{p99}  baseline {base}  ratio {ratio}  "
        f"target {r.target}  -> {r.verdict}"
        + (f"  {change(r, prev)}" if prev is not None else "")
        + (f"  [{extras}]" if extras else "")
    )


def table(
    results: list[Result], quick: bool, previous: dict[str, dict[str, Any]] | None = None
) -> None:
    """Print the results table (rich), with the previous figures if ``previous`` is given."""
    from rich.console import Console
    from rich.table import Table

    title = "fawkes-py benchmarks" + (" (--quick: not meaningful figures)" if quick else "")
    t = Table(title=title)
    for col, just in (
        ("id", "left"),
        ("figure", "left"),
        ("value", "right"),
        ("unit", "left"),
        ("baseline", "right"),
        ("ratio", "right"),
        ("target", "left"),
        ("verdict", "left"),
        *((("previous", "left"),) if previous is not None else ()),
    ):
        t.add_column(col, justify=just)  # type: ignore[arg-type]
    for r in results:
        style = "green" if r.verdict == "meets" else "red"
        cells: list[str] = []
        if previous is not None:
            prev = previous.get(r.id)
            text = change(r, prev)
            w = worsening(r, prev)
            cells.append(f"[red]{text}[/red]" if w is not None and w > REGRESSION_LIMIT else text)
        t.add_row(
            r.id,
            r.figure,
            fmt(r.value) + (f" (p99 {fmt(r.p99)})" if r.p99 is not None else ""),
            r.unit,
            fmt(r.baseline),
            fmt(r.ratio),
            r.target,
            f"[{style}]{r.verdict}[/{style}]",
            *cells,
        )
    Console(width=max(160, Console().width)).print(t)


def merge(out: Path, results: list[Result]) -> list[dict[str, Any]]:
    """Write ``results`` into ``out``, keeping the rows of ids not measured now."""
    rows: dict[str, dict[str, Any]] = {}
    if out.exists():
        try:
            old = json.loads(out.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            old = []
        if isinstance(old, list):
            for row in old:
                if isinstance(row, dict) and isinstance(row.get("id"), str):
                    rows[row["id"]] = row
    for r in results:
        rows[r.id] = r.to_json()
    merged = [rows[k] for k in sorted(rows, key=_id_key)]
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(merged, indent=2) + "\n", encoding="utf-8")
    tmp.replace(out)
    return merged


# ====================================================================== main


def _scaling(quick: bool, md: Path | None, plots: Path | None = None) -> int:
    """``--scaling``: every series of :mod:`bench.scaling`, as Markdown (and PNG plots)."""
    from bench.scaling import markdown, plot, run_scaling

    ctx = Context(quick=quick)
    try:
        series = run_scaling(ctx, progress=lambda s: print(s, flush=True))
    finally:
        ctx.close()
    text = markdown(series)
    print(text)
    if md is not None:
        md.parent.mkdir(parents=True, exist_ok=True)
        md.write_text(text, encoding="utf-8")
        print(f"tables written to {md}")
    if plots is not None:
        for f in plot(series, plots):
            print(f"plot written to {f}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the selected benchmarks; 0 if all ran (whatever their verdicts), else 1 or 2."""
    ap = argparse.ArgumentParser(prog="bench/run.py", description=__doc__.split("\n")[0])
    ap.add_argument("--only", help="comma-separated ids to run, e.g. P1,P2")
    ap.add_argument("--quick", action="store_true", help="few short rounds (smoke test)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="results JSON path")
    ap.add_argument(
        "--compare",
        type=Path,
        default=None,
        metavar="FILE",
        help="earlier results to print beside the new ones (default: the --out file)",
    )
    ap.add_argument("--list", action="store_true", help="list the registered ids and exit")
    ap.add_argument(
        "--scaling",
        action="store_true",
        help="measure how cost grows (bench/scaling.py) and print Markdown tables instead",
    )
    ap.add_argument(
        "--scaling-md", type=Path, default=None, metavar="FILE", help="also write them to FILE"
    )
    ap.add_argument(
        "--scaling-plots",
        type=Path,
        default=None,
        metavar="DIR",
        help="also draw each series as a PNG into DIR (needs matplotlib)",
    )
    args = ap.parse_args(argv)

    if args.scaling:
        return _scaling(args.quick, args.scaling_md, args.scaling_plots)
    benches = sorted(discover(), key=lambda b: _id_key(b.id))
    if args.list:
        for b in benches:
            print(f"{b.id:<8} {b.figure}  [{b.target.describe(b.unit)}]")
        return 0
    if args.only:
        wanted = [s.strip() for s in args.only.split(",") if s.strip()]
        known = {b.id for b in benches}
        unknown = [w for w in wanted if w not in known]
        if unknown:
            print(
                f"unknown benchmark id(s): {', '.join(unknown)} "
                f"(known: {', '.join(sorted(known, key=_id_key))})",
                file=sys.stderr,
            )
            return 2
        benches = [b for b in benches if b.id in wanted]

    print(
        f"fawkes-py benchmarks: {len(benches)} figure(s), "
        f"{'quick' if args.quick else 'full'} mode, Python {platform.python_version()} "
        f"({platform.python_implementation()}), {platform.machine()}",
        flush=True,
    )
    compare_path: Path = args.compare if args.compare is not None else args.out
    if args.compare is not None and not compare_path.exists():
        print(f"--compare: no such file: {compare_path}", file=sys.stderr)
        return 2
    previous = load_previous(compare_path) if compare_path.exists() else None
    if previous is not None:
        print(f"comparing with {compare_path}", flush=True)
    ctx = Context(quick=args.quick)
    results: list[Result] = []
    failed: list[str] = []
    t_start = time.monotonic()
    try:
        for b in benches:
            try:
                m = b.run(ctx)
            except Exception:  # noqa: BLE001 - one failing benchmark is reported, the others still run
                failed.append(b.id)
                print(f"{b.id:<8} FAILED", file=sys.stderr)
                traceback.print_exc()
                continue
            r = Result.of(b, m, args.quick)
            results.append(r)
            print(line(r, previous.get(r.id) if previous is not None else None), flush=True)
    finally:
        ctx.close()
    print(f"({time.monotonic() - t_start:.1f} s)")
    if results:
        table(results, args.quick, previous)
        merge(args.out, results)
        print(f"results written to {args.out}")
        worse = [
            r.id
            for r in results
            if previous is not None
            and (w := worsening(r, previous.get(r.id))) is not None
            and w > REGRESSION_LIMIT
        ]
        if worse:
            print(
                f"got more than {REGRESSION_LIMIT:.0%} worse than {compare_path}: "
                + ", ".join(worse)
            )
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
