"""leaf_sim.state_rate: the grid samples sim_node publishes at state_rate_hz."""

import numpy as np
import pytest

from leaf_sim.errors import ModelError
from leaf_sim.state_rate import StatePicker


def _picked(picker, t, tick=10):
    """Fed in ticks of `tick` samples as sim_node does; the times taken."""
    out = []
    for a in range(0, t.size, tick):
        rows = picker.rows(t[a : a + tick])
        out += list(t[a : a + tick] if rows is None else t[a : a + tick][rows])
    return np.array(out)


@pytest.mark.parametrize("rate", [0.0, 500.0, 2000.0])
def test_zero_or_the_grid_rate_or_above_is_every_sample(rate):
    t = np.arange(100) / 500
    assert StatePicker(rate, 500.0).rows(t) is None


@pytest.mark.parametrize("rate, every", [(100.0, 5), (250.0, 2), (50.0, 10), (125.0, 4)])
def test_a_divisor_of_the_grid_rate_is_every_kth_sample_from_the_first(rate, every):
    t = np.arange(1000) / 500  # model time from the start/reset, 2 ms grid
    got = _picked(StatePicker(rate, 500.0), t, tick=7)  # batches not aligned to `every`
    np.testing.assert_array_equal(got, t[::every])


def test_other_rates_take_the_first_sample_at_or_after_each_mark():
    t = np.arange(3000) / 500
    got = _picked(StatePicker(300.0, 500.0), t)
    marks = np.arange(got.size) * round(1e9 / 300)  # integer ns, as the camera's period
    t_ns = np.rint(got * 1e9).astype(np.int64)
    assert np.all(t_ns >= marks) and np.all(t_ns - marks < 2_000_000)  # within one grid step
    assert got.size == pytest.approx(3000 / 500 * 300, abs=1)


def test_the_samples_taken_are_all_taken_again():
    """What makes the camera render the same frames from the fewer states: the rule, applied
    to what it took, takes all of it (it only changes state on the samples it takes)."""
    t = np.arange(5000) / 500
    for rate in (70.0, 100.0, 250.0, 300.0, 400.0):
        first = _picked(StatePicker(rate, 500.0), t)
        np.testing.assert_array_equal(_picked(StatePicker(rate, 500.0), first, tick=3), first)


def test_a_gap_restarts_the_marks_and_reset_starts_again():
    p = StatePicker(100.0, 500.0)
    t = np.array([0.0, 0.002, 0.010, 0.040, 0.042, 0.050])  # states lost between 10 and 40 ms
    np.testing.assert_array_equal(p.rows(t), [0, 2, 3, 5])
    p.reset()
    np.testing.assert_array_equal(p.rows(np.array([0.0, 0.004, 0.010])), [0, 2])
    p.set_rates(0.0, 500.0)
    assert p.rows(t) is None


def test_bad_rate_is_a_model_error():
    with pytest.raises(ModelError, match="state_rate_hz"):
        StatePicker(float("nan"), 500.0)
