"""Event detection on synthetic signals with known events (issue 6, item 4).

Acceptance: precision and recall >= 0.95 with a 5 ms tolerance, events at 5-10 Hz, realistic
noise (white noise, mains hum, slow drift). Signals are seeded; the tolerance is the issue's.
"""

import re

import numpy as np
import pytest

from leaf_common.teng import TengCircuit, TengParams, contact_crossings
from leaf_electrometer.detection import EventDetector
from leaf_electrometer.errors import InstrumentError

TOL_S = 0.005  # issue 6: 5 ms


def match(detected, truth, tol=TOL_S):
    """Greedy one-to-one matching in time (and kind); returns (precision, recall)."""
    used = set()
    hits = 0
    for t, kind in detected:
        best = None
        for j, (tt, tk) in enumerate(truth):
            if j not in used and tk == kind and abs(tt - t) <= tol:
                if best is None or abs(tt - t) < abs(truth[best][0] - t):
                    best = j
        if best is not None:
            used.add(best)
            hits += 1
    return hits / max(len(detected), 1), hits / max(len(truth), 1)


def spike_signal(rng, fs, duration_s):
    """Alternating contact (negative) / separation (positive) current lobes at 5-10 Hz."""
    t = np.arange(int(duration_s * fs)) / fs
    x = np.zeros_like(t)
    truth, charges = [], []
    te = 0.05
    kind = "impact"
    while te < duration_s - 0.05:
        amp = rng.uniform(1e-6, 2e-6) * (-1 if kind == "impact" else 1)
        width = rng.uniform(0.2e-3, 0.8e-3)
        lobe = amp * np.exp(-0.5 * ((t - te) / width) ** 2)
        x += lobe
        truth.append((te, kind))
        charges.append(amp * width * np.sqrt(2 * np.pi))
        te += rng.uniform(0.05, 0.1)  # 10..20 events/s = 5..10 contact cycles/s
        kind = "separation" if kind == "impact" else "impact"
    noise = rng.normal(0, 50e-9, t.size)  # 50 nA white
    hum = 30e-9 * np.sin(2 * np.pi * 50 * t + 0.3)  # mains pickup
    drift = 200e-9 * t / duration_s + 50e-9 * np.sin(2 * np.pi * 0.2 * t)
    return t, x + noise + hum + drift, truth, np.array(charges)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_current_spikes_precision_recall(seed):
    rng = np.random.default_rng(seed)
    fs = 20_000.0
    t, x, truth, charges = spike_signal(rng, fs, 12.0)
    # +-10 ms = one mains cycle, so the hum integrates to ~0 in the charge
    det = EventDetector("current", 1 / fs, window_s=0.01, dead_time_s=0.005)
    events = []
    for k in range(0, x.size, 4096):  # blocks of an odd size, events straddle boundaries
        events += det.process(x[k : k + 4096], k / fs)
    precision, recall = match([(e.time_s, e.kind) for e in events], truth)
    assert precision >= 0.95 and recall >= 0.95, (precision, recall, len(events), len(truth))
    # charge per event vs the lobe integral. White noise sigma_n over the 2w = 20 ms window of
    # N = 400 samples gives sigma_q = sigma_n dt sqrt(N) = 50 pC; the side-baseline correction
    # adds a factor sqrt(1 + N / (2 N_side)) = 1.12 -> 56 pC. Every event within 5 sigma; the
    # mean error (~160 events) within 0.5 sigma: drift and hum must not bias it.
    sigma_q = 50e-9 / fs * np.sqrt(400) * np.sqrt(1 + 400 / 1600)
    times = np.array([tt for tt, _ in truth])
    errors = []
    for e in events:
        j = int(np.argmin(np.abs(times - e.time_s)))
        errors.append(e.charge_c - charges[j])
        assert abs(errors[-1]) < 5 * sigma_q, (e.time_s, e.charge_c, charges[j])
        assert np.sign(e.peak_value) == np.sign(charges[j])
        assert e.energy_j > 0 and e.peak_unit == "A"
    assert abs(np.mean(errors)) < 0.5 * sigma_q


