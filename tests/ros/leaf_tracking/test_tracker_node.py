"""tracker_node and camera_node on a private ROS domain: topic mode (all supported encodings,
unsupported ones -> diagnostics; frames arrive raw and are parsed by image_cdr), file mode with
a dropped frame, camera_node -> tracker_node (both executors, camera preloading or not),
parameter errors."""

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from leaf_tracking.synthetic import leaf_scene, render_markers

ROOT = Path(__file__).resolve().parents[3]
LIB = ROOT / "ros_ws" / "install" / "leaf_tracking" / "lib" / "leaf_tracking"
pytestmark = pytest.mark.ros
SHAPE = (240, 320)
TRUTH = leaf_scene(0.0, origin_px=(60.0, 120.0), length_px=200.0)  # markers stand still
NAMES = (
    "natural_tip",
    "natural_center",
    "natural_base",
    "artificial_tip",
    "artificial_center",
    "artificial_base",
)


def frame(k, dtype=np.uint8, truth=TRUTH):
    return render_markers(
        SHAPE, truth, 4.0, "dark", 3.0, 1.0, 1.0, np.random.default_rng(k), dtype=dtype
    )


@pytest.fixture
def config(tmp_path):
    p = tmp_path / "markers.yaml"
    p.write_text(
        yaml.safe_dump(
            {
                "fps": 900.0,
                "markers": {n: [round(TRUTH[n][0]), round(TRUTH[n][1])] for n in NAMES},
                "calibration": {"mm_per_px": 0.1, "origin_px": [60.0, 120.0]},
            },
            sort_keys=False,
        )
    )
    return p


def collect(node, *topics):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    from leaf_interfaces.msg import TrackedLeaves, TrackedMarkers

    types = {
        "/tracking/markers": TrackedMarkers,
        "/tracking/leaves": TrackedLeaves,
        "/tracking/joint_states": JointState,
        "/diagnostics": DiagnosticArray,
    }
    got = {t: [] for t in topics}
    for t in topics:
        node.create_subscription(types[t], t, got[t].append, 1000)
    return got


def check_markers(msg, tol=0.2):
    """tol: 0.2 px, the accuracy requirement of issue 5 (a single frame: the error is well
    inside it for static markers at noise 3)."""
    assert [m.name for m in msg.markers] == list(NAMES)
    for m in msg.markers:
        assert m.valid and m.quality > 0.5
        assert abs(m.x_px - TRUTH[m.name][0]) < tol and abs(m.y_px - TRUTH[m.name][1]) < tol
        assert m.x_mm == pytest.approx((m.x_px - 60.0) * 0.1, abs=1e-9)


def image_msg(arr, encoding, bigendian=False):
    from sensor_msgs.msg import Image

    m = Image(
        height=arr.shape[0], width=arr.shape[1], encoding=encoding, is_bigendian=int(bigendian)
    )
    m.step = int(arr.strides[0])
    m.data = arr.tobytes()
    return m


def publish_until(node, pub, msg, pred, timeout):
    """Discovery is asynchronous (a match seen by one side may not be seen by the other yet):
    re-publish every 0.5 s until pred holds; every wait is bounded by timeout [s]."""
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pub.publish(msg)
        if node.spin_until(pred, 0.5):
            return True
    return pred()


