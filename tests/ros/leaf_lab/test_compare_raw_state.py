"""compare/raw_state.py: the fields read from a HybridState's CDR bytes equal rclpy's
deserialization of the same bytes, on the states leaf_sim really publishes (a flipping rigid run
with invalid states and their reason, a flexible run with lamina shapes) and on messages built
to move every later field's alignment (frame ids of all lengths mod 8, arrays of 0-5 points)."""

import functools
import math

import numpy as np
import pytest

pytestmark = pytest.mark.ros


def _same(a, b):
    assert len(a) == len(b)
    for name, x, y in zip(a._fields, a, b):
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), name
        else:
            assert x == y and type(x) is type(y), (name, x, y)


@functools.cache
def _sim_states() -> tuple[bytes, ...]:
    from rclpy.serialization import serialize_message

    from leaf_sim.live import LiveSim
    from leaf_sim.params import load_pair
    from leaf_sim.ros_convert import StateSerializer

    ser = StateSerializer(serialize_message)
    flip = load_pair(overrides={"mu": 0.6, "kappa": 0.6, "wind.speed_mps": 8.0})
    cols, _ = LiveSim(flip, 200.0).due_columns(1.5)
    assert cols["valid"].any() and not cols["valid"].all(), "precondition: invalid states too"
    raws = ser.serialize(cols, 1_700_000_000_123_456_789, "leaf_pair", flip)[1]
    over = {"lamina_model": "flexible", "lamina_segments": 4, "mu": 0.6, "wind.speed_mps": 8.0}
    flex = load_pair(overrides=over)
    cols, _ = LiveSim(flex, 200.0).due_columns(0.3)
    raws += ser.serialize(cols, 5, "model_frame_7", flex)[1]
    return tuple(raws)


def _built_states():
    from rclpy.serialization import serialize_message

    from leaf_interfaces.msg import HybridState

    rng = np.random.default_rng(4)
    out = []
    for k in range(24):
        m = HybridState()
        m.header.stamp.sec, m.header.stamp.nanosec = int(rng.integers(0, 2**31)), 999_999_999
        m.header.frame_id = "f" * (k % 9)
        m.t_model_s = float(rng.normal())
        for leaf in (m.natural, m.artificial):
            for name in ("phi_rad", "theta_e_rad", "y_c_m", "gamma_rad", "drag_n"):
                setattr(leaf, name, float(rng.normal()))
            leaf.lamina_x_m = rng.normal(size=k % 6).tolist()
            leaf.lamina_y_m = rng.normal(size=(k + 3) % 6).tolist()
        m.gap_m = float("nan") if k == 5 else float(rng.normal())
        m.in_contact, m.valid = bool(k % 2), bool(k % 3)
        m.invalid_reason = "" if m.valid else "beam table extrapolated"[: k % 23]
        out.append(serialize_message(m))
    return out


def test_raw_fields_equal_the_deserialized_message():
    from rclpy.serialization import deserialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_lab.compare.raw_state import fields_of, read_hybrid_state

    raws = list(_sim_states()) + _built_states()
    flexible = invalid = 0
    for raw in raws:
        msg = deserialize_message(raw, HybridState)
        flexible += len(msg.artificial.lamina_x_m) > 0
        invalid += not msg.valid
        _same(read_hybrid_state(raw), fields_of(msg))
    assert flexible > 20 and invalid > 20  # both kinds were read


def test_raw_and_deserialized_ingest_give_identical_samples():
    from rclpy.serialization import deserialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_lab.compare import ingest
    from leaf_lab.compare.data import CompareData

    raws = _sim_states()[:300]
    a, b = CompareData(), CompareData()
    for raw in raws:
        ingest.add_model_raw(a, raw)
        ingest.add_model_state(b, deserialize_message(raw, HybridState))
    ra, rb = a.model.all(), b.model.all()
    assert len(ra["t"]) == len(raws)
    for col in ra:
        np.testing.assert_array_equal(ra[col], rb[col])
    assert a.model_invalid_states == b.model_invalid_states > 0
    assert (a.run_start_s, a.model_frame) == (b.run_start_s, b.model_frame)


def test_truncated_or_big_endian_bytes_are_one_clear_error():
    from leaf_lab.compare.errors import CompareError
    from leaf_lab.compare.raw_state import read_hybrid_state

    raw = _built_states()[7]
    with pytest.raises(CompareError, match="truncated"):
        read_hybrid_state(raw[: len(raw) - 9])
    with pytest.raises(CompareError, match="not little-endian CDR"):
        read_hybrid_state(b"\x00\x00" + raw[2:])


def _built_leaves():
    """TrackedLeaves as rclpy serializes them: frame ids of every length mod 8 (each later
    field's alignment moves), valid and invalid poses, NaN values, large frame indices."""
    from rclpy.serialization import serialize_message

    from leaf_interfaces.msg import TrackedLeaves

    rng = np.random.default_rng(9)
    out = []
    for k in range(32):
        m = TrackedLeaves()
        m.header.stamp.sec, m.header.stamp.nanosec = int(rng.integers(0, 2**31)), k * 31_250_000
        m.header.frame_id = "camera_optical"[: k % 9]
        m.frame_index = int(rng.integers(0, 2**63))
        for j, pose in enumerate((m.natural, m.artificial)):
            pose.valid = bool((k >> j) & 1)
            for name in ("lamina_angle_rad", "chord_angle_rad", "x_c_m", "y_c_m", "deflection_m"):
                setattr(pose, name, float("nan") if k == 6 else float(rng.normal()))
        m.separation_m, m.separation_valid = float(rng.normal()), bool(k % 3)
        out.append(serialize_message(m))
    return out


def test_raw_tracked_leaves_equal_the_deserialized_message():
    from rclpy.serialization import deserialize_message

    from leaf_interfaces.msg import TrackedLeaves
    from leaf_lab.compare import ingest
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.data import CompareData
    from leaf_lab.compare.raw_state import read_tracked_leaves

    a, b = CompareData(), CompareData()
    for gap_source in ("pose", "separation"):
        cfg = CompareConfig(gap_source=gap_source)
        for raw in _built_leaves():
            msg = deserialize_message(raw, TrackedLeaves)
            f = read_tracked_leaves(raw)
            assert f.stamp_ns == msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            assert (f.frame_index, f.separation_valid) == (msg.frame_index, msg.separation_valid)
            assert f.separation_m == msg.separation_m
            for got, pose in ((f.natural, msg.natural), (f.artificial, msg.artificial)):
                for name in got._fields:
                    x, y = getattr(got, name), getattr(pose, name)
                    assert x == y or (math.isnan(x) and math.isnan(y)), name
            ingest.add_tracked_leaves_raw(a, raw, cfg)
            ingest.add_tracked_leaves(b, msg, cfg)
    ra, rb = a.measured.all(), b.measured.all()
    assert len(ra["t"]) == 64
    for col in ra:
        np.testing.assert_array_equal(ra[col], rb[col])


def test_truncated_tracked_leaves_are_one_clear_error():
    from leaf_lab.compare.errors import CompareError
    from leaf_lab.compare.raw_state import read_tracked_leaves

    raw = _built_leaves()[5]
    with pytest.raises(CompareError, match="truncated"):
        read_tracked_leaves(raw[: len(raw) - 1])
    with pytest.raises(CompareError, match="not little-endian CDR"):
        read_tracked_leaves(b"\x00\x00" + raw[2:])
