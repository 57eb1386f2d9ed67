"""Helpers of the bag node tests (recorder/player executables on the private domain)."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
LIB = ROOT / "ros_ws" / "install" / "leaf_bag" / "lib" / "leaf_bag"
TESTDATA = ROOT.parent / "shared" / "testdata" / "rosbag2_jazzy"


def exe(name: str) -> str:
    path = LIB / name
    if not path.exists():
        import pytest

        pytest.skip(f"{path} not built; run ./leafwind setup")
    return str(path)


def wait_for(pred: Callable[[], bool], timeout: float, what: str, spin=None) -> None:
    """Spin (or sleep) until pred() holds; AssertionError naming `what` after `timeout` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if spin is not None:
            spin(0.05)
        else:
            time.sleep(0.05)
        if pred():
            return
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def call_trigger(node, name: str, srv_type=None, request=None, timeout: float = 10.0):
    """Call a service, spinning the fixture node's own executor until the answer arrives."""
    from std_srvs.srv import Trigger

    srv_type = srv_type or Trigger
    client = node.create_client(srv_type, name)
    try:
        assert client.wait_for_service(timeout_sec=timeout), f"service {name} not available"
        future = client.call_async(request or srv_type.Request())
        node.spin_until(future.done, timeout)
        assert future.done(), f"no answer from {name} within {timeout} s"
        return future.result()
    finally:
        node.destroy_client(client)