def test_topic_mode_encodings_and_unsupported_diagnostic(rclpy_node, start_process, config):
    from sensor_msgs.msg import Image

    got = collect(
        rclpy_node,
        "/tracking/markers",
        "/tracking/leaves",
        "/tracking/joint_states",
        "/diagnostics",
    )
    debug = []
    rclpy_node.create_subscription(Image, "/tracking/debug_image", debug.append, 10)
    pub = rclpy_node.create_publisher(Image, "/camera/image_raw", 10)
    proc = start_process(
        [
            str(LIB / "tracker_node"),
            "--ros-args",
            "-p",
            f"config:={config}",
            "-p",
            "diagnostics_period_s:=0.2",
            "-p",
            "publish_debug_image:=true",
            "-p",
            "debug_every_n:=1",
            "-p",
            "joint_states_rate_hz:=900.0",  # the config's 900 fps: every frame
        ]
    )
    assert rclpy_node.spin_until(lambda: pub.get_subscription_count() > 0, 30), proc.output()
    g8 = frame(1)
    g16 = frame(2, np.uint16)
    msgs = [
        image_msg(g8, "mono8"),
        image_msg(np.dstack([g8] * 3), "rgb8"),
        image_msg(np.dstack([g8] * 3), "bgr8"),
        image_msg(g16, "mono16"),
        image_msg(g16.byteswap(), "mono16", bigendian=True),
    ]
    for m in msgs:
        n = len(got["/tracking/markers"])
        assert publish_until(
            rclpy_node, pub, m, lambda n=n: len(got["/tracking/markers"]) > n, 20
        ), f"{m.encoding}: no markers\n{proc.output()}"
        check_markers(got["/tracking/markers"][-1])
    js = got["/tracking/joint_states"][-1]
    assert list(js.name) == ["natural_leaf", "artificial_leaf"]
    t = TRUTH
    lam = np.arctan2(
        -(t["natural_tip"][1] - t["natural_base"][1]), t["natural_tip"][0] - t["natural_base"][0]
    )
    assert js.position[0] == pytest.approx(lam, abs=2e-3)  # 0.2 px over 160 px
    assert rclpy_node.spin_until(lambda: len(got["/tracking/leaves"]) >= 5, 5)
    assert rclpy_node.spin_until(lambda: len(debug) > 0, 5)
    assert debug[-1].encoding == "bgr8" and (debug[-1].height, debug[-1].width) == SHAPE
    lv = got["/tracking/leaves"][-1]
    assert lv.natural.valid and lv.separation_valid and lv.separation_m > 0

    # an unsupported encoding: a diagnostic naming it, and the node carries on
    def error_seen():
        return any(
            s.level == b"\x02" and "yuv422" in s.message
            for a in got["/diagnostics"]
            for s in a.status
        )

    bad = image_msg(np.zeros((8, 16), np.uint8), "yuv422")
    assert publish_until(rclpy_node, pub, bad, error_seen, 10), proc.output()
    n = len(got["/tracking/markers"])
    assert publish_until(
        rclpy_node, pub, image_msg(g8, "mono8"), lambda: len(got["/tracking/markers"]) > n, 10
    )
    assert proc.p.poll() is None


def test_file_mode_reports_dropped_frame(rclpy_node, start_process, config, tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in range(30):
        if k != 10:
            cv2.imwrite(str(folder / f"img{k:04d}.png"), frame(k))
    got = collect(rclpy_node, "/tracking/markers", "/tracking/joint_states", "/diagnostics")
    start_process(
        [
            str(LIB / "tracker_node"),
            "--ros-args",
            "-p",
            f"config:={config}",
            "-p",
            f"source:={folder}",
            "-p",
            "realtime:=true",
            "-p",
            "fps:=20.0",
            "-p",
            "wait_for_subscribers_s:=30.0",
            "-p",
            "joint_states_rate_hz:=4.0",  # at 20 fps: every 5th frame
        ]
    )
    # the node waits for our subscription before it reads the folder: no frame is missed
    assert rclpy_node.spin_until(
        lambda: any(m.frame_index == 29 for m in got["/tracking/markers"]), 40
    )
    by_index = {m.frame_index: m for m in got["/tracking/markers"]}
    assert 10 not in by_index and by_index[11].dropped_before == 1
    assert by_index[12].dropped_before == 0
    check_markers(by_index[29])
    stamps = [by_index[k].header.stamp for k in (28, 29)]
    dt = (stamps[1].sec - stamps[0].sec) + 1e-9 * (stamps[1].nanosec - stamps[0].nanosec)
    assert dt == pytest.approx(1 / 20.0, abs=1e-6)  # stamps at the true rate, not wall time
    assert rclpy_node.spin_until(
        lambda: any(
            kv.key == "dropped_frames" and kv.value == "1"
            for a in got["/diagnostics"]
            for s in a.status
            for kv in s.values
        ),
        10,
    )
    # joint_states_rate_hz:=4 at 20 fps: the joint states of frames 0, 5, ..., 25 only
    # (markers: all)
    index_of = {
        (m.header.stamp.sec, m.header.stamp.nanosec): m.frame_index
        for m in got["/tracking/markers"]
    }
    joints = [
        index_of[(j.header.stamp.sec, j.header.stamp.nanosec)]
        for j in got["/tracking/joint_states"]
    ]
    # (the first ones may precede discovery of this topic; frame 10 is the dropped one)
    assert joints[-3:] == [15, 20, 25] and set(joints) <= {0, 5, 15, 20, 25}


def test_file_sources_exit_when_done_or_loop(rclpy_node, start_process, config, tmp_path):
    """camera_node and a file-source tracker_node exit 0 once the source is done (they used to
    log 'finished' and spin forever); with loop:=true tracker_node goes on, stamps continuing."""
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in range(8):
        cv2.imwrite(str(folder / f"img{k:04d}.png"), frame(k))
    cam = start_process(
        [str(LIB / "camera_node"), "--ros-args", "-p", f"source:={folder}", "-p", "fps:=50.0"]
    )
    trk = start_process(
        [
            str(LIB / "tracker_node"),
            "--ros-args",
            "-p",
            f"config:={config}",
            "-p",
            f"source:={folder}",
            "-p",
            "fps:=50.0",
        ]
    )
    for proc in (cam, trk):
        try:
            proc.p.wait(120)  # start-up alone took 40-80 s at load 20-30
        except Exception:  # noqa: BLE001 - reported below with the output
            pass
        assert proc.p.returncode == 0, proc.output()
        assert "finished after 8 frames; exiting" in proc.output()
    got = collect(rclpy_node, "/tracking/markers")
    looping = start_process(
        [
            str(LIB / "tracker_node"),
            "--ros-args",
            "-p",
            f"config:={config}",
            "-p",
            f"source:={folder}",
            "-p",
            "fps:=50.0",
            "-p",
            "loop:=true",
            "-p",
            "wait_for_subscribers_s:=30.0",
        ]
    )
    assert rclpy_node.spin_until(lambda: len(got["/tracking/markers"]) >= 20, 120), (
        looping.output()
    )
    assert looping.p.poll() is None
    st = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got["/tracking/markers"]]
    assert all(b > a for a, b in zip(st, st[1:])), "stamps must go on across passes"