def test_blocks_do_not_change_the_result():
    rng = np.random.default_rng(7)
    fs = 10_000.0
    _, x, _, _ = spike_signal(rng, fs, 4.0)
    whole = EventDetector("current", 1 / fs).process(x, 0.0)
    det = EventDetector("current", 1 / fs)
    parts = det.process(x[:1000], 0.0)  # the start level comes from the first 0.1 s in both
    for k in range(1000, x.size, 333):
        parts += det.process(x[k : k + 333], k / fs)
    assert len(whole) > 30
    assert [(e.index, e.kind) for e in parts] == [(e.index, e.kind) for e in whole]
    assert [e.charge_c for e in parts] == pytest.approx([e.charge_c for e in whole], rel=1e-6)
    assert [e.time_s for e in parts] == pytest.approx([e.time_s for e in whole], abs=1e-9)


def teng_charge_run(seed, fs=500.0, duration_s=10.0):
    """The TENG model driven by an irregular flapping gap, read as charge at fs."""
    rng = np.random.default_rng(seed)
    dt = 20e-6
    t = np.arange(int(duration_s / dt)) * dt
    # flapping with a frequency wandering in 5..7 Hz and a varying opening amplitude
    f = 6.0 + np.cumsum(rng.normal(0, 0.002, t.size)).clip(-1, 1)
    phase = 2 * np.pi * np.cumsum(f) * dt
    amp = 4e-3 * (1 + 0.2 * np.sin(2 * np.pi * 0.3 * t))
    gap = amp * np.maximum(0, np.sin(phase) - 0.3) / 0.7
    q, _, _ = TengCircuit(TengParams(), dt).step(gap)
    step = int(round(1 / (fs * dt)))
    qs = q[::step] + rng.normal(0, 5e-12, q[::step].size) + 2e-12 * t[::step]  # noise + leak
    return t[::step], qs, contact_crossings(t, gap)


@pytest.mark.parametrize("seed", [11, 12])
def test_charge_steps_precision_recall(seed):
    ts, qs, truth = teng_charge_run(seed)
    det = EventDetector("charge", ts[1] - ts[0])
    events = []
    for k in range(0, qs.size, 250):
        events += det.process(qs[k : k + 250], ts[k])
    precision, recall = match([(e.time_s, e.kind) for e in events], truth)
    assert precision >= 0.95 and recall >= 0.95, (precision, recall)
    for e in events:
        if not e.measured:  # its window reaches before the first sample: no charge
            assert e.time_s < det.window_s + 0.01 and np.isnan(e.charge_c)
            continue
        # impact moves the charge back (Q -> 0), separation forward; ~0.9 nC each (S sigma)
        assert (e.charge_c < 0) == (e.kind == "impact")
        assert 0.7e-9 < abs(e.charge_c) < 0.91e-9


def test_flagged_samples_do_not_make_events():
    x = np.random.default_rng(0).normal(0, 1e-12, 5000)
    x[1000:1010] = np.nan  # e.g. overflow readings
    assert EventDetector("charge", 0.002).process(x, 0.0) == []


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"quantity": "resistance"}, "quantity='resistance'"),
        ({"sample_period_s": 0.0}, "sample_period_s=0.0 is outside"),
        ({"impact_polarity": 0}, "impact_polarity=0 must be -1 or +1"),
        ({"threshold_sigma": 1.0}, "threshold_sigma=1.0 is outside 2..100"),
    ],
)
def test_bad_arguments(kwargs, words):
    args = {"quantity": "current", "sample_period_s": 1e-3, **kwargs}
    q, dt = args.pop("quantity"), args.pop("sample_period_s")
    with pytest.raises(InstrumentError, match=re.escape(words)):
        EventDetector(q, dt, **args)


def test_an_event_whose_window_starts_before_the_first_sample_has_no_charge():
    # charge at 2 ms (the 6517B's buffer rate), steps of -0.9 nC / +0.9 nC: the first at 6 ms,
    # its -10 ms window reaches before the recording began; the second well inside
    rng = np.random.default_rng(4)
    dt = 0.002
    t = np.arange(500) * dt
    q = 1e-9 + rng.normal(0, 2e-12, t.size) - 0.9e-9 * (t >= 0.006) + 0.9e-9 * (t >= 0.5)
    events = EventDetector("charge", dt).process(q, 0.0)
    early = [e for e in events if e.time_s < 0.02]
    late = [e for e in events if abs(e.time_s - 0.5) < 0.01]
    assert len(early) == 1 and early[0].kind == "impact" and np.isnan(early[0].charge_c)
    assert len(late) == 1 and late[0].charge_c == pytest.approx(0.9e-9, rel=0.05)


