"""The virtual wind test end to end (issues 8, 14), on a private ROS domain.

Three runs of `ros2 launch leaf_lab virtual_wind_test.launch.yaml` share this module (one rig
run each, several assertions on it), all at 6 m/s: the repeated-impact regime (mu = 0.6,
kappa = 1, 12 s) with the world equal to the model (`world_like_model:=true`) and with the
default, deliberately different world, and constant contact (mu = kappa = 1, world = model).
Then `analyze` (no options) and the `replay` launch on the equal run's bag, and a fourth run in
which the tracker is SIGKILLed.

What the margins rest on (measured on this 2-core machine, other jobs running, docs/rig.md,
docs/compare.md): equal parameters give RMS y_c of tens of um (the tracker's centroid error at
0.46 mm/px), the different world mm.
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

DURATION_S = 12.0  # >= 12 s: six gust cycles, six contacts in the repeated-impact regime
IMPACT_REGIME = ("mu:=0.6", "kappa:=1.0")
MARKERS = (
    "natural_tip",
    "natural_center",
    "natural_base",
    "artificial_tip",
    "artificial_center",
    "artificial_base",
)
# start-up (numba caches, discovery, the camera's reset sequence) + 10 s + orderly stop; on a
# loaded 2-core machine a run takes 25-35 s, so 180 s only catches a hang
RUN_TIMEOUT_S = 180.0
# The topics of the suite (CONTRIBUTING.md) the virtual wind test produces. Not expected:
# /camera/image_raw (excluded from the bag unless record_images:=true), /scope/samples (no scope
# in the rig), /clock (only the player), /tracking/debug_image (on request).
SUITE_TOPICS = (
    "/model/joint_states",
    "/model/state",
    "/model/contacts",
    "/wind",
    "/tracking/markers",
    "/tracking/leaves",
    "/tracking/joint_states",
    "/electrometer/samples",
    "/electrometer/events",
    "/rig/world/state",
    "/compare/metrics",
    "/diagnostics",
)
# ... of which these must carry messages in any 10 s run (contact events and /wind may be
# empty: at 6 m/s, mu = 1 the pair stays in constant contact; the wind is the model's Eq. 8)
NON_EMPTY = (
    "/model/joint_states",
    "/model/state",
    "/tracking/markers",
    "/tracking/leaves",
    "/tracking/joint_states",
    "/electrometer/samples",
    "/rig/world/state",
    "/compare/metrics",
    "/diagnostics",
)
DIAGNOSED = ("/world", "/model", "/tracker_node", "/electrometer_node", "/compare_node")
SUMMARY_FILES = (
    "summary.json",
    "summary.md",
    "deflection.png",
    "voltage_separation.png",
    "events.png",
    "impact_rate.png",
    "charge_per_contact.png",
)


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
    e = dict(
        os.environ,
        ROS_DOMAIN_ID=str(dom),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    yield e
    lock.close()


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("wind")


def _launch(
    env, out: Path, name: str, *args: str, duration: float = DURATION_S
) -> tuple[Proc, Path, Path]:
    bag, report = out / name, out / f"{name}_report"
    cmd = [
        _ros2(),
        "launch",
        "leaf_lab",
        "virtual_wind_test.launch.yaml",
        f"duration:={duration}",
        f"bag:={bag}",
        f"report_dir:={report}",
        f"scpi_port:={_free_port()}",
        *args,
    ]
    return Proc(cmd, env), bag, report


def _wait(proc: Proc, timeout: float = RUN_TIMEOUT_S) -> int:
    try:
        return proc.p.wait(timeout)
    except subprocess.TimeoutExpired:
        text = proc.output()
        proc.stop()
        pytest.fail(f"{proc.args[:4]} did not end within {timeout} s; output:\n{text[-6000:]}")


def _run(env, out: Path, name: str, *args: str, duration: float = DURATION_S) -> dict:
    proc, bag, report = _launch(env, out, name, *args, duration=duration)
    code = _wait(proc)
    text = proc.output()
    summary = report / "summary.json"
    assert code == 0 and summary.exists(), f"exit {code}; output:\n{text[-6000:]}"
    return {"bag": bag, "report": report, "log": text, "summary": json.loads(summary.read_text())}


@pytest.fixture(scope="module")
def equal(env, out) -> dict:
    return _run(env, out, "equal", "world_like_model:=true", *IMPACT_REGIME)


@pytest.fixture(scope="module")
def different(env, out, equal) -> dict:  # after `equal`: the runs never overlap
    return _run(env, out, "different", *IMPACT_REGIME)


@pytest.fixture(scope="module")
def constant(env, out, different) -> dict:
    return _run(
        env, out, "constant", "world_like_model:=true", "mu:=1.0", "kappa:=1.0", duration=8.0
    )


def _marker_fractions(bag: Path) -> tuple[dict[str, float], int, int]:
    """({marker: valid fraction of the processed frames}, frames processed, frames dropped)."""
    from leaf_interfaces.msg import TrackedMarkers

    frames = _read(bag, "/tracking/markers", TrackedMarkers)
    valid = {n: 0 for n in MARKERS}
    for f in frames:
        for m in f.markers:
            valid[m.name] += bool(m.valid)
    n = max(len(frames), 1)
    return {k: v / n for k, v in valid.items()}, len(frames), sum(f.dropped_before for f in frames)


def _bag_counts(bag: Path) -> dict[str, int]:
    import yaml

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {
        t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
    }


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
    # the world's states at the camera's 100 fps (state_rate_hz: what the camera renders)
    assert counts["/rig/world/state"] >= 0.9 * 100 * DURATION_S, counts
    assert counts["/tracking/leaves"] >= 0.25 * 100 * DURATION_S, counts
    # a live comparison at 2 Hz over 10 s: at least 10 windows published
    assert counts["/compare/metrics"] >= 10, counts
    from diagnostic_msgs.msg import DiagnosticArray

    names = {
        s.name for a in _read(equal["bag"], "/diagnostics", DiagnosticArray) for s in a.status
    }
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
    # the electrical terms end where the electrometer's events are complete, at or before the
    # window end (issue 15: the windows no longer wait for them); NaN only while it had not
    # vouched for any (the start) or was stale
    lags = [m.electrical_lag_s for m in metrics if math.isfinite(m.electrical_lag_s)]
    assert len(lags) >= len(metrics) // 2 and min(lags) >= 0.0, lags
    assert equal["summary"]["live"]["late_electrical_events"] == 0, equal["summary"]["live"]


def test_equal_parameters_agree(equal):
    """World = model in the repeated-impact regime (mu = 0.6 at 6 m/s): the angles and
    deflections agree to the tracker's error (RMS y_c <= 0.3 mm, lamina angle <= 5 mrad), both
    sides are in repeated impacts, matched on the electrical episodes, with energy on both."""
    run = equal["summary"]["whole_run"]
    for leaf in ("natural", "artificial"):
        assert run[f"rms_yc_{leaf}_m"] <= 0.3e-3, run
        assert run[f"rms_phi_{leaf}_rad"] <= 5e-3, run
    assert run["outcome_model"] == run["outcome_measured"] == "multiple_impacts", run
    assert run["match_source"] == "electrical", run
    assert run["episodes_model"] >= 5, run  # one contact per 2 s gust cycle
    assert run["energy_model_j"] > 0 and run["energy_measured_j"] > 0, run


def test_equal_world_contacts_meet_the_target(equal):
    """The issue's target: the contacts are the same contacts (event precision and recall
    >= 0.95, impact rate within 5 %, charge per contact within 5 %). Met in 5 of 6 runs before
    the world's reset stopped making an electrical contact (the 6th: 7 electrical episodes
    against 6, an impact spike at the reset: leaf_electrometer virtual_signal.restart); after it
    and the detector's own-extent charge (two runs, load 10-14): P = R = 1.0, 0.5002 vs 0.5001
    impacts/s, 0.867 vs 0.869 / 0.865 nC (+0.2 / -0.1 %), energy -0.3 / -0.9 %."""
    run = equal["summary"]["whole_run"]
    assert run["event_precision"] >= 0.95 and run["event_recall"] >= 0.95, run
    rate_m, rate_e = run["impact_rate_model_hz"], run["impact_rate_electrical_hz"]
    assert abs(rate_e - rate_m) <= 0.05 * rate_m, (rate_m, rate_e)
    q_m, q_e = run["charge_per_contact_model_c"], run["charge_per_contact_measured_c"]
    assert abs(q_e - q_m) <= 0.05 * q_m, (q_m, q_e)
    e_m, e_e = run["energy_model_j"], run["energy_measured_j"]
    assert abs(e_e - e_m) <= 0.1 * e_m, (e_m, e_e)


def test_equal_world_agreement_score_meets_the_target(equal):
    """The issue's target for the whole comparison: agreement score >= 0.95."""
    run = equal["summary"]["whole_run"]
    assert run["agreement_score"] >= 0.95, run


