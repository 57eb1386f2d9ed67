"""`lab_wind_test` as the README runs it, with stand-ins for the lab: a world sim seen by the
virtual camera (the "camera driver" on an image topic) and the virtual Keithley 6517B on a TCP
socket (the "instrument"). No leaf files are given, so the model runs the packaged leaves.

The launch is stopped as a terminal's Ctrl-C stops it: SIGINT to its whole process group. It
must exit 0 (no node died, during the run or the stop), leave compare_node's summary.json and a
bag with the tracked leaves, the electrometer samples and the camera images.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import textwrap
import time
from pathlib import Path

import pytest

from leafwind_testing import Proc
from leafwind_testing import take_domain as _take_domain

pytestmark = [pytest.mark.e2e, pytest.mark.ros, pytest.mark.slow]

FPS = 50.0  # the stand-in camera; the lab one runs at ~900 fps

STAND_INS = """\
launch:
- arg: {name: port}
- arg: {name: calibration}
- node:
    pkg: leaf_sim
    exec: sim_node
    name: world
    param:
    - {name: wind_speed, value: 6.0}
    - {name: frame_id, value: world}
    remap:
    - {from: /model/state, to: /rig/world/state}
    - {from: /model/joint_states, to: /rig/world/joint_states}
    - {from: /model/contacts, to: /rig/world/contacts}
- node:
    pkg: leaf_lab
    exec: virtual_camera
    name: virtual_camera
    param:
    - {name: fps, value: %(fps)s}
    - {name: calibration_file, value: $(var calibration)}
- node:
    pkg: leaf_electrometer
    exec: virtual_electrometer
    name: virtual_electrometer
    param:
    - {name: port, value: $(var port)}
    - {name: gap_topic, value: /rig/world/state}
"""


def _ros2() -> str:
    exe = shutil.which("ros2")
    if exe is None:
        pytest.fail("no ros2 command on PATH: source ros_ws/setup.bash (./leafwind setup)")
    return exe


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(pred, timeout: float, what: str, *procs: Proc) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return
        for p in procs:
            if p.p.poll() is not None:
                pytest.fail(
                    f"{p.args[:4]} ended (exit {p.p.returncode}) while waiting for "
                    f"{what}:\n{p.output()[-6000:]}"
                )
        time.sleep(0.2)
    pytest.fail(
        f"timed out after {timeout} s waiting for {what}:\n"
        + "\n".join(p.output()[-4000:] for p in procs)
    )


def _counts(bag: Path) -> dict[str, int]:
    from leaf_bag import metadata as md

    try:  # rewritten at every flush while recording
        meta = md.load(bag / "metadata.yaml")
    except Exception:  # noqa: BLE001 - not there yet, or being replaced
        return {}
    return {t.name: t.message_count for t in meta.topics}


def test_lab_wind_test_with_stand_ins_and_packaged_leaves_stops_on_group_sigint(tmp_path):
    dom, lock = _take_domain()
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(dom),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    port, calibration = _free_port(), tmp_path / "markers.yaml"
    stand_ins_file = tmp_path / "stand_ins.launch.yaml"
    stand_ins_file.write_text(textwrap.dedent(STAND_INS % {"fps": FPS}))
    bag, report = tmp_path / "wt_01", tmp_path / "wt_01_report"
    stand_ins = Proc(
        [_ros2(), "launch", str(stand_ins_file), f"port:={port}", f"calibration:={calibration}"],
        env,
    )
    lab = None
    try:
        _wait(calibration.exists, 120, "the stand-in camera's tracker config", stand_ins)
        # the README's command (leaf files not given: the packaged ones)
        lab = Proc(
            [
                _ros2(),
                "launch",
                "leaf_lab",
                "lab_wind_test.launch.yaml",
                "image_topic:=/camera/image_raw",
                f"tracker_config:={calibration}",
                f"electrometer:=TCPIP::127.0.0.1::{port}::SOCKET",
                "wind_speed:=6.0",
                f"camera_fps:={FPS}",
                f"bag:={bag}",
                f"report_dir:={report}",
            ],
            env,
        )
        wanted = (
            "/tracking/leaves",
            "/electrometer/samples",
            "/model/state",
            "/camera/image_raw",
            "/compare/metrics",
        )  # the last: the comparison runs
        _wait(
            lambda: all(_counts(bag).get(t, 0) > 0 for t in wanted),
            240,
            f"{wanted} in the live bag",
            lab,
            stand_ins,
        )
        time.sleep(3.0)  # a few seconds of comparison
        os.killpg(lab.p.pid, signal.SIGINT)  # a terminal's Ctrl-C: the whole group
        try:
            code = lab.p.wait(90)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the lab launch did not stop within 90 s:\n{lab.output()[-6000:]}")
        out = lab.output()
        assert code == 0, out[-6000:]
        assert "process has died" not in out, out[-6000:]
        assert "[WARNING] [launch]: user interrupted with ctrl-c (SIGINT)" in out
        assert (report / "summary.json").exists(), out[-8000:]
        summary = json.loads((report / "summary.json").read_text())
        # the live comparison saw both sides (a 3 s run is too short for the whole-run metrics)
        assert summary["samples"]["model"] > 0 and summary["samples"]["measured"] > 0, summary[
            "samples"
        ]
        from leaf_bag import BagReader

        topics = BagReader(bag).topics  # closed cleanly: complete files
        assert all(topics[t].message_count > 0 for t in wanted), {
            t: topics[t].message_count for t in wanted if t in topics
        }
    finally:
        if lab is not None:
            lab.stop(30)
        stand_ins.stop(30)
        lock.close()
