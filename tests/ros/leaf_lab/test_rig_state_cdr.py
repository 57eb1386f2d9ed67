"""The virtual camera's reader of HybridState bytes gives what rclpy's deserialization gives for
the fields it draws: frame ids of every length modulo 8, rigid and flexible laminae, and one
clear error for bytes that are not a state."""

import numpy as np
import pytest

from leaf_lab.rig.errors import RigError

pytestmark = pytest.mark.ros


def _state(frame_id, n_points, k):
    from leaf_interfaces.msg import HybridState

    rng = np.random.default_rng(k)
    m = HybridState(t_model_s=float(rng.uniform(0, 100)), gap_m=0.01, invalid_reason="x" * k)
    m.header.stamp.sec, m.header.stamp.nanosec = 1_765_000_000 + k, 999_999_999 - k
    m.header.frame_id = frame_id
    for leaf in (m.natural, m.artificial):
        leaf.phi_rad, leaf.phi_dot_rad_s, leaf.theta_e_rad = rng.normal(size=3)
        leaf.y_c_m, leaf.torque_aero_nm = rng.normal(size=2)
        leaf.lamina_x_m = rng.normal(size=n_points).tolist()
        leaf.lamina_y_m = rng.normal(size=n_points).tolist()
    return m


@pytest.mark.parametrize("n_points", [0, 1, 5])
def test_fields_equal_rclpy_deserialization(n_points):
    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_lab.rig.state_cdr import read_camera_state

    for k, frame_id in enumerate(["", "w", "world", "abcdefg", "abcdefgh", "virtual_world_9"]):
        raw = serialize_message(_state(frame_id, n_points, k))
        ref = deserialize_message(raw, HybridState)
        got = read_camera_state(raw)
        assert got.stamp_ns == ref.header.stamp.sec * 10**9 + ref.header.stamp.nanosec
        assert got.t_model_s == ref.t_model_s
        for leaf in ("natural", "artificial"):
            pose, want = getattr(got, leaf), getattr(ref, leaf)
            assert (pose.phi_rad, pose.theta_e_rad) == (want.phi_rad, want.theta_e_rad)
            assert list(pose.lamina_x_m) == list(want.lamina_x_m)
            assert list(pose.lamina_y_m) == list(want.lamina_y_m)


def test_bytes_that_are_not_a_state_are_one_clear_error():
    from rclpy.serialization import serialize_message

    from leaf_lab.rig.state_cdr import read_camera_state

    raw = serialize_message(_state("world", 5, 1))
    with pytest.raises(RigError, match=r"world state of 60 bytes is truncated"):
        read_camera_state(raw[:60])
    with pytest.raises(RigError, match="not little-endian CDR"):
        read_camera_state(b"\x00\x00" + raw[2:])
    with pytest.raises(RigError, match="not little-endian CDR"):
        read_camera_state(b"")