def test_every_marker_is_tracked(equal, different, constant):
    """The view from the leaves' reach: every marker in >= 99 % of the processed frames in
    each configuration (before: the artificial tip left the 640x480 frame at mu = 0.6)."""
    for run in (equal, different, constant):
        frac, frames, dropped = _marker_fractions(run["bag"])
        assert frames >= 0.25 * 100 * 8, (frames, dropped)
        assert min(frac.values()) >= 0.99, (run["bag"].name, frac, frames, dropped)
        assert "outside the" not in run["log"], run["log"][-4000:]


def test_constant_contact_has_no_spurious_events(constant):
    """mu = kappa = 1 at 6 m/s: the pair stays in contact; no contact episode begins on either
    side (model, electrometer, tracking)."""
    run = constant["summary"]["whole_run"]
    assert run["outcome_model"] == run["outcome_measured"] == "constant_contact", run
    assert run["episodes_model"] == 0 and run["episodes_measured"] == 0, run
    assert run["impact_rate_tracked_hz"] == 0.0, run
    assert run["impact_rate_electrical_hz"] in (0.0, None), run


def test_different_parameters_are_clearly_worse(equal, different):
    """The default world (stiffer petioles, less damping) is a different pair of leaves: the
    score must drop by more than 0.2 and the deflection error grow beyond 1 mm (> 10x the equal
    run's); the terms that differ are named in the score terms (angle and deflection < 0.9)."""
    eq, diff = equal["summary"]["whole_run"], different["summary"]["whole_run"]
    assert diff["agreement_score"] <= eq["agreement_score"] - 0.2, (eq, diff)
    assert diff["score_terms"]["deflection"] < 0.9 and diff["score_terms"]["angle"] < 0.9, diff
    rms_eq = max(eq["rms_yc_natural_m"], eq["rms_yc_artificial_m"])
    rms_diff = max(diff["rms_yc_natural_m"], diff["rms_yc_artificial_m"])
    assert rms_diff >= 1e-3 and rms_diff >= 10 * rms_eq, (rms_eq, rms_diff)


