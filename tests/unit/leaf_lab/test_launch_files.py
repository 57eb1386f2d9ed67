"""The shipped launch files, read as the real `ros2 launch` reads them: every rig node whose
death makes the run useless ends the launch (`on_exit: shutdown`), every node prints to the
screen (the real launch's default `output: log` hides a node's stdout, e.g. compare_node's
summary line), and the stop window (launch's `sigterm_timeout` / `sigkill_timeout` launch
configurations, 5 s + 5 s by default) leaves compare_node time to write its summary."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

LAUNCH = Path(__file__).resolve().parents[3] / "ros_ws" / "src" / "leaf_lab" / "launch"
FILES = sorted(LAUNCH.glob("*.launch.yaml"))
OPTIONAL = {"live_view"}  # a viewer going away must not end a wind test


def _nodes(entities):
    for ent in entities:
        ((tag, body),) = ent.items()
        if tag == "node":
            yield body
        elif tag == "group":
            yield from _nodes(body if isinstance(body, list) else body["children"])


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_shipped_launch_file_settings(path):
    entities = yaml.safe_load(path.read_text())["launch"]
    for node in _nodes(entities):
        where = f"{path.name}: node {node.get('name', node['exec'])}"
        assert node.get("output") == "screen", where
        if node["exec"] in OPTIONAL:
            assert "on_exit" not in node, where
        else:
            assert node.get("on_exit") == "shutdown", where
    # top-level launch configurations, as ExecuteLocal evaluates them when stopping
    args = {e["arg"]["name"]: e["arg"].get("default") for e in entities if "arg" in e}
    assert float(args["sigterm_timeout"]) >= 20 and float(args["sigkill_timeout"]) >= 5, path.name


def test_all_three_are_checked():
    assert [p.name for p in FILES] == [
        "lab_wind_test.launch.yaml",
        "replay.launch.yaml",
        "virtual_wind_test.launch.yaml",
    ]


def test_the_world_publishes_nothing_on_the_models_topics():
    """The world sim of the virtual rig is a second sim_node: each of its /model/* outputs is
    remapped, so /model/electrical carries the model's prediction only (before, the world's
    TENG blocks interleaved with the model's on it: 1590 of 4224 blocks in a rig run)."""
    path = LAUNCH / "virtual_wind_test.launch.yaml"
    model_topics = ("/model/state", "/model/joint_states", "/model/contacts", "/model/electrical")
    worlds = [
        n for n in _nodes(yaml.safe_load(path.read_text())["launch"]) if n["name"] == "world"
    ]
    assert len(worlds) == 2
    for node in worlds:
        remapped = {r["from"]: r["to"] for r in node["remap"]}
        for topic in model_topics:
            assert remapped.get(topic, topic).startswith("/rig/world/"), (topic, remapped)


def _sim_node_params(path, cli):
    """{node name: parameters} of the sim_node processes the project's launcher
    (tools/leafwind_ros2) makes of the file with these arguments."""
    from leafwind_ros2 import launch_file

    desc = launch_file.load(path, cli)
    try:
        out = {}
        for proc in desc.processes:
            if not proc.cmd[0].endswith("sim_node"):
                continue
            name = next(a.split(":=", 1)[1] for a in proc.cmd if a.startswith("__node:="))
            params = {}
            for i, a in enumerate(proc.cmd):
                if a == "--params-file":
                    for v in yaml.safe_load(Path(proc.cmd[i + 1]).read_text()).values():
                        params.update(v["ros__parameters"])
            out[name] = params
        return out
    finally:
        desc.remove_temp_files()


def test_lamina_arguments_reach_the_model_and_the_world():
    virtual = LAUNCH / "virtual_wind_test.launch.yaml"
    got = _sim_node_params(virtual, {})
    assert {n: (p["lamina"], p["lamina_segments"]) for n, p in got.items()} == {
        "model": ("rigid", 3),
        "world": ("rigid", 3),
    }
    got = _sim_node_params(virtual, {"lamina": "flexible", "lamina_segments": "5"})
    assert (got["model"]["lamina"], got["model"]["lamina_segments"]) == ("flexible", 5)
    # the world's own YAMLs have no lamina data: it stays rigid unless told
    assert (got["world"]["lamina"], got["world"]["lamina_segments"]) == ("rigid", 5)
    got = _sim_node_params(
        virtual,
        {"lamina": "flexible", "world_lamina": "flexible", "world_lamina_segments": "4"}
        | {"world_like_model": "true"},
    )
    assert got["model"]["lamina"] == got["world"]["lamina"] == "flexible"
    assert (got["model"]["lamina_segments"], got["world"]["lamina_segments"]) == (3, 4)
    lab = LAUNCH / "lab_wind_test.launch.yaml"
    got = _sim_node_params(lab, {"tracker_config": "m.yaml", "lamina": "flexible"})
    assert got["model"]["lamina"] == "flexible" and got["model"]["lamina_segments"] == 3
