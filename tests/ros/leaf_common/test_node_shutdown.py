"""Every node of the suite stops cleanly on SIGINT and on SIGTERM (issue 11): exit code 0,
no KeyboardInterrupt / ExternalShutdownException traceback. One signal per node, alternating, so
both signals are used; the heartbeat test covers both on one node (test_node_layer.py)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
INSTALL = ROOT / "ros_ws" / "install"
pytestmark = pytest.mark.ros


def exe(pkg: str, name: str) -> str:
    return str(INSTALL / pkg / "lib" / pkg / name)


def _inputs(tmp: Path) -> dict[str, str]:
    csv = tmp / "volts.csv"
    t = np.arange(0, 20, 0.001)
    np.savetxt(csv, np.column_stack([t, 0.01 * np.sin(2 * np.pi * 5 * t)]), delimiter=",")
    frames = tmp / "frames"
    frames.mkdir()
    for k in range(5):
        img = np.full((64, 64), 200, np.uint8)
        cv2.circle(img, (20 + k, 30), 4, 0, -1)
        cv2.imwrite(str(frames / f"f_{k:03d}.png"), img)
    return {"csv": str(csv), "frames": str(frames), "out": str(tmp / "summary")}


NODES = [  # (node name in the graph, command, signal)
    ("sim_node", [exe("leaf_sim", "sim_node")], signal.SIGINT),
    (
        "tracker_node",
        [
            exe("leaf_tracking", "tracker_node"),
            "--ros-args",
            "-p",
            "markers:=['a=20,30']",
            "-p",
            "fps:=100.0",
        ],
        signal.SIGTERM,
    ),
    (
        "camera_node",
        [
            exe("leaf_tracking", "camera_node"),
            "--ros-args",
            "-p",
            "source:={frames}",
            "-p",
            "fps:=10.0",
            "-p",
            "loop:=true",
        ],
        signal.SIGINT,
    ),
    (
        "electrometer_node",
        [
            exe("leaf_electrometer", "electrometer_node"),
            "--ros-args",
            "-p",
            "resource:=file:{csv}",
        ],
        signal.SIGTERM,
    ),
    (
        "scope_node",
        [
            exe("leaf_electrometer", "scope_node"),
            "--ros-args",
            "-p",
            "resource:=file:{csv}",
            "-p",
            "points:=1000",
        ],
        signal.SIGINT,
    ),
    (
        "virtual_electrometer",
        [
            exe("leaf_electrometer", "virtual_electrometer"),
            "--ros-args",
            "-p",
            "port:=0",
            "-p",
            "gap_source:=flap:freq_hz=5",
        ],
        signal.SIGTERM,
    ),
    (
        "compare_node",
        [exe("leaf_lab", "compare_node"), "--ros-args", "-p", "output_dir:={out}"],
        signal.SIGINT,
    ),
    ("virtual_camera", [exe("leaf_lab", "virtual_camera")], signal.SIGTERM),
    ("live_view", [exe("leaf_lab", "live_view"), "--ros-args", "-p", "port:=0"], signal.SIGINT),
    ("rosbag2_recorder", [exe("leaf_bag", "recorder"), "-a", "-o", "{out}_bag"], signal.SIGTERM),
]


@pytest.mark.parametrize("name, cmd, sig", NODES, ids=[n[0] for n in NODES])
def test_node_stops_cleanly(rclpy_node, start_process, tmp_path, name, cmd, sig):
    paths = _inputs(tmp_path)
    proc = start_process([c.format(**paths) for c in cmd])
    up = rclpy_node.spin_until(
        lambda: name in rclpy_node.get_node_names() or proc.p.poll() is not None, timeout=60
    )
    assert up and proc.p.poll() is None, proc.output()
    time.sleep(0.5)  # spinning, timers and threads running
    os.kill(proc.p.pid, sig)
    try:
        code = proc.p.wait(30)
    except Exception:  # noqa: BLE001 - reported with the output
        code = None
    out = proc.output()
    assert code == 0, f"{name}: exit {code} after {sig.name}\n{out}"
    for bad in ("Traceback", "KeyboardInterrupt", "ExternalShutdownException"):
        assert bad not in out, f"{name}: {bad} after {sig.name}\n{out}"
