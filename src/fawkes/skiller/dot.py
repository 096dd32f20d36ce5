"""A skill's state machine in the dot language (``SkillerDebugInterface::graph``, C++ skillgui)."""

from __future__ import annotations

from typing import Any

__all__ = ["graph_dot"]

_DIRS = {0: "TB", 1: "BT", 2: "LR", 3: "RL"}


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def graph_dot(
    name: str, graph: dict[str, Any], active: str = "", direction: int = 0, colored: bool = True
) -> str:
    """The graph of :meth:`Skill.graph` as dot source, ``active`` highlighted.

    Args:
        name: The graph's name (the skill's).
        graph: ``{"start", "states", "transitions"}`` as :meth:`Skill.graph` returns it.
        active: The active state (filled), or ``""``.
        direction: ``GraphDirectionEnum`` value (TB, BT, LR, RL).
        colored: Colour FINAL green, FAILED red and the active state yellow.
    """
    lines = [
        f"digraph {_q(name)} {{",
        f"  rankdir={_DIRS.get(int(direction), 'TB')};",
        '  node [shape=box, style="rounded"];',
    ]
    for s in graph["states"]:
        attrs = []
        if s["kind"] == "final":
            attrs.append("shape=doublecircle" + (", color=darkgreen" if colored else ""))
        elif s["kind"] == "failed":
            attrs.append("shape=doublecircle" + (", color=red" if colored else ""))
        if s["name"] == active:
            attrs.append('style="rounded,filled,bold"' + (", fillcolor=gold" if colored else ""))
        label = f"{s['name']}\\n({s['skill']})" if s.get("skill") else s["name"]
        attrs.append(f"label={_q(label)}")
        lines.append(f"  {_q(s['name'])} [{', '.join(attrs)}];")
    for t in graph["transitions"]:
        style = ", style=dashed" if t["kind"] == "precond" else ""
        lines.append(f"  {_q(t['src'])} -> {_q(t['dst'])} [label={_q(t['label'])}{style}];")
    lines.append("}")
    return "\n".join(lines)
