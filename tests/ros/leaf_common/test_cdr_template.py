"""leaf_common.cdr_template: a message filled by byte offset deserializes (rclpy's own
deserialization) to the values given, for every field kind; a field whose sentinel is not found
exactly once is refused."""

import math

import numpy as np
import pytest

pytestmark = pytest.mark.ros


def _marker_template(names):
    from rclpy.serialization import serialize_message

    from leaf_common.cdr_template import CdrTemplate
    from leaf_interfaces.msg import Marker, TrackedMarkers

    msg = TrackedMarkers(markers=[Marker(name=n) for n in names])
    msg.header.frame_id = "camera"
    n = len(names)
    floats = [f"markers.{i}.{f}" for f in ("x_px", "y_px", "x_mm", "y_mm") for i in range(n)]
    return CdrTemplate(
        serialize_message,
        msg,
        floats,
        [f"markers.{i}.valid" for i in range(n)],
        f4=[f"markers.{i}.quality" for i in range(n)],
        u4=["dropped_before"],
        u8=["frame_index"],
    )


def test_one_message_of_every_field_kind_round_trips():
    from rclpy.serialization import deserialize_message

    from leaf_interfaces.msg import TrackedMarkers

    names = ["tip", "a_longer_marker_name", "c"]  # names of different lengths: padding moves
    tpl = _marker_template(names)
    rng = np.random.default_rng(1)
    for k in range(5):
        xy = rng.uniform(-1e3, 1e3, size=(4, 3))
        xy[2, 1] = math.nan  # an uncalibrated / invalid value passes as NaN
        quality = rng.uniform(0, 1, 3).astype(np.float32)
        valid = rng.integers(0, 2, 3).astype(bool)
        sec, nsec, frame, dropped = 1_700_000_000 + k, 999_999_999 - k, 2**40 + k, 7 * k
        raw = tpl.one(sec, nsec, xy.reshape(-1), valid, quality, [dropped], [frame])
        got = deserialize_message(raw, TrackedMarkers)
        assert (got.header.stamp.sec, got.header.stamp.nanosec) == (sec, nsec)
        assert got.header.frame_id == "camera"
        assert (got.frame_index, got.dropped_before) == (frame, dropped)
        assert [m.name for m in got.markers] == names
        for i, m in enumerate(got.markers):
            vals = [m.x_px, m.y_px, m.x_mm, m.y_mm]
            for v, want in zip(vals, xy[:, i]):
                assert (math.isnan(v) and math.isnan(want)) or v == want
            assert m.quality == float(quality[i]) and m.valid == bool(valid[i])


def test_a_field_not_found_exactly_once_is_refused():
    from rclpy.serialization import serialize_message

    from leaf_common.cdr_template import CdrTemplate
    from leaf_interfaces.msg import HybridState

    # a path given twice: its first sentinel is overwritten by the second, so it is not found
    with pytest.raises(ValueError, match="t_model_s not found exactly once"):
        CdrTemplate(serialize_message, HybridState(), ("t_model_s", "t_model_s"), ())
