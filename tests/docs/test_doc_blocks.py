"""Every Python block of the README and of ``docs/`` runs as shown (issue 17 item 14).

A small markdown collector: each ```` ```python ```` block is one test, run in a fresh
namespace in a temporary working directory. Conventions the docs follow:

- A block whose first line is a comment naming a file (``# my_robot/controller.py``) is also
  written to that path, so a later block of the same document can import it (the temporary
  directory is on ``sys.path``); each test first writes the file blocks before it.
- After a block ran, every ``test_*`` function it defined is called (the docs' test
  examples really pass).
- ``<!-- docs: continues -->`` on the line before a block: it runs after the block before it,
  in the same namespace (one example told in two steps).
- ``<!-- docs: fragment: WHY -->`` on the line before a block: a part of something bigger
  (an excerpt) or code that needs what a test cannot have (a C++ Fawkes robot, a running
  instance); it is not run, and the test of the markers checks that each one gives a reason
  and marks a Python block.
"""

from __future__ import annotations

import linecache
import re
import sys
import types
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
FRAGMENT = re.compile(r"<!-- docs: fragment: \S.* -->")
CONTINUES = "<!-- docs: continues -->"
_FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)
_FILE_HEADER = re.compile(r"#\s*([\w./-]+\.py)\s*$")


@dataclass
class Block:
    doc: Path
    line: int
    code: str
    marker: str  # "", "fragment" or "continues"

    @property
    def file(self) -> str | None:
        first = self.code.splitlines()[0] if self.code.strip() else ""
        m = _FILE_HEADER.fullmatch(first.strip())
        return m.group(1) if m else None


@dataclass
class Chain:
    """A block and the blocks that continue it."""

    blocks: list[Block] = field(default_factory=list)

    @property
    def id(self) -> str:
        first = self.blocks[0]
        return f"{first.doc.relative_to(REPO)}:{first.line}"


def blocks_of(doc: Path) -> list[Block]:
    text = doc.read_text(encoding="utf-8")
    out = []
    for m in _FENCE.finditer(text):
        before = text[: m.start()].rstrip("\n").splitlines()
        previous = before[-1].strip() if before else ""
        marker = "continues" if previous == CONTINUES else ""
        if previous.startswith("<!-- docs: fragment"):
            assert FRAGMENT.fullmatch(previous), f"{doc.name}: a fragment marker needs a reason"
            marker = "fragment"
        out.append(Block(doc, text.count("\n", 0, m.start()) + 1, m.group(1), marker))
    return out


def chains() -> list[Chain]:
    result: list[Chain] = []
    for doc in DOCS:
        for block in blocks_of(doc):
            if block.marker == "fragment":
                continue
            if block.marker == "continues" and result and result[-1].blocks[0].doc == doc:
                result[-1].blocks.append(block)
            else:
                result.append(Chain([block]))
    return result


CHAINS = chains()


def _write_file_blocks(doc: Path, until_line: int, root: Path) -> None:
    for block in blocks_of(doc):
        if block.line > until_line:
            break
        if block.file is not None and block.marker != "fragment":
            target = root / block.file
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(block.code, encoding="utf-8")


@pytest.mark.parametrize("chain", CHAINS, ids=[c.id for c in CHAINS])
def test_block_runs(chain: Chain, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    first = chain.blocks[0]
    _write_file_blocks(first.doc, chain.blocks[-1].line, tmp_path)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    before = set(sys.modules)
    namespace: dict[str, object] = {"__name__": "__docs__"}
    try:
        for block in chain.blocks:
            filename = f"{block.doc.relative_to(REPO)}:{block.line}"
            # Tracebacks show the block's lines.
            linecache.cache[filename] = (
                len(block.code),
                None,
                block.code.splitlines(True),
                filename,
            )
            exec(compile(block.code, filename, "exec"), namespace)
            for name, obj in list(namespace.items()):
                if (
                    name.startswith("test_")
                    and isinstance(obj, types.FunctionType)
                    and obj.__code__.co_filename == filename
                ):
                    obj()
    finally:
        for name in set(sys.modules) - before:
            module_file = getattr(sys.modules[name], "__file__", None) or ""
            if module_file.startswith(str(tmp_path)):
                del sys.modules[name]


def test_markers_mark_python_blocks() -> None:
    for doc in DOCS:
        lines = doc.read_text(encoding="utf-8").splitlines()
        for i, line in enumerate(lines):
            if line.strip() == CONTINUES or FRAGMENT.fullmatch(line.strip()):
                nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
                assert nxt.startswith("```python"), f"{doc.name}:{i + 1}: marker before {nxt!r}"


def test_the_collector_finds_the_blocks() -> None:
    assert len(CHAINS) >= 20
    assert any(c.id.startswith("docs/tutorial.md") for c in CHAINS)
