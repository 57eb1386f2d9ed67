"""leaf_sim.ros_convert: the batch serialiser (templates filled by numpy) gives, after rclpy's own
deserialisation, exactly the messages state_msgs() builds field by field; blocks and events."""

import math

import numpy as np
import pytest

pytestmark = pytest.mark.ros


def _fields(msg, prefix=""):
    out = {}
    for name in msg.get_fields_and_field_types():
        v = getattr(msg, name)
        if hasattr(v, "get_fields_and_field_types"):
            out.update(_fields(v, f"{prefix}{name}."))
        else:
            out[prefix + name] = list(v) if not isinstance(v, (str, int, float, bool)) else v
    return out


def _same(a, b):
    fa, fb = _fields(a), _fields(b)
    assert fa.keys() == fb.keys()
    for k in fa:
        x, y = fa[k], fb[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert x == y, (k, x, y)


@pytest.mark.parametrize("frame", ["leaf_pair", "a_much_longer_frame_id_x"])
def test_serialised_batch_equals_the_built_messages(frame):
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState

    from leaf_interfaces.msg import HybridState
    from leaf_sim.live import LiveSim
    from leaf_sim.params import load_pair
    from leaf_sim.ros_convert import StateSerializer, state_msgs

    # a flipping run: valid rows, then invalid ones with their reason (two templates)
    pair = load_pair(overrides={"mu": 0.6, "kappa": 0.6, "wind.speed_mps": 8.0})
    cols, _ = LiveSim(pair, 200.0).due_columns(1.5)
    samples, _ = LiveSim(pair, 200.0).due(1.5)
    assert cols["valid"].any() and not cols["valid"].all(), "precondition: both kinds"
    t0 = 1_700_000_000_123_456_789
    js_raw, hs_raw = StateSerializer(serialize_message).serialize(cols, t0, frame, pair)
    assert len(js_raw) == len(hs_raw) == len(samples)
    for raw_js, raw_hs, s in zip(js_raw, hs_raw, samples):
        js, hs = state_msgs(s, t0, frame, pair, {})
        _same(deserialize_message(raw_hs, HybridState), hs)
        _same(deserialize_message(raw_js, JointState), js)


def test_joint_states_of_chosen_rows_only():
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState

    from leaf_sim.live import LiveSim
    from leaf_sim.params import load_pair
    from leaf_sim.ros_convert import StateSerializer, state_msgs

    pair = load_pair(overrides={"mu": 0.6, "kappa": 0.6, "wind.speed_mps": 8.0})
    cols, _ = LiveSim(pair, 200.0).due_columns(1.5)  # valid rows, then invalid ones
    samples, _ = LiveSim(pair, 200.0).due(1.5)
    rows = np.arange(3, len(samples), 7)
    ser = StateSerializer(serialize_message)
    js_raw, hs_raw = ser.serialize(cols, 5, "leaf_pair", pair, rows)
    assert len(hs_raw) == len(samples) and len(js_raw) == rows.size
    for raw, k in zip(js_raw, rows):
        _same(
            deserialize_message(raw, JointState),
            state_msgs(samples[k], 5, "leaf_pair", pair, {})[0],
        )
    assert ser.serialize(cols, 5, "leaf_pair", pair, np.zeros(0, int))[0] == []


def test_states_of_chosen_rows_only():
    """state_rate_hz: the HybridStates of hs_rows, valid ones and invalid ones (their reason),
    are those of the whole batch."""
    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_sim.live import LiveSim
    from leaf_sim.params import load_pair
    from leaf_sim.ros_convert import StateSerializer, state_msgs

    pair = load_pair(overrides={"mu": 0.6, "kappa": 0.6, "wind.speed_mps": 8.0})
    cols, _ = LiveSim(pair, 200.0).due_columns(1.5)  # valid rows, then invalid ones
    samples, _ = LiveSim(pair, 200.0).due(1.5)
    rows = np.arange(2, len(samples), 5)
    assert cols["valid"][rows].any() and not cols["valid"][rows].all(), "precondition"
    ser = StateSerializer(serialize_message)
    js_raw, hs_raw = ser.serialize(cols, 5, "leaf_pair", pair, np.zeros(0, int), rows)
    assert js_raw == [] and len(hs_raw) == rows.size
    for raw, k in zip(hs_raw, rows):
        _same(
            deserialize_message(raw, HybridState),
            state_msgs(samples[k], 5, "leaf_pair", pair, {})[1],
        )


def test_serialised_flexible_batch_carries_the_lamina_shapes():
    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_sim.live import LiveSim
    from leaf_sim.params import load_pair
    from leaf_sim.ros_convert import StateSerializer, state_msgs

    over = {"lamina_model": "flexible", "lamina_segments": 4, "mu": 0.6, "wind.speed_mps": 8.0}
    pair = load_pair(overrides=over)
    sim = LiveSim(pair, 200.0)
    cols, _ = sim.due_columns(0.3)
    samples, _ = LiveSim(pair, 200.0).due(0.3)
    ser = StateSerializer(serialize_message)
    _, hs_raw = ser.serialize(cols, 0, "leaf_pair", pair)
    for raw, s in zip(hs_raw, samples):
        got = deserialize_message(raw, HybridState)
        _same(got, state_msgs(s, 0, "leaf_pair", pair, {})[1])
        assert len(got.artificial.lamina_x_m) == len(got.natural.lamina_y_m) == 6
    np.testing.assert_array_equal(
        deserialize_message(hs_raw[-1], HybridState).artificial.lamina_y_m,
        cols["lamina_shape"][-1, 1, :, 1],
    )
    # a rigid batch after a flexible one (another template): empty shapes again
    rigid = load_pair()
    cols_r, _ = LiveSim(rigid, 200.0).due_columns(0.02)
    _, raw_r = ser.serialize(cols_r, 0, "leaf_pair", rigid)
    assert list(deserialize_message(raw_r[0], HybridState).natural.lamina_x_m) == []


def test_event_location_of_a_flexible_event():
    from leaf_interfaces.msg import ContactEvent
    from leaf_sim.flex_live import LocatedEvent
    from leaf_sim.ros_convert import event_msg
    from leaf_sim.solver import ContactEventData

    ev = LocatedEvent(0.5, "impact", math.nan, math.nan, location="tip", position_along_m=0.105)
    m = event_msg(ev, 0, "f", 1)
    assert m.location == ContactEvent.LOCATION_TIP and m.position_along_m == 0.105
    m = event_msg(ContactEventData(0.5, "impact", 1.0, 0.06), 0, "f", 1)  # rigid: unknown
    assert m.location == ContactEvent.LOCATION_UNKNOWN and math.isnan(m.position_along_m)


def test_sample_blocks_and_event_figures():
    from leaf_common.teng import TengParams
    from leaf_interfaces.msg import ContactEvent
    from leaf_sim.electrical import EventFigures, PredictedTeng
    from leaf_sim.ros_convert import event_msg, sample_blocks
    from leaf_sim.solver import ContactEventData

    teng = PredictedTeng(TengParams())
    t = np.arange(10) * 2e-3
    block = teng.feed(t, np.full(10, 3e-3))
    msgs = sample_blocks(block, 0, "f", 40, 2e-3)
    assert [(m.quantity, m.unit) for m in msgs] == [
        ("charge", "C"),
        ("voltage", "V"),
        ("current", "A"),
    ]
    assert all(m.first_index == 40 and m.sample_period_s == 2e-3 for m in msgs)
    np.testing.assert_allclose(msgs[0].values, block.charge_c)
    ev = ContactEventData(0.5, "impact", 1.0, 0.06, valid=False)
    m = event_msg(ev, 0, "f", 3, EventFigures(8e-10, 2e-9, 1e-6), 1e7)
    assert m.kind == ContactEvent.IMPACT and not m.valid
    assert (m.charge_c, m.energy_j, m.peak_value, m.peak_unit, m.load_ohm) == (
        8e-10,
        2e-9,
        1e-6,
        "A",
        1e7,
    )
    assert math.isnan(event_msg(ev, 0, "f", 4).charge_c)