def _plateau_steps(t, q, crossings):
    """Charge moved per contact: from the extreme of Q before a crossing to the extreme after
    it (the plateau the laminae reach), the reference the default window must meet."""
    tcs = np.array([c[0] for c in crossings])
    ref = {}
    for j in range(1, len(crossings) - 1):
        tc, kind = crossings[j]
        after = q[(t > tc) & (t < tcs[j + 1])]
        before = q[(t > tcs[j - 1]) & (t < tc)]
        ref[j] = after.max() - before.min() if kind == "separation" else after.min() - before.max()
    return tcs, ref


@pytest.mark.parametrize("freq", [5.0, 7.0])
def test_default_window_gives_the_teng_charge_within_1_percent(freq):
    # the virtual instrument's TENG: Q keeps rising while the laminae open, so a +-10 ms
    # window was 1.4 % low at 5 Hz against the plateau step (-0.28 % at 25 ms)
    from leaf_electrometer.gap_sources import flapping_gap

    dt = 2e-5
    t = np.arange(0.0, 4.0, dt)
    gap = flapping_gap(freq_hz=freq, amp_m=5e-3, cut=0.3)(t)
    q, _, _ = TengCircuit(TengParams(), dt).step(gap)
    crossings = [c for c in contact_crossings(t, gap) if 0.5 < c[0] < 3.7]
    tcs, ref = _plateau_steps(t, q, crossings)
    n = 100  # the electrometer's 2 ms sampling
    qs = q[::n] + np.random.default_rng(3).normal(0.0, 2e-12, q[::n].size)
    det = EventDetector("charge", dt * n)
    events = det.process(qs, 0.0)
    rel = []
    for e in events:
        j = int(np.argmin(np.abs(tcs - e.time_s)))
        if j in ref and abs(tcs[j] - e.time_s) < 0.005:
            rel.append(e.charge_c / ref[j] - 1.0)
    assert len(rel) >= 0.9 * len(ref)
    assert abs(np.mean(rel)) < 0.01, np.mean(rel)


def test_default_window_gives_emulated_steps_within_1_percent():
    # independently emulated: 0.9 nC steps with a 4 ms raised-cosine rise, 5-8 Hz, 2 pC noise
    rng = np.random.default_rng(11)
    ts = np.arange(0.0, 6.0, 0.002)
    steps, tk, sign = [], 0.3, -1.0
    while tk < 5.6:
        steps.append((tk, sign))
        tk += 0.5 / 6.0 * rng.uniform(0.7, 1.3)
        sign = -sign
    q = np.zeros_like(ts)
    for tk, s in steps:
        x = np.clip((ts - tk) / 0.004, 0.0, 1.0)
        q += s * 0.9e-9 * (0.5 - 0.5 * np.cos(np.pi * x))
    det = EventDetector("charge", 0.002)
    events = []
    for k in range(0, ts.size, 500):
        events += det.process(q[k : k + 500] + rng.normal(0.0, 2e-12, ts[k : k + 500].size), ts[k])
    charges = np.array([abs(e.charge_c) for e in events if np.isfinite(e.charge_c)])
    assert len(charges) >= len(steps) - 2
    assert np.all(np.abs(charges / 0.9e-9 - 1.0) < 0.01)


