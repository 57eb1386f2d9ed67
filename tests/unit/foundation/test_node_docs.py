"""docs/nodes.md's parameter tables are the nodes' own (tools/node_docs.py generates them)."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tools"))

import node_docs  # noqa: E402


def test_generated_tables_match_the_code():
    doc = node_docs.DOC.read_text()
    a, b = doc.index(node_docs.BEGIN), doc.index(node_docs.END) + len(node_docs.END)
    assert doc[a:b] == node_docs.markdown(), "run: python tools/node_docs.py --write"


def test_every_node_module_has_a_table():
    documented = {exe.split()[-1] for exe, _ in node_docs.tables()}
    pkgs = [ROOT / p / p for p in ("leaf_sim", "leaf_tracking", "leaf_electrometer")] + [
        ROOT / "ros_ws" / "src" / p / p for p in ("leaf_lab", "leaf_bag", "leaf_common")
    ]
    modules = {f.stem for d in pkgs for f in d.rglob("*_node.py")}
    # module -> executable where they differ; recorder/player take the ros2 bag flags
    exe = {
        "virtual_electrometer_node": "virtual_electrometer",
        "virtual_camera_node": "virtual_camera",
    }
    missing = {m for m in modules if exe.get(m, m) not in documented} - {
        "recorder_node",
        "player_node",
    }
    assert not missing, missing
