"""leaf_sim.sample_buffer: ticks' rows gathered into blocks of at least block_s, none lost."""

import numpy as np
import pytest

from leaf_sim.sample_buffer import SampleBuffer

PERIOD = 0.002  # 500 Hz


def _tick(k, n=10):
    t = (np.arange(n) + k * n + 1) * PERIOD
    return t, {"q": t * 2.0, "gap": -t}


def test_rows_are_held_until_they_span_the_block_then_handed_out_in_order():
    buf = SampleBuffer(0.05)  # 25 rows at 500 Hz: the third 10-row tick completes a block
    out = []
    for k in range(9):
        buf.add(*_tick(k))
        got = buf.take(PERIOD)
        out.append(None if got is None else got[0].size)
    assert out == [None, None, 30, None, None, 30, None, None, 30]
    assert len(buf) == 0


def test_force_hands_out_what_is_held_and_the_samples_are_the_same():
    buf = SampleBuffer(0.1)
    ts, qs = [], []
    for k in range(7):
        buf.add(*_tick(k))
        for got in (buf.take(PERIOD), buf.take(PERIOD, force=k == 6)):
            if got is not None:
                ts.append(got[0])
                qs.append(got[1]["q"])
                np.testing.assert_array_equal(got[1]["gap"], -got[0])
    assert [t.size for t in ts] == [50, 20]
    t = np.concatenate(ts)
    np.testing.assert_array_equal(t, (np.arange(70) + 1) * PERIOD)
    np.testing.assert_array_equal(np.concatenate(qs), 2.0 * t)
    assert buf.take(PERIOD, force=True) is None  # nothing held


def test_zero_block_is_every_tick_and_bad_input_is_refused():
    buf = SampleBuffer(0.0)
    buf.add(*_tick(0, n=3))
    assert buf.take(PERIOD)[0].size == 3
    with pytest.raises(ValueError, match="block_s=-1"):
        SampleBuffer(-1)
    with pytest.raises(ValueError, match="column 'q': 2 values for 3 times"):
        buf.add(np.zeros(3), {"q": np.zeros(2)})
    buf.add(np.zeros(1), {"q": np.zeros(1)})
    with pytest.raises(ValueError, match="differ"):
        buf.add(np.zeros(1), {"v": np.zeros(1)})