# The whole-run metrics analyze must reproduce exactly (1e-9 relative), charge and energy
# included, from the bag alone (the live configuration travels on /compare/config).
EXACT = (
    "agreement_score",
    "rms_yc_natural_m",
    "rms_yc_artificial_m",
    "rms_phi_natural_rad",
    "rms_phi_artificial_rad",
    "time_offset_s",
    "impact_rate_model_hz",
    "impact_rate_electrical_hz",
    "impact_rate_tracked_hz",
    "event_precision",
    "event_recall",
    "event_f1",
    "episodes_model",
    "episodes_measured",
    "charge_per_contact_model_c",
    "charge_per_contact_measured_c",
    "energy_model_j",
    "energy_measured_j",
    "power_model_w",
    "power_measured_w",
    "load_ohm",
    "samples_model",
    "samples_measured",
)


def test_analyze_reproduces_the_live_metrics(equal, out):
    """`analyze BAG` with no options takes the live configuration from the bag (and says so),
    recomputes every recorded window whose samples had all arrived live, bit-identical up to
    1e-9 relative (leaf_lab/analyze.py REL_TOL), and the whole run exactly; or, where the bag
    and the live node had other inputs, analyze says which (never a silent difference)."""
    dest = out / "equal_analysis"
    res = subprocess.run(
        [_ros2(), "run", "leaf_lab", "analyze", str(equal["bag"]), "--out", str(dest)],
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr + res.stdout
    assert "the live comparison's, from the bag's /compare/config" in res.stdout, res.stdout
    doc = json.loads((dest / "summary.json").read_text())
    assert doc["config"]["offset_mode"] == "estimate"  # the launch's setting, from the bag
    lvo = doc["live_vs_offline"]
    assert lvo["recorded_windows"] >= 10
    assert lvo["compared"] >= lvo["recorded_windows"] // 2, lvo  # most windows were complete
    # only the electrical metrics may lack data live: an electrometer event published before
    # the live compare_node had discovered the electrometer reaches only the recorder
    assert set(lvo["inputs_differ"]) <= {
        "impact_rate_electrical_hz",
        "event_precision",
        "event_recall",
        "event_f1",
        "charge_per_contact_measured_c",
        "energy_measured_j",
        "power_measured_w",
    }, lvo
    live, offline = equal["summary"]["whole_run"], doc["whole_run"]
    differ = [
        (key, live[key], offline[key])
        for key in EXACT
        if not (
            (live[key] is None and offline[key] is None)
            or live[key] == pytest.approx(offline[key], rel=1e-9, abs=0)
        )
    ]
    differ += [
        (key, live[key], offline[key])
        for key in ("outcome_model", "outcome_measured", "match_source")
        if live[key] != offline[key]
    ]
    if lvo["mismatched_fields"] or differ:
        # inexact: only where the inputs differed (a message one side had and the other not),
        # and then said by analyze per topic (live_vs_offline.inputs_notes), never silently
        named = [n for n in lvo["inputs_notes"] if n.startswith("/")]
        assert named, (lvo["mismatched_fields"], differ, lvo["inputs_notes"])


# Replay goes through DDS again and the windows are laid on the /clock ticks, so only the whole
# run is compared: the same samples unless DDS drops a few (reliable, depth 2000; measured:
# none, whole run identical in every run so far). Allowed: 2 % of the samples, 0.02 on the
# score, 25 % + 2 um on the RMS values.
REPLAY_TOL = {
    "agreement_score": (0.02, 0.0),
    "rms_yc_natural_m": (2e-6, 0.25),
    "rms_yc_artificial_m": (2e-6, 0.25),
    "rms_phi_natural_rad": (2e-5, 0.25),
    "rms_phi_artificial_rad": (2e-5, 0.25),
}


def _assert_close(live: dict, other: dict, tol: dict) -> None:
    for key, (abs_tol, rel_tol) in tol.items():
        a, b = live[key], other[key]
        assert abs(a - b) <= abs_tol + rel_tol * abs(a), (key, a, b)
    for key in ("outcome_model", "outcome_measured"):
        assert live[key] == other[key], key


def test_replay_reproduces_the_live_metrics(equal, env, out):
    report = out / "equal_replay"
    proc = Proc(
        [
            _ros2(),
            "launch",
            "leaf_lab",
            "replay.launch.yaml",
            f"bag:={equal['bag']}",
            f"report_dir:={report}",
        ],
        env,
    )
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


def test_a_killed_node_stops_the_launch_and_the_bag_stays_readable(env, out, constant):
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
    info = subprocess.run(
        [_ros2(), "bag", "info", str(bag)], env=env, capture_output=True, text=True, timeout=60
    )
    if info.returncode != 0:
        subprocess.run([_ros2(), "bag", "reindex", str(bag)], env=env, check=True, timeout=60)
        info = subprocess.run(
            [_ros2(), "bag", "info", str(bag)], env=env, capture_output=True, text=True, timeout=60
        )
    assert info.returncode == 0, info.stderr
    count = re.search(r"Topic: /rig/world/state \| Type: \S+ \| Count: (\d+)", info.stdout)
    assert count and int(count.group(1)) >= 100, info.stdout  # > 1 s of the world at 100 fps
    counts = _bag_counts(bag)
    assert counts.get("/tracking/leaves", 0) > 0, counts