def _teng_readings(freq, quantity, seed, amp_m=5e-3, cut=0.3):
    """The virtual instrument's TENG read every 2 ms with the whole-period aperture (the rig's
    nplc 0.12), 0.5 nA (5 mV into 10 MOhm) noise; the plateau steps as the reference."""
    from leaf_electrometer.gap_sources import flapping_gap

    dt, n = 2e-5, 100
    t = np.arange(0.0, 6.0, dt)
    gap = flapping_gap(freq_hz=freq, amp_m=amp_m, cut=cut)(t)
    q, i, v = TengCircuit(TengParams(), dt).step(gap)
    crossings = [c for c in contact_crossings(t, gap) if 0.4 < c[0] < 5.7]
    tcs, ref = _plateau_steps(t, q, crossings)
    x, sigma = (i, 0.5e-9) if quantity == "current" else (v, 5e-3)
    m = len(x) // n * n
    rng = np.random.default_rng(seed)
    y = x[:m].reshape(-1, n).mean(1) + rng.normal(0.0, sigma, m // n)
    return t[:m:n] + n * dt, y, tcs, ref


def _relative_errors(events, tcs, ref, tol):
    rel = []
    for e in events:
        j = int(np.argmin(np.abs(tcs - e.time_s)))
        if j in ref and abs(tcs[j] - e.time_s) < tol:
            rel.append(e.charge_c / ref[j] - 1.0)
    return np.array(rel)


def _detect(quantity, ts, y, block=250, **kwargs):
    det = EventDetector(quantity, ts[1] - ts[0], load_ohm=10e6, **kwargs)
    events = []
    for k in range(0, len(y), block):
        events += det.process(y[k : k + block], ts[k])
    return events


@pytest.mark.parametrize(
    "freq, quantity, amp_m, cut",
    [(5.0, "voltage", 5e-3, 0.3), (7.0, "current", 5e-3, 0.3), (5.0, "voltage", 2e-3, 0.5)],
)
def test_default_extent_gives_the_teng_charge_within_1_percent(freq, quantity, amp_m, cut):
    # issue 12: with a fixed window, current/voltage were 1.3-1.5 % low at 5 Hz at best (the
    # running baseline follows the TENG's 1/x tail, the side baselines lie in it); the event's
    # own extent against its contact-side level: -0.4 / -0.3 / -0.1 %
    ts, y, tcs, ref = _teng_readings(freq, quantity, seed=3, amp_m=amp_m, cut=cut)
    rel = _relative_errors(_detect(quantity, ts, y), tcs, ref, 0.006)
    assert len(rel) >= 0.95 * len(ref)
    assert abs(np.mean(rel)) < 0.01, np.mean(rel)
    assert np.all(np.abs(rel) < 0.05), rel


def _current_pulses(shape, width_s, spacing_s, seed, noise_a=0.5e-9):
    """Alternating 0.72-1.08 nC charge transfers as current pulses (raised-cosine charge rise
    or a fast rise with an exponential current decay), read like the TENG above, with an offset;
    shapes the detector's defaults were not measured on. Returns (t, y, centre times, charges)."""
    rng = np.random.default_rng(seed)
    dt, n = 2e-5, 100
    t = np.arange(0.0, 8.0, dt)
    q = np.zeros_like(t)
    steps, tk, sign = [], 0.3, -1.0
    while tk < 7.7:
        amp = sign * 0.9e-9 * rng.uniform(0.8, 1.2)
        if shape == "cos":
            x = np.clip((t - tk) / width_s, 0.0, 1.0)
            q += amp * (0.5 - 0.5 * np.cos(np.pi * x))
            steps.append((tk + width_s / 2, amp))
        else:
            q += amp * (1.0 - np.exp(-np.clip(t - tk, 0.0, None) / width_s))
            steps.append((tk, amp))
        tk += rng.uniform(*spacing_s)
        sign = -sign
    i = np.gradient(q, dt)
    m = len(i) // n * n
    y = i[:m].reshape(-1, n).mean(1) + rng.normal(0.0, noise_a, m // n) + 0.3e-9
    return t[:m:n] + n * dt, y, np.array([s[0] for s in steps]), np.array([s[1] for s in steps])


@pytest.mark.parametrize(
    "shape, width_s, spacing_s",
    [
        ("cos", 1e-3, (0.07, 0.17)),
        ("cos", 10e-3, (0.07, 0.17)),
        ("exp", 3e-3, (0.07, 0.17)),
        ("cos", 4e-3, (0.02, 0.03)),  # overlapping: the next event within a fixed window
    ],
)
def test_default_extent_on_other_pulse_shapes_and_overlapping_events(shape, width_s, spacing_s):
    # measured (offline scan): mean +0.1 % / +0.1 % / -0.2 % / +0.1 %, every event within 2.7 %;
    # the fixed 15 ms window on the overlapping events: +65 %
    ts, y, centres, charges = _current_pulses(shape, width_s, spacing_s, seed=7)
    events = _detect("current", ts, y)
    ref = dict(enumerate(charges))
    rel = _relative_errors(events, centres, ref, 0.012 if width_s > 5e-3 else 0.008)
    assert len(rel) >= 0.95 * len(charges)
    assert abs(np.mean(rel)) < 0.01, np.mean(rel)
    assert np.all(np.abs(rel) < 0.05), rel


def test_a_bounce_is_inside_its_contacts_charge():
    """The model's gust contacts rebound and re-contact 10-13 ms after the impact; on some
    phases of the 2 ms sampling the re-contact is a second impact event. Its charge is in the
    first one's (the contact side's first 16 ms), so that the contact's charge does not depend
    on the sampling phase and nothing is counted twice."""
    rng = np.random.default_rng(5)
    dt, n = 2e-5, 100
    t = np.arange(0.0, 3.0, dt)
    q = 0.9e-9 * np.ones_like(t)
    for tk in (0.5, 1.5, 2.5):  # contact: -0.8 nC in 1 ms, a rebound +0.1, re-contact -0.1
        q -= 0.8e-9 * np.clip((t - tk) / 1e-3, 0, 1)
        q += 0.1e-9 * np.clip((t - tk - 3e-3) / 1e-3, 0, 1)
        q -= 0.2e-9 * np.clip((t - tk - 12e-3) / 1e-3, 0, 1)
        q += 0.9e-9 * np.clip((t - tk - 0.4) / 5e-3, 0, 1)
    i = np.gradient(q, dt)
    y = i.reshape(-1, n).mean(1) + rng.normal(0.0, 0.5e-9, len(t) // n)
    events = _detect("current", t[::n] + n * dt, y)
    impacts = [e for e in events if e.kind == "impact"]
    firsts = [e for e in impacts if abs(e.time_s % 1.0 - 0.5) < 0.005]
    assert len(firsts) == 3
    for e in firsts:
        assert e.charge_c == pytest.approx(-0.9e-9, rel=0.02)
    for e in impacts:
        if e not in firsts:  # a re-contact seen as its own event: no charge of its own
            assert e.charge_c == 0.0 and e.time_s % 1.0 - 0.5 < 0.02


@pytest.mark.parametrize(
    "signal",
    ["teng_voltage", "teng_charge", "overlapping_pulses"],
)
def test_short_blocks_give_the_events_of_long_blocks_and_a_bounded_hold_back(signal):
    """electrometer_node publishes 50 ms blocks (25 readings) instead of 1 s ones: the events
    must be the same, and each must be out by the block whose data reach 0.1 s + one block
    past it -- compare_node takes a window as complete up to the newest block's start less
    0.1 s (EVENT_LOOKAHEAD_S), with the block's events published before it."""
    if signal == "teng_voltage":
        ts, y, _, _ = _teng_readings(5.0, "voltage", seed=3)
        quantity = "voltage"
    elif signal == "teng_charge":
        ts, y = teng_charge_run(4)[:2]
        quantity = "charge"
    else:
        ts, y, _, _ = _current_pulses("cos", 4e-3, (0.02, 0.03), seed=7)
        quantity = "current"
    dt = ts[1] - ts[0]
    long = _detect(quantity, ts, y, block=500)
    det = EventDetector(quantity, dt, load_ohm=10e6)
    short, hold = [], []
    for k in range(0, len(y), 25):
        got = det.process(y[k : k + 25], ts[k])
        t_end = ts[k] + len(y[k : k + 25]) * dt  # the block's data end here
        hold += [t_end - e.time_s for e in got]
        short += got
    assert len(long) >= 20
    key = [(e.index, e.kind, e.measured) for e in short]
    assert key == [(e.index, e.kind, e.measured) for e in long]
    assert [e.time_s for e in short] == pytest.approx([e.time_s for e in long], abs=1e-9)
    charges = [e.charge_c for e in long]
    assert [e.charge_c for e in short] == pytest.approx(charges, rel=1e-9, nan_ok=True)
    print(f"{signal}: hold-back max {max(hold) * 1e3:.0f} ms, median {np.median(hold) * 1e3:.0f}")
    assert max(hold) <= 0.1 + 25 * dt + 1e-9
