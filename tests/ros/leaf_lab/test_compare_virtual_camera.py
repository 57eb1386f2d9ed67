"""virtual_camera on a private domain: world states in, mono8 frames at the world's fps out,
stamped with the state time, markers where the geometry says (on the bent lamina when the state
carries one), calibration YAML written."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.ros
EXE = "ros_ws/install/leaf_lab/lib/leaf_lab/virtual_camera"


def test_virtual_camera_renders_world_states(rclpy_node, start_process, tmp_path):
    from sensor_msgs.msg import Image

    from leaf_interfaces.msg import HybridState
    from leaf_lab.rig.camera_render import Calibration, CameraRenderer, LeafPose, RenderSettings

    cal_file = tmp_path / "camera.yaml"
    proc = start_process(
        [
            EXE,
            "--ros-args",
            "-p",
            "fps:=50.0",
            "-p",
            "noise_std:=0.0",
            "-p",
            "width:=320",
            "-p",
            "height:=240",
            "-p",
            "mm_per_px:=0.5",
            "-p",
            "origin_u_px:=20.0",
            "-p",
            "origin_v_px:=80.0",
            "-p",
            f"calibration_file:={cal_file}",
        ]
    )
    pub = rclpy_node.create_publisher(HybridState, "/rig/world/state", 100)
    frames: list = []
    rclpy_node.create_subscription(Image, "/camera/image_raw", frames.append, 100)
    assert rclpy_node.spin_until(
        lambda: (
            pub.get_subscription_count() > 0
            and rclpy_node.count_publishers("/camera/image_raw") > 0
        ),
        30.0,
    ), proc.output()
    # warm-up states (earlier world time) until a frame arrives: the camera then sees this
    # subscriber and its subscription is matched both ways (on a loaded machine the first
    # test states went into frames nobody yet received, and 24 of 25 arrived)
    warm, t_warm = HybridState(), 5.0
    warm.artificial.phi_rad, warm.natural.phi_rad = -0.2, -0.4

    def warm_up() -> bool:
        nonlocal t_warm
        t_warm += 0.005
        warm.header.stamp.sec, warm.header.stamp.nanosec = divmod(
            round(t_warm * 1e9), 1_000_000_000
        )
        pub.publish(warm)
        return len(frames) > 0

    assert rclpy_node.spin_until(warm_up, 30.0), proc.output()
    rclpy_node.spin_until(lambda: False, 0.3)  # the warm-up's last frames
    frames.clear()
    states = []
    for k in range(100):  # 0.5 s of world at 200 Hz -> 25 frames at 50 fps
        t = 10.0 + k * 0.005
        m = HybridState()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(round(t * 1e9), 1_000_000_000)
        m.artificial.phi_rad, m.artificial.theta_e_rad = -0.2, -0.3 + 0.2 * math.sin(6 * t)
        m.natural.phi_rad, m.natural.theta_e_rad = -0.4, -0.5
        if k >= 50:  # a flexible natural lamina from P, bent down along its 130 mm
            px, py = 0.005 * math.cos(-0.4), 0.005 * math.sin(-0.4)
            a = -0.5 - 0.4 * np.linspace(0.0, 1.0, 6) ** 2
            seg = 0.130 / 5
            m.natural.lamina_x_m = (
                px + seg * np.concatenate(([0], np.cumsum(np.cos(a[:5]))))
            ).tolist()
            m.natural.lamina_y_m = (
                py + seg * np.concatenate(([0], np.cumsum(np.sin(a[:5]))))
            ).tolist()
        states.append(m)
        pub.publish(m)
        rclpy_node.spin_until(lambda: False, 0.005)

    def of_the_test() -> list:  # a late warm-up frame is not one of them
        return [x for x in frames if x.header.stamp.sec >= 10]

    assert rclpy_node.spin_until(lambda: len(of_the_test()) >= 25, 20.0), (
        len(of_the_test()),
        proc.output(),
    )
    frames[:] = of_the_test()
    assert len(frames) == 25
    f = frames[3]
    assert (f.encoding, f.width, f.height, f.step, len(f.data)) == (
        "mono8",
        320,
        240,
        320,
        320 * 240,
    )
    stamps = [x.header.stamp.sec + 1e-9 * x.header.stamp.nanosec for x in frames]
    assert np.allclose(np.diff(stamps), 0.02, atol=1e-6)  # world-time fps, stamps = state times
    st = next(s for s in states if s.header.stamp == f.header.stamp)
    img = np.frombuffer(bytes(f.data), np.uint8).reshape(240, 320)
    r = CameraRenderer(Calibration(0.5, 20.0, 80.0), RenderSettings(width=320, height=240))
    angles = {
        "natural": (-0.4, -0.5),
        "artificial": (st.artificial.phi_rad, st.artificial.theta_e_rad),
    }
    for name in ("artificial_tip", "natural_center"):
        u, v = r.markers_px(angles)[name]
        assert img[int(round(v)), int(round(u))] > 180, name  # a marker is at that pixel
    bent = next(s for s in states if s.header.stamp == frames[20].header.stamp)
    img = np.frombuffer(bytes(frames[20].data), np.uint8).reshape(240, 320)
    poses = {leaf: LeafPose.of(getattr(bent, leaf), leaf) for leaf in ("natural", "artificial")}
    u, v = r.markers_px(poses)["natural_tip"]
    assert img[int(round(v)), int(round(u))] > 180  # the marker is on the bent lamina's tip
    u, v = r.markers_px({**poses, "natural": (-0.4, -0.5)})["natural_tip"]
    assert img[int(round(v)), int(round(u))] < 120  # not where a rigid lamina would have it
    doc = yaml.safe_load(cal_file.read_text())
    assert doc["calibration"] == {"mm_per_px": 0.5, "origin_px": [20.0, 80.0]}
    assert len(doc["markers"]) == 6 and doc["fps"] == 50.0


def test_start_sequence_resets_world_and_starts_on_the_configured_state(
    rclpy_node, start_process, tmp_path
):
    """reset -> tracker config from s0 -> wait for the tracker's subscription -> reset -> frames
    from s0 on, so the tracker's initial marker pixels match its first frame."""
    from sensor_msgs.msg import Image
    from std_srvs.srv import Trigger

    from leaf_interfaces.msg import HybridState
    from leaf_lab.rig.camera_render import (
        DEFAULT_GEOMETRY,
        CameraRenderer,
        RenderSettings,
        reach_view,
    )

    world = {"t_model": 5.0, "resets": 0}

    def reset(_req, resp):
        world["t_model"], world["resets"] = 0.0, world["resets"] + 1
        resp.success = True
        return resp

    rclpy_node.create_service(Trigger, "/fakeworld/reset", reset)
    pub = rclpy_node.create_publisher(HybridState, "/rig/world/state", 100)
    cal_file = tmp_path / "tracker.yaml"
    proc = start_process(
        [
            EXE,
            "--ros-args",
            "-p",
            "fps:=100.0",
            "-p",
            "noise_std:=0.0",
            "-p",
            "reset_services:=[/fakeworld/reset]",
            "-p",
            f"start_when_subscribed_by:={rclpy_node.get_name()}",
            "-p",
            f"start_after_subscribers:=[{rclpy_node.get_name()}@/lab/extra]",
            "-p",
            f"calibration_file:={cal_file}",
        ]
    )
    stamp = {"t": 100.0}
    sent: dict[int, float] = {}  # stamp ns -> t_model of the state

    def step(n=10):
        for _ in range(n):
            m = HybridState(t_model_s=world["t_model"])
            ns = round(stamp["t"] * 1e9)
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            m.artificial.phi_rad, m.artificial.theta_e_rad = -0.2, -0.3 + 0.5 * world["t_model"]
            m.natural.phi_rad, m.natural.theta_e_rad = -0.4, -0.5
            sent[ns] = world["t_model"]
            pub.publish(m)
            world["t_model"] += 0.005
            stamp["t"] += 0.005
        rclpy_node.spin_until(lambda: False, 0.02)
        return False

    assert rclpy_node.spin_until(lambda: step() or cal_file.exists(), 40.0), proc.output()
    assert world["resets"] == 1
    doc = yaml.safe_load(cal_file.read_text())
    # the defaults: 560 x 560, the view from the leaves' reach
    r = CameraRenderer(reach_view(DEFAULT_GEOMETRY, 560, 560), RenderSettings(560, 560))
    s0 = {"natural": (-0.4, -0.5), "artificial": (-0.2, -0.3)}  # theta at t_model = 0
    for name, (u, v) in r.markers_px(s0).items():
        assert doc["markers"][name] == pytest.approx([u, v], abs=0.01), name
    for _ in range(20):  # frames are held back until the tracker subscribes
        step()
    frames: list = []
    rclpy_node.create_subscription(Image, "/camera/image_raw", frames.append, 100)
    # ... and until every start_after_subscribers entry is subscribed as well
    rclpy_node.spin_until(lambda: step() or bool(frames), 1.5)
    assert not frames and world["resets"] == 1
    from std_msgs.msg import String

    rclpy_node.create_subscription(String, "/lab/extra", lambda _m: None, 10)
    assert rclpy_node.spin_until(lambda: step() or len(frames) >= 3, 40.0), proc.output()
    assert world["resets"] == 2
    first = frames[0].header.stamp
    assert sent[first.sec * 1_000_000_000 + first.nanosec] <= 0.05  # s0 again
