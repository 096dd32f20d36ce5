"""The README's code blocks run as shown."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    text = README.read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_first_screen_has_the_two_setup_commands() -> None:
    first = "\n".join(README.read_text(encoding="utf-8").splitlines()[:20])
    assert "make run" in first and "make test" in first


def test_readme_first_look_runs() -> None:
    block = next(b for b in _python_blocks() if "LocalBlackBoard()" in b)
    exec(compile(block, "README.md", "exec"), {})
