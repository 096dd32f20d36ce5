"""The shipped Foxglove layout names topics the foxglove plugin really serves for the demo."""

from __future__ import annotations

import json
from pathlib import Path

from fawkes.plugins.foxglove.convert import CONVERTERS

LAYOUT = Path(__file__).resolve().parents[2] / "docs" / "foxglove" / "fawkes-demo-layout.json"


def test_layout_is_valid_and_names_served_topics() -> None:
    doc = json.loads(LAYOUT.read_text())
    panels = doc["configById"]
    three_d = panels["3D!fawkesdemo"]
    assert three_d["publish"]["poseTopic"] == "/goal_pose"  # the plugin's default goal topic
    for topic in three_d["topics"]:
        if topic.startswith("/"):
            assert topic in ("/map", "/tf")
        else:
            type_name, _, _ident = topic.partition("::")
            assert type_name in CONVERTERS, f"{topic}: no typed Foxglove channel"

    def leaves(node: object) -> list[str]:
        if isinstance(node, str):
            return [node]
        assert isinstance(node, dict)
        return leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(doc["layout"])) == sorted(panels)
