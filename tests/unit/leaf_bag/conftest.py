"""Helpers for the bag tests: rosbag2 fixtures, CDR bytes without ROS (rosbags' serializer)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
TESTDATA = ROOT.parent / "shared" / "testdata" / "rosbag2_jazzy"


@pytest.fixture
def testdata() -> Path:
    if not TESTDATA.is_dir():
        pytest.skip(f"rosbag2 fixtures not found at {TESTDATA} (expected beside the checkout)")
    return TESTDATA


@pytest.fixture(scope="session")
def typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@pytest.fixture
def string_cdr(typestore):
    """Serialized std_msgs/String (the same bytes rclpy's serialize_message produces)."""
    cls = typestore.types["std_msgs/msg/String"]

    def make(text: str) -> bytes:
        return bytes(typestore.serialize_cdr(cls(data=text), "std_msgs/msg/String"))

    return make
