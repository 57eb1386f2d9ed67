"""ClockMap on synthetic bounds: a drifting instrument clock seen through a busy host."""

import json
from pathlib import Path

import numpy as np
import pytest

from leaf_electrometer.clock_map import ClockMap


def test_offset_and_drift_from_lower_bounds_under_load():
    rng = np.random.default_rng(5)
    offset, drift = 1234.5678, -90e-6  # host = tau + offset + drift * tau
    cm = ClockMap()
    truth = lambda tau: tau + offset + drift * tau  # noqa: E731
    for _ in range(24):  # anchors at connect: sends late by 0-3 ms
        tau = rng.uniform(0.0, 0.1)
        cm.add(
            tau, truth(tau) - rng.exponential(3e-4) - rng.uniform(0, 3e-3) * (rng.random() < 0.7)
        )
    # drift probes every 10 ms for 120 s: slack of the 2 ms reading grid, a constant 0.1 s
    # visibility lag (virtual instrument on a topic), and busy stretches 5-20 ms late
    taus = np.arange(0.2, 120.0, 0.01)
    busy = (np.sin(taus / 3.0) > 0.4) | (taus > 100.0)  # the end of the run is all busy
    late = (
        rng.exponential(2e-4, taus.size)
        + rng.uniform(0, 2e-3, taus.size)
        + busy * rng.uniform(5e-3, 20e-3, taus.size)
    )
    for tau, d in zip(taus, late):
        cm.add(tau, truth(tau) - 0.1 - d, anchor=False)
    assert cm.drift == pytest.approx(drift, abs=3e-6)
    for tau in (0.05, 30.0, 60.0, 119.0):
        assert abs(cm.host(tau) - truth(tau)) < 0.5e-3


def test_no_drift_is_invented_from_a_short_history():
    cm = ClockMap()
    cm.add(0.0, 100.0)
    for tau in np.arange(0.0, 2.0, 0.01):
        cm.add(tau, 100.0 - np.random.default_rng(int(tau * 100)).uniform(0, 2e-3), anchor=False)
    assert cm.drift == 0.0 and cm.host(1.0) == pytest.approx(101.0)


def test_stamps_sharing_one_print_phase_are_placed_by_their_own_bounds():
    # A 2 ms timer and timestamps printed to 1 ms: every stamp of a run is rounded by the same
    # amount (here -0.46 ms), which no line through them can see. The :READ? anchors (each
    # its own phase, + half a digit) pin the instrument's clock, not the run's rounding; the
    # anchors alone left every stamp 0.5-0.9 ms early. Probes on the run's own scale (the
    # newest reading's successor was not yet taken when the probe left) see it.
    rng = np.random.default_rng(8)
    offset, drift, period, res = 1000.0, -60e-6, 0.002, 1e-3

    def host_of(tau):
        return tau + offset + drift * tau

    cm = ClockMap(quantum_s=res)
    for tau in np.sort(rng.uniform(0.0, 0.1, 24)):  # sends 0.05 ms + a loaded host late
        slack = 5e-5 + rng.exponential(2e-4) + rng.uniform(0, 3e-3) * (rng.random() < 0.3)
        cm.add(round(tau, 3) + 0.5 * res, host_of(tau) - slack)
    tau0 = 0.1234567  # the ring's first reading; every printed stamp is 0.46 ms early
    stamp = lambda k: round(tau0, 3) + k * period  # noqa: E731 - the run's own (fitted) scale
    cm.add_floor(stamp(0), host_of(tau0) - 8e-4)  # its :INIT, sent 0.8 ms late
    sends = np.arange(host_of(tau0) + 0.01, host_of(tau0) + 6.0, 0.005)
    for h in sends + rng.uniform(0.0, 4e-3, sends.size):  # probes every 5-9 ms
        arrival = h + 5e-5 + rng.exponential(1e-4) + 5e-3 * (rng.random() < 0.3)
        tau_arr = (arrival - offset) / (1.0 + drift)
        k = int(np.floor((tau_arr - tau0) / period))  # the newest reading taken
        cm.add(stamp(k + 1), h, anchor=False)
    ks = np.arange(0, 3000, 7)
    err = np.array([cm.host(stamp(k)) - host_of(tau0 + k * period) for k in ks])
    # what is left is the anchors' own slack (0.2 ms here): the run's rounding (-0.46 ms) plus
    # that slack lies beyond half a digit of the anchors, so the band holds it there
    assert np.abs(err).max() < 0.3e-3, (err.min(), err.max())


