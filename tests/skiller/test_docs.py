"""The python blocks of docs/skiller.md run as written (in order, one namespace), and the
tests they define pass."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "skiller.md"


def test_the_documented_skills_and_tests_work() -> None:
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 3
    namespace: dict[str, object] = {"__name__": "skiller_doc_example"}
    for i, block in enumerate(blocks):
        exec(compile(block, f"{DOC}:block{i + 1}", "exec"), namespace)
    tests = [f for name, f in namespace.items() if name.startswith("test_") and callable(f)]
    assert len(tests) == 3
    for test in tests:
        test()
    goto = namespace["Goto"]
    lines = [ln for ln in blocks[0].splitlines() if ln.strip()]
    assert len(lines) <= 40, "the documented goto should stay short"
    assert goto.describe()["parameters"][0]["name"] == "x"  # type: ignore[attr-defined]
