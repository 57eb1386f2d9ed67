"""`./leafwind setup` is idempotent: a second run reuses the venv and the colcon build."""

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_second_setup_is_a_no_op():
    stamp = ROOT / "ros_ws" / "install" / ".leafwind-build"
    req = ROOT / ".venv" / ".leafwind-req"
    before = (stamp.stat().st_mtime_ns, req.stat().st_mtime_ns)
    out = subprocess.run(
        [str(ROOT / "leafwind"), "setup"],
        capture_output=True,
        text=True,
        timeout=600,
        env=dict(os.environ),
    )
    assert out.returncode == 0, out.stderr
    assert "building" not in out.stderr and "installing" not in out.stderr, out.stderr
    assert (stamp.stat().st_mtime_ns, req.stat().st_mtime_ns) == before


def test_environment_file_sets_ros_variables():
    script = f"source {ROOT}/ros_ws/setup.bash && env"
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "AMENT_PREFIX_PATH", "RMW_IMPLEMENTATION")
    }
    out = subprocess.run(
        ["bash", "-c", script], capture_output=True, text=True, env=env, timeout=60
    )
    assert out.returncode == 0, out.stderr
    got = dict(line.split("=", 1) for line in out.stdout.splitlines() if "=" in line)
    assert got["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert got["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"
    assert got["ROS_DISTRO"] == "jazzy"
    prefixes = got["AMENT_PREFIX_PATH"].split(":")
    assert str(ROOT / ".venv") in prefixes
    assert str(ROOT / "ros_ws" / "install" / "leaf_interfaces") in prefixes


def test_user_choice_of_discovery_range_is_kept():
    script = f"source {ROOT}/ros_ws/setup.bash && echo $ROS_AUTOMATIC_DISCOVERY_RANGE"
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")
    out = subprocess.run(
        ["bash", "-c", script], capture_output=True, text=True, env=env, timeout=60
    )
    assert out.stdout.strip() == "SUBNET"
