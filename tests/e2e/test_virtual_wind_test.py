"""The virtual wind test end to end (issue 8), on a private ROS domain.

Two 10 s runs of `ros2 launch leaf_lab virtual_wind_test.launch.yaml` share this module (one rig
run each, several assertions on it): the world with the model's own leaf parameters
(`world_like_model:=true`) and the default, deliberately different world. Then `analyze` and the
`replay` launch on the equal run's bag, and a third run in which the tracker is SIGKILLed.

What the margins rest on (measured on this 2-core machine, other jobs running, docs/rig.md):
equal parameters give score 1.000 and RMS y_c 3-10 um (the tracker's ~0.03 px centroid error at
0.25 mm/px), the different world 0.55-0.60 and 2-6 mm.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest

from leafwind_testing import Proc
from leafwind_testing import take_domain as _take_domain

pytestmark = [pytest.mark.e2e, pytest.mark.ros, pytest.mark.slow]

DURATION_S = 10.0
# start-up (numba caches, discovery, the camera's reset sequence) + 10 s + orderly stop; on a
# loaded 2-core machine a run takes 25-35 s, so 180 s only catches a hang
RUN_TIMEOUT_S = 180.0
# The topics of the suite (CONTRIBUTING.md) the virtual wind test produces. Not expected:
# /camera/image_raw (excluded from the bag unless record_images:=true), /scope/samples (no scope
# in the rig), /clock (only the player), /tracking/debug_image (on request).
SUITE_TOPICS = ("/model/joint_states", "/model/state", "/model/contacts", "/wind",
                "/tracking/markers", "/tracking/leaves", "/tracking/joint_states",
                "/electrometer/samples", "/electrometer/events", "/rig/world/state",
                "/compare/metrics", "/diagnostics")
# ... of which these must carry messages in any 10 s run (contact events and /wind may be
# empty: at 6 m/s, mu = 1 the pair stays in constant contact; the wind is the model's Eq. 8)
NON_EMPTY = ("/model/joint_states", "/model/state", "/tracking/markers", "/tracking/leaves",
             "/tracking/joint_states", "/electrometer/samples", "/rig/world/state",
             "/compare/metrics", "/diagnostics")
DIAGNOSED = ("/world", "/model", "/tracker_node", "/electrometer_node", "/compare_node")
SUMMARY_FILES = ("summary.json", "summary.md", "deflection.png", "voltage_separation.png",
                 "events.png")


def _ros2() -> str:
    exe = shutil.which("ros2")
    if exe is None:
        pytest.fail("no ros2 command on PATH: source ros_ws/setup.bash (./leafwind setup)")
    return exe


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def env():
    dom, lock = _take_domain()
    e = dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
             PYTHONUNBUFFERED="1")
    yield e
    lock.close()


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("wind")


def _launch(env, out: Path, name: str, *args: str) -> tuple[Proc, Path, Path]:
    bag, report = out / name, out / f"{name}_report"
    cmd = [_ros2(), "launch", "leaf_lab", "virtual_wind_test.launch.yaml",
           f"duration:={DURATION_S}", f"bag:={bag}", f"report_dir:={report}",
           f"scpi_port:={_free_port()}", *args]
    return Proc(cmd, env), bag, report


def _wait(proc: Proc, timeout: float = RUN_TIMEOUT_S) -> int:
    try:
        return proc.p.wait(timeout)
    except subprocess.TimeoutExpired:
        text = proc.output()
        proc.stop()
        pytest.fail(f"{proc.args[:4]} did not end within {timeout} s; output:\n{text[-6000:]}")


def _run(env, out: Path, name: str, *args: str) -> dict:
    proc, bag, report = _launch(env, out, name, *args)
    code = _wait(proc)
    text = proc.output()
    summary = report / "summary.json"
    assert code == 0 and summary.exists(), f"exit {code}; output:\n{text[-6000:]}"
    return {"bag": bag, "report": report, "log": text,
            "summary": json.loads(summary.read_text())}


@pytest.fixture(scope="module")
def equal(env, out) -> dict:
    return _run(env, out, "equal", "world_like_model:=true")


@pytest.fixture(scope="module")
def different(env, out, equal) -> dict:  # after `equal`: the runs never overlap
    return _run(env, out, "different")


def _bag_counts(bag: Path) -> dict[str, int]:
    import yaml
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"]
            for t in meta["topics_with_message_count"]}


def _read(bag: Path, topic: str, cls) -> list:
    from rclpy.serialization import deserialize_message

    from leaf_bag.reader import BagReader
    return [deserialize_message(m.data, cls) for m in BagReader(str(bag)).messages([topic])]


def test_bag_holds_every_topic_of_the_suite(equal):
    counts = _bag_counts(equal["bag"])
    missing = [t for t in SUITE_TOPICS if t not in counts]
    assert not missing, (missing, counts)
    empty = [t for t in NON_EMPTY if counts[t] == 0]
    assert not empty, (empty, counts)
    # 10 s of the 500 Hz model and world; the tracker sees the 100 fps camera (drops allowed,
    # they are reported: 67-96 % tracked alone, 46 % with two rigs on the machine at load 8; a
    # quarter is required)
    assert counts["/model/state"] >= 0.9 * 500 * DURATION_S, counts
    assert counts["/rig/world/state"] >= 0.9 * 500 * DURATION_S, counts
    assert counts["/tracking/leaves"] >= 0.25 * 100 * DURATION_S, counts
    # a live comparison at 2 Hz over 10 s: at least 10 windows published
    assert counts["/compare/metrics"] >= 10, counts
    from diagnostic_msgs.msg import DiagnosticArray
    names = {s.name for a in _read(equal["bag"], "/diagnostics", DiagnosticArray)
             for s in a.status}
    assert set(DIAGNOSED) <= names, names


def test_summary_files_and_published_metrics(equal):
    from leaf_interfaces.msg import ComparisonMetrics
    for f in SUMMARY_FILES:
        assert (equal["report"] / f).stat().st_size > 0, f
    assert (equal["report"] / "tracker_config.yaml").exists()
    metrics = _read(equal["bag"], "/compare/metrics", ComparisonMetrics)
    scored = [m for m in metrics if math.isfinite(m.agreement_score)]
    assert len(scored) >= 10
    assert all(m.samples_model > 0 and m.samples_measured > 0 for m in scored)
    assert equal["summary"]["windows"]["count"] == len(metrics)


def test_equal_parameters_agree(equal):
    """World = model: what is left is the measurement error of the virtual camera + tracker,
    ~0.03 px = 8 um. Margins: RMS y_c <= 0.3 mm (30x the measured 3-10 um, 1/10 of the
    different world's), lamina angle <= 5 mrad (measured 0.04-0.06 mrad), score >= 0.9."""
    run = equal["summary"]["whole_run"]
    assert run["agreement_score"] >= 0.9, run
    for leaf in ("natural", "artificial"):
        assert run[f"rms_yc_{leaf}_m"] <= 0.3e-3, run
        assert run[f"rms_phi_{leaf}_rad"] <= 5e-3, run
    assert run["outcome_model"] == run["outcome_measured"]
    # every full window agrees too, not only the whole run. The windows ending in the first
    # window_s of the run hold the start transient and few samples (0.8-0.95 measured, the lag
    # estimate is least reliable there; docs/rig.md); all later ones scored 1.000.
    scored = [w for w in equal["summary"]["window_metrics"] if w["agreement_score"] is not None]
    first_end = min(w["t_end_s"] for w in scored)
    full = [w for w in scored if w["t_end_s"] >= first_end + w["window_s"]]
    assert len(full) >= 8, len(full)
    worst = min(w["agreement_score"] for w in full)
    assert worst >= 0.9, [round(w["agreement_score"], 3) for w in full]


def test_different_parameters_are_clearly_worse(equal, different):
    """The default world (stiffer petioles, less damping) is a different pair of leaves: the
    score must drop by more than 0.2 (measured 1.00 -> 0.55-0.60) and the deflection error grow
    beyond 1 mm (measured 2-6 mm, i.e. > 100x the equal run's)."""
    eq, diff = equal["summary"]["whole_run"], different["summary"]["whole_run"]
    assert diff["agreement_score"] <= eq["agreement_score"] - 0.2, (eq, diff)
    rms_eq = max(eq["rms_yc_natural_m"], eq["rms_yc_artificial_m"])
    rms_diff = max(diff["rms_yc_natural_m"], diff["rms_yc_artificial_m"])
    assert rms_diff >= 1e-3 and rms_diff >= 10 * rms_eq, (rms_eq, rms_diff)


# Whole-run metrics of two computations over (nearly) the same samples: live vs analyze can
# differ only by samples the live node had not received when it stopped (the recorder keeps
# them); measured: identical in every run so far (same sample counts). Allowed: 1e-3 on the
# score, 10 % + 1 um on the RMS values, a few samples' worth on ~800.
WHOLE_RUN_TOL = {"agreement_score": (1e-3, 0.0), "rms_yc_natural_m": (1e-6, 0.1),
                 "rms_yc_artificial_m": (1e-6, 0.1), "rms_phi_natural_rad": (1e-5, 0.1),
                 "rms_phi_artificial_rad": (1e-5, 0.1)}


def _assert_close(live: dict, other: dict, tol: dict) -> None:
    for key, (abs_tol, rel_tol) in tol.items():
        a, b = live[key], other[key]
        assert abs(a - b) <= abs_tol + rel_tol * abs(a), (key, a, b)
    for key in ("outcome_model", "outcome_measured"):
        assert live[key] == other[key], key


def test_analyze_reproduces_the_live_metrics(equal, out):
    """`analyze` with the launch's compare settings (offset_mode estimate) recomputes every
    recorded window whose samples had all arrived live, bit-identical up to 1e-9 relative
    (leaf_lab/analyze.py REL_TOL), and the whole run within WHOLE_RUN_TOL."""
    dest = out / "equal_analysis"
    res = subprocess.run([_ros2(), "run", "leaf_lab", "analyze", str(equal["bag"]),
                          "--out", str(dest), "--offset-mode", "estimate"],
                         env=dict(os.environ), capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr + res.stdout
    doc = json.loads((dest / "summary.json").read_text())
    lvo = doc["live_vs_offline"]
    assert lvo["recorded_windows"] >= 10
    assert lvo["compared"] >= lvo["recorded_windows"] // 2, lvo  # most windows were complete
    assert lvo["mismatched_fields"] == {} and lvo["equal"], lvo
    # only the electrical metrics may lack data live: an electrometer event published before
    # the live compare_node had discovered the electrometer reaches only the recorder
    assert set(lvo["inputs_differ"]) <= {"impact_rate_electrical_hz", "event_precision",
                                         "event_recall"}, lvo
    _assert_close(equal["summary"]["whole_run"], doc["whole_run"], WHOLE_RUN_TOL)


# Replay goes through DDS again and the windows are laid on the /clock ticks, so only the whole
# run is compared: the same samples unless DDS drops a few (reliable, depth 2000; measured:
# none, whole run identical in every run so far). Allowed: 2 % of the samples, 0.02 on the
# score, 25 % + 2 um on the RMS values.
REPLAY_TOL = {"agreement_score": (0.02, 0.0), "rms_yc_natural_m": (2e-6, 0.25),
              "rms_yc_artificial_m": (2e-6, 0.25), "rms_phi_natural_rad": (2e-5, 0.25),
              "rms_phi_artificial_rad": (2e-5, 0.25)}


def test_replay_reproduces_the_live_metrics(equal, env, out):
    report = out / "equal_replay"
    proc = Proc([_ros2(), "launch", "leaf_lab", "replay.launch.yaml", f"bag:={equal['bag']}",
                 f"report_dir:={report}"], env)
    code = _wait(proc)
    text = proc.output()
    assert code == 0 and (report / "summary.json").exists(), text[-6000:]
    doc = json.loads((report / "summary.json").read_text())
    live = equal["summary"]["whole_run"]
    replay = doc["whole_run"]
    n_live, n_replay = live["samples_measured"], replay["samples_measured"]
    assert abs(n_replay - n_live) <= 0.02 * n_live, (n_live, n_replay)
    _assert_close(live, replay, REPLAY_TOL)
    assert doc["windows"]["count"] >= 10


def test_a_killed_node_stops_the_launch_and_the_bag_stays_readable(env, out, different):
    """SIGKILL the tracker mid-run: the launch names it, stops the others (exit code 1), and the
    bag written so far opens with `ros2 bag info` (after `ros2 bag reindex` if it must)."""
    proc, bag, _ = _launch(env, out, "killed")
    deadline = time.monotonic() + 120.0
    pid = None
    while time.monotonic() < deadline and proc.p.poll() is None:
        text = proc.output()
        m = re.search(r"\[tracker_node-1\]: process started with pid \[(\d+)\]", text)
        # the run has started once the camera has restarted the world for the tracker
        if m and "(await_restart)" in text:
            pid = int(m.group(1))
            break
        time.sleep(0.2)
    assert pid is not None, proc.output()[-6000:]
    time.sleep(3.0)  # a few seconds of wind into the bag
    os.kill(pid, signal.SIGKILL)
    code = _wait(proc, 60.0)
    text = proc.output()
    assert code == 1, text[-4000:]
    assert "process tracker_node-1 died with exit code -9" in text, text[-4000:]
    info = subprocess.run([_ros2(), "bag", "info", str(bag)], env=env, capture_output=True,
                          text=True, timeout=60)
    if info.returncode != 0:
        subprocess.run([_ros2(), "bag", "reindex", str(bag)], env=env, check=True, timeout=60)
        info = subprocess.run([_ros2(), "bag", "info", str(bag)], env=env,
                              capture_output=True, text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    count = re.search(r"Topic: /rig/world/state \| Type: \S+ \| Count: (\d+)", info.stdout)
    assert count and int(count.group(1)) >= 500, info.stdout  # > 1 s of the 500 Hz world
    counts = _bag_counts(bag)
    assert counts.get("/tracking/leaves", 0) > 0, counts
