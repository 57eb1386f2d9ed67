"""The shipped Foxglove layout (config/foxglove_wind_test.json) only shows what the suite
publishes: every panel of the layout tree is configured, every message path names a suite topic
and a field its message type has, and the panels cover model vs measured angles and deflection,
the camera image with markers, contacts and charge."""

import importlib
import json
from pathlib import Path

import pytest

from leaf_common import topics

ROOT = Path(__file__).resolve().parents[3]
LAYOUT = ROOT / "ros_ws" / "src" / "leaf_lab" / "config" / "foxglove_wind_test.json"
TYPES = {  # topic -> message type (CONTRIBUTING.md's topic table)
    topics.MODEL_STATE: "leaf_interfaces/HybridState",
    topics.MODEL_CONTACTS: "leaf_interfaces/ContactEvent",
    topics.TRACKING_LEAVES: "leaf_interfaces/TrackedLeaves",
    topics.TRACKING_DEBUG_IMAGE: "sensor_msgs/Image",
    topics.ELECTROMETER_EVENTS: "leaf_interfaces/ContactEvent",
    topics.COMPARE_METRICS: "leaf_interfaces/ComparisonMetrics",
}


def message_class(name: str):
    pkg, cls = name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), cls)


def field_type(cls, path: list[str]) -> str:
    """The ROS type of cls.a.b.c (AssertionError naming the missing field)."""
    for i, name in enumerate(path):
        fields = cls.get_fields_and_field_types()
        assert name in fields, f"{cls.__name__} has no field {name!r}"
        t = fields[name]
        if i < len(path) - 1:
            pkg, _, sub = t.partition("/")
            cls = message_class(f"{pkg}/{sub}")
    return t


def leaves(node):
    return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])


def test_layout_panels_and_paths_exist():
    doc = json.loads(LAYOUT.read_text())
    panels = leaves(doc["layout"])
    assert sorted(panels) == sorted(doc["configById"])
    used = set()
    for pid, cfg in doc["configById"].items():
        if pid.startswith("Image!"):
            topic = cfg["imageMode"]["imageTopic"]
            assert TYPES[topic] == "sensor_msgs/Image"
            used.add(topic)
            continue
        for p in cfg["paths"]:
            topic, *path = p["value"].split(".")
            assert topic in TYPES, f"{pid}: {topic} is not a suite topic"
            t = field_type(message_class(TYPES[topic]), path)
            assert t in ("double", "boolean"), f"{p['value']} is {t}, not plottable"
            used.add(topic)
    assert used == set(TYPES)


@pytest.mark.parametrize(
    "needle",
    [
        "theta_e_rad",
        "lamina_angle_rad",
        "tracking/leaves.natural.y_c_m",
        "model/state.natural.y_c_m",
        "in_contact",
        "electrometer/events.charge_c",
        "model/contacts.charge_c",
    ],
)
def test_layout_shows_the_wind_test_quantities(needle):
    assert needle in LAYOUT.read_text()
