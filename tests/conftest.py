"""Shared fixtures: every test that touches ROS gets its own ROS_DOMAIN_ID and stays on loopback.

Domain ids are taken from 1..100 with an exclusive file lock held for the test's duration, so
that concurrent pytest processes on the same machine (CI, developers, helpers) never meet.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from leafwind_testing import Proc, take_domain

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
# A process-wide domain for in-process rclpy use that does not take the fixture.
_PROCESS_DOMAIN, _PROCESS_LOCK = take_domain()
os.environ["ROS_DOMAIN_ID"] = str(_PROCESS_DOMAIN)


@pytest.fixture
def domain_id() -> Iterator[int]:
    """A ROS_DOMAIN_ID nobody else on this machine uses while the test runs."""
    dom, fh = take_domain()
    try:
        yield dom
    finally:
        fh.close()


@pytest.fixture
def ros_env(domain_id: int) -> dict[str, str]:
    """Environment for subprocesses: private domain, loopback-only discovery."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture
def rclpy_context(domain_id: int):
    """An initialised rclpy context on the private domain (shut down afterwards)."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.fixture
def rclpy_node(rclpy_context):
    """A node plus a helper to spin it until a predicate holds (always with a timeout)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    node = Node(f"test_probe_{os.getpid()}", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)

    def spin_until(pred: Callable[[], bool], timeout: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            if pred():
                return True
        return pred()

    node.spin_until = spin_until  # type: ignore[attr-defined]
    try:
        yield node
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()


@pytest.fixture
def start_process(ros_env) -> Iterator[Callable[..., Proc]]:
    """Start commands (e.g. ``["ros2", "run", ...]``) on the private domain; all are stopped
    at the end."""
    procs: list[Proc] = []

    def start(args: list[str], env: dict[str, str] | None = None, cwd: Path | None = None) -> Proc:
        proc = Proc(args, env or ros_env, cwd)
        procs.append(proc)
        return proc

    yield start
    for proc in procs:
        proc.stop()