@pytest.mark.parametrize("executor, preload_mb", [("events", "0.0"), ("single_threaded", "50.0")])
def test_camera_node_feeds_tracker_node(
    rclpy_node, start_process, config, tmp_path, executor, preload_mb
):
    """Both executors of tracker_node; camera_node decoding while publishing and from memory
    (preload_mb)."""
    folder = tmp_path / "frames16"
    folder.mkdir()
    for k in range(20):
        cv2.imwrite(str(folder / f"f_{k:03d}.tif"), frame(k, np.uint16))
    got = collect(rclpy_node, "/tracking/markers")
    start_process(
        [
            str(LIB / "tracker_node"),
            "--ros-args",
            "-p",
            f"config:={config}",
            "-p",
            f"executor:={executor}",
        ]
    )
    cam = start_process(
        [
            str(LIB / "camera_node"),
            "--ros-args",
            "-p",
            f"source:={folder}",
            "-p",
            "fps:=100.0",
            "-p",
            "loop:=true",
            "-p",
            f"preload_mb:={preload_mb}",
        ]
    )
    assert rclpy_node.spin_until(lambda: len(got["/tracking/markers"]) >= 30, 40), cam.output()
    for m in got["/tracking/markers"][-5:]:
        check_markers(m)


@pytest.mark.parametrize(
    "exe, args, expect",
    [
        (
            "tracker_node",
            ["-p", "polarity:=purple", "-p", "markers:=['a=10,10']", "-p", "fps:=900.0"],
            "tracker_node: polarity='purple' is not allowed; one of dark, bright",
        ),
        ("tracker_node", ["-p", "markers:=['a=10,10']"], "true frame rate is unknown"),
        (
            "tracker_node",
            ["-p", "markers:=['a=10,10']", "-p", "fps:=900.0", "-p", "executor:=fast"],
            "tracker_node: executor='fast' is not allowed; one of events, single_threaded",
        ),
        (
            "tracker_node",
            ["-p", "markers:=['a=10,10']", "-p", "fps:=900.0", "-p", "min_snr:=0.3"],
            "min_snr=0.3 is outside 0.5..100",
        ),
        ("camera_node", [], "camera_node: set the parameter source"),
        (
            "camera_node",
            ["-p", "source:={folder}", "-p", "preload_mb:=0.1"],
            "holds more than preload_mb=0.1 MB",
        ),
    ],
)
def test_bad_parameters_stop_with_a_clear_error(start_process, tmp_path, exe, args, expect):
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in range(3):  # 3 x 76.8 kB of 8-bit frames
        cv2.imwrite(str(folder / f"f_{k:03d}.png"), frame(k))
    args = [a.format(folder=folder) for a in args]
    proc = start_process([str(LIB / exe), "--ros-args", *args])
    try:
        proc.p.wait(30)
    except Exception:  # noqa: BLE001 - reported below with the output
        pass
    assert proc.p.returncode == 2, proc.output()
    assert expect in proc.output()
    assert "Traceback" not in proc.output()