def test_a_lagging_buffer_cannot_move_the_stamps_beyond_half_a_digit_of_the_anchors():
    # probes that are 3 ms "too tight" (an instrument that shows readings late would do that;
    # the virtual one on a topic does, by topic_latency_s): they lie above the anchors'
    # ceiling (their replies came 0.2 ms after the send), so the anchors place the stamps
    cm = ClockMap(quantum_s=1e-3)
    cm.add(0.0005, 100.0)
    cm.add_ceiling(-0.0005, 100.0002)
    for tau in np.arange(0.1, 3.0, 0.01):
        cm.add(tau, 100.003 + tau, anchor=False)
        cm.add_upper(tau - 0.002, 100.0012 + tau - 0.002)  # the :FETC? replies
    # anchor 99.9995 + half a digit, less the unmeasured drift's cone over 1 s (0.1 ms)
    assert cm.host(1.0) == pytest.approx(101.0 - 1e-4, abs=1e-6)


def test_anchors_taken_in_a_burst_of_load_do_not_pull_the_stamps_early():
    # Issue 12: a burst of load while the :READ? anchors were taken (every send 3-13 ms
    # late) moved every later stamp 5-6 ms early: the probes' line was held within half a
    # digit of those anchors, as if they were a ceiling. They are lower bounds: a floor only.
    rng = np.random.default_rng(3)
    offset = 500.0
    cm = ClockMap(quantum_s=1e-3)
    for tau in np.sort(rng.uniform(0.0, 0.1, 24)):
        cm.add(round(tau, 3) + 5e-4, tau + offset - rng.uniform(3e-3, 13e-3))
    for tau in np.arange(0.2, 3.0, 0.005):  # the load is gone: probes 0.05-0.3 ms late
        cm.add(tau, tau + offset - rng.uniform(5e-5, 3e-4), anchor=False)
        cm.add_upper(tau - 0.002, tau - 0.002 + offset + rng.uniform(5e-3, 6e-3))  # GIL wait
    for tau in (0.5, 1.5, 2.9):
        assert abs(cm.host(tau) - (tau + offset)) < 0.1e-3, cm.host(tau) - (tau + offset)


@pytest.mark.parametrize("case", ["virtual_burst_2s", "strict_late_sends_1p5s"])
def test_bounds_recorded_on_a_loaded_machine_place_every_block_within_half_a_ms(case):
    # The bounds the driver took against the virtual 6517B / the strict emulator in child
    # processes, a thread hogging the GIL, machine load 8-10 (2 cores), in the order they came,
    # with each block's publication (data/clock_bounds_loaded.json; truth: the line through
    # the instrument's own host times of every reading). virtual_burst_2s: two more
    # CPU-bound processes for the first 2 s; the drift fitted at 4 s from them moved a block
    # 1.2 ms early. strict_late_sends_1p5s: every send 0-4 ms late (+ a GIL wait) for the
    # first 1.5 s, anchors included: the anchors held as a ceiling moved every stamp 5-6 ms
    # early. The first block is left out there: only late bounds existed when it went out.
    data = json.loads((Path(__file__).parent / "data" / "clock_bounds_loaded.json").read_text())
    d = data[case]
    c1, c0, tau_truth = d["truth_line"]
    cm = ClockMap(quantum_s=1e-3)
    errors = []
    for kind, tau, y in d["events"]:
        if kind == "a":
            cm.add(tau, tau + y)
        elif kind == "s":
            cm.add(tau, tau + y, anchor=False)
        elif kind == "f":
            cm.add_floor(tau, tau + y)
        elif kind == "u":
            cm.add_upper(tau, tau + y)
        else:  # a block of 250 readings (y: its period) published now
            for t in (tau, tau + 249 * y):
                stamp = cm.host(tau) + (t - tau) * (1.0 + cm.drift)
                errors.append(stamp - (t + c0 + c1 * (t - tau_truth)))
    errors = np.abs(errors)[2 if case.startswith("strict_late") else 0 :]
    assert errors.max() < 0.5e-3, np.round(errors * 1e3, 2)


def test_the_cached_hull_gives_the_drift_fit_of_every_bound():
    """The drift fit over chunk hulls (kept as bounds come, replace the newest, and leave the
    window or the deque's maxlen) is the fit of the hull over every bound, at every step of
    ten minutes of probes: the same (slope, edge length), exactly."""
    from leaf_electrometer.clock_map import _Bounds, _envelope_slope

    rng = np.random.default_rng(7)
    b = _Bounds(2000)
    tau, checked, fitted, longest = 0.0, 0, 0, 0
    for step in range(6500):
        tau += rng.uniform(0.05, 0.15)
        y = 1e-5 * tau - rng.exponential(3e-4) - (rng.random() < 0.1) * rng.uniform(0, 5e-3)
        if len(b) and rng.random() < 0.3:
            b.set_last(b[-1][0] + 0.01, max(b[-1][1], y))  # a better bound of its bucket
        else:
            b.append(tau, y)
        window = 400.0 if step < 4000 else 150.0  # first the maxlen drops bounds, then this
        while len(b) > 8 and b[0][0] < tau - window:
            b.popleft()
        longest = max(longest, len(b))
        if step % 7 == 0 or step > 6400:
            want = _envelope_slope(list(b))
            assert b.envelope_slope() == want
            checked += 1
            fitted += want is not None
    assert checked > 900 and fitted > 800 and longest == 2000 and len(b) < 1600
