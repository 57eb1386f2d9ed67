"""compute_window on synthetic series with known answers (no ROS)."""

import numpy as np
import pytest
from synth import fill

from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.window import MESSAGE_FIELDS, compute_window, window_end

T_MODEL = np.arange(0, 6, 1 / 500)  # 500 Hz model
T_MEAS = np.arange(0, 6, 1 / 300)  # 300 fps camera (not a multiple: interpolation is exercised)
CFG = CompareConfig(window_s=4.0, contact_gap_m=0.2e-3, hysteresis_m=0.3e-3)


def pair(**meas):
    data = CompareData()
    fill(data, "model", T_MODEL)
    fill(data, "measured", T_MEAS, **meas)
    return data


def test_equal_series_give_zero_error_and_full_score():
    m = compute_window(pair(), 5.0, CFG)
    # Tolerance: linear interpolation of a 5 Hz, 10 mm cosine at 2 ms spacing errs < 0.05 mm.
    assert m.rms_yc_artificial_m < 5e-5 and m.rms_yc_natural_m < 5e-5
    assert m.rms_phi_artificial_rad < 1e-3
    assert abs(m.phase_lag_s) < 1e-3
    assert m.freq_artificial_model_hz == pytest.approx(4.0, abs=0.05)
    assert m.freq_artificial_measured_hz == pytest.approx(m.freq_artificial_model_hz, abs=1e-3)
    assert m.impact_rate_model_hz == pytest.approx(6.0, abs=0.3)
    assert m.impact_rate_tracked_hz == pytest.approx(6.0, abs=0.3)
    assert m.event_precision == 1.0 and m.event_recall == 1.0
    assert m.outcome_model == m.outcome_measured == "multiple_impacts"
    assert m.agreement_score > 0.99
    assert set(MESSAGE_FIELDS) >= {"agreement_score", "rms_phi_natural_rad", "outcome_model"}


def test_known_lag_is_estimated_and_removed_by_estimate_mode():
    data = pair(lag=0.030)
    fixed = compute_window(data, 5.0, CFG)
    # Tolerance 1 ms: 2 ms grid with parabolic interpolation of the correlation peak.
    assert fixed.phase_lag_s == pytest.approx(0.030, abs=1e-3)
    assert fixed.time_offset_s == 0.0
    est = compute_window(data, 5.0, CFG.replace(offset_mode="estimate"))
    assert est.time_offset_s == pytest.approx(-0.030, abs=1e-3)
    assert est.rms_yc_artificial_m < 0.1 * fixed.rms_yc_artificial_m
    assert est.agreement_score > fixed.agreement_score


def test_configured_offset_aligns_a_shifted_clock():
    data = pair(lag=0.5)  # e.g. camera clock 0.5 s behind: beyond max_lag_s, so set by hand
    off = compute_window(data, 5.0, CFG.replace(time_offset_s=-0.5))
    assert off.rms_yc_artificial_m < 5e-5
    assert abs(off.phase_lag_s) < 1e-3


def test_different_frequency_and_damping_are_detected_and_score_drops():
    same = compute_window(pair(), 5.0, CFG)
    diff = compute_window(pair(f_a=3.5, zeta_a=0.08, impact_hz=4.0), 5.0, CFG)
    assert diff.freq_artificial_measured_hz == pytest.approx(3.5, abs=0.05)
    assert diff.freq_artificial_model_hz == pytest.approx(4.0, abs=0.05)
    assert diff.damping_artificial_model == pytest.approx(0.02, abs=0.005)
    assert diff.damping_artificial_measured == pytest.approx(0.08, rel=0.15)
    assert diff.impact_rate_tracked_hz == pytest.approx(4.0, abs=0.3)
    assert diff.rms_yc_artificial_m > 2e-3
    # 0.67 since contacts are episodes (onsets and releases both matched, a charge term): the
    # 4 Hz and 6 Hz trains still coincide at every 0.5 s
    assert diff.agreement_score < 0.7 and diff.agreement_score < same.agreement_score - 0.3


def test_noise_lowers_score_a_little_not_a_lot():
    m = compute_window(pair(noise=0.2e-3, rng=np.random.default_rng(3)), 5.0, CFG)
    assert m.rms_yc_artificial_m == pytest.approx(0.2e-3, rel=0.1)
    assert 0.9 < m.agreement_score < 1.0


def test_empty_measurement_gives_nan_not_a_crash():
    data = CompareData()
    fill(data, "model", T_MODEL)
    m = compute_window(data, 5.0, CFG)
    assert m.samples_measured == 0 and np.isnan(m.rms_yc_artificial_m)
    assert m.outcome_measured == ""
    assert np.isnan(window_end(data, CFG))


def test_window_end_waits_for_the_slower_stream():
    data = pair()
    assert window_end(data, CFG) == pytest.approx(T_MEAS[-1] - CFG.settle_s)


def test_electrical_events_become_the_match_source():
    """Electrical contacts (impact 5 ms after the model's, separation 20 ms after the model's
    release: the source's own delays) plus one spurious contact: over a window holding 3 model
    episodes (6 events) P = 6/8, R = 1, each delay estimated; without electrical events the
    tracked episodes are used."""
    data = pair()
    model_imp = [3.125, 3.625, 4.125]  # model contact events (its gap is then not used)
    for t in model_imp:
        data.model_events.append(t, 0, np.nan, np.nan, np.nan)
        data.model_events.append(t + 0.1, 1, np.nan, np.nan, np.nan)
    data.model_event_messages = 6
    for t in [t + 0.005 for t in model_imp] + [3.9]:
        data.electrical_events.append(t, 0, -0.5e-9, np.nan, 10e6)
        data.electrical_events.append(t + 0.125, 1, 0.5e-9, np.nan, 10e6)
    data.electrical_event_messages = 8
    cfg = CFG.replace(window_s=1.5)
    m = compute_window(data, 4.5, cfg)
    assert m.match_source == "electrical"
    assert m.event_precision == pytest.approx(6 / 8) and m.event_recall == 1.0
    assert m.event_f1 == pytest.approx(2 * 0.75 / 1.75)
    assert m.event_onset_offset_s == pytest.approx(0.005)
    assert m.event_release_offset_s == pytest.approx(0.03)
    assert m.episodes_model == 3 and m.episodes_measured == 4
    assert m.impact_rate_electrical_hz == pytest.approx(4 / 1.5)
    assert m.charge_per_contact_measured_c == pytest.approx(0.5e-9)
    assert compute_window(data, 4.5, cfg.replace(match_source="tracked")).match_source == "tracked"


def _block(t0: float, n: int, count: int | None, quantity: str = "current"):
    from types import SimpleNamespace as NS

    ns = round(t0 * 1e9)
    hdr = NS(stamp=NS(sec=ns // 10**9, nanosec=ns % 10**9))
    block = NS(header=hdr, quantity=quantity, sample_period_s=0.002, values=[0.0] * n)
    if count is not None:
        block.events_published = count
    return block


def _event(t: float, index: int, kind: int = 0):
    from types import SimpleNamespace as NS

    ns = round(t * 1e9)
    hdr = NS(stamp=NS(sec=ns // 10**9, nanosec=ns % 10**9))
    return NS(header=hdr, kind=kind, index=index, charge_c=-0.5e-9, energy_j=0.0, load_ohm=1e7)


def test_the_electrical_window_ends_where_a_block_vouches_for_its_events():
    """The mechanical window never waits for the electrometer; the electrical terms end at T_e:
    the last sample of the newest block whose events (SampleBlock.events_published, sent before
    it) have all arrived, less the detector's hold. A block taken before its events waits for
    them; the first block taken only sets where the count starts; a stale electrometer gives no
    electrical window (NaN), no electrometer the mechanical one."""
    from leaf_lab.compare import ingest
    from leaf_lab.compare.window import ELECTROMETER_STALE_S, EVENT_LOOKAHEAD_S, electrical_end

    data = pair()
    t = window_end(data, CFG)
    assert t == pytest.approx(T_MEAS[-1] - CFG.settle_s)
    assert electrical_end(data, t) == t  # no electrometer: one window
    ingest.add_sample_block(data, _block(1.0, 250, 3))  # the first: sets the count only
    assert np.isnan(electrical_end(data, t))  # nothing vouched yet
    ingest.add_sample_block(data, _block(1.5, 250, 5))  # its events 3, 4 not here yet
    assert np.isnan(electrical_end(data, t))
    ingest.add_electrical_event(data, _event(1.7, 3))
    assert np.isnan(electrical_end(data, t))
    ingest.add_electrical_event(data, _event(1.8, 4, kind=1))
    last = 1.5 + 0.002 * 249
    assert electrical_end(data, t) == pytest.approx(last - EVENT_LOOKAHEAD_S)
    assert window_end(data, CFG) == t  # still not held back
    # a block with no new events vouches at once; a later one again waits for its events
    ingest.add_sample_block(data, _block(2.0, 250, 5, quantity="voltage"))
    assert electrical_end(data, t) == pytest.approx(2.498 - EVENT_LOOKAHEAD_S)
    ingest.add_sample_block(data, _block(2.5, 250, 6))
    assert electrical_end(data, t) == pytest.approx(2.498 - EVENT_LOOKAHEAD_S)
    assert electrical_end(data, 2.0) == 2.0  # never beyond the window end
    # stale: the events complete more than ELECTROMETER_STALE_S before the window end
    late_end = 2.498 - EVENT_LOOKAHEAD_S + ELECTROMETER_STALE_S + 0.1
    assert np.isnan(electrical_end(data, late_end))
    # ... but the whole run keeps the part its events completed
    assert electrical_end(data, late_end, stale_s=np.inf) == pytest.approx(
        2.498 - EVENT_LOOKAHEAD_S
    )
    # blocks of bags from before the count: their events came after them (their first sample)
    old = pair()
    ingest.add_sample_block(old, _block(3.0, 250, None))
    assert electrical_end(old, t) == pytest.approx(3.0 - EVENT_LOOKAHEAD_S)


def test_electrical_terms_cover_their_own_window():
    """With T_e 1 s before T, the electrical impact rate, the matching against the electrical
    episodes (with the model's rate and charge per contact) and the energy cover (T_e - w, T_e];
    angles, deflections, frequencies, the tracked rate and the outcome cover (T - w, T]. NaN
    T_e: electrical terms NaN, the others unchanged."""
    data = pair()
    # model contacts every 0.5 s; the electrical ones 5 ms later, up to 4.7 s only
    for t in np.arange(0.125, 6.0, 0.5):
        data.model_events.append(t, 0, np.nan, np.nan, np.nan)
        data.model_events.append(t + 0.1, 1, np.nan, np.nan, np.nan)
        data.model_event_messages += 2
        if t < 4.7:
            data.electrical_events.append(t + 0.005, 0, -0.5e-9, np.nan, 10e6)
            data.electrical_events.append(t + 0.105, 1, 0.5e-9, np.nan, 10e6)
            data.electrical_event_messages += 2
    t_end, cfg = 5.5, CFG.replace(window_s=2.0)
    same = compute_window(data, t_end, cfg)
    split = compute_window(data, t_end, cfg, t_end_electrical=4.5)
    early = compute_window(data, 4.5, cfg)
    assert split.electrical_lag_s == pytest.approx(1.0) and same.electrical_lag_s == 0.0
    assert split.t_end_electrical_s == 4.5
    for name in (
        "rms_yc_artificial_m",
        "rms_phi_natural_rad",
        "freq_artificial_measured_hz",
        "impact_rate_tracked_hz",
        "outcome_measured",
        "samples_measured",
    ):
        assert getattr(split, name) == getattr(same, name), name
    for name in (
        "impact_rate_electrical_hz",
        "impact_rate_model_hz",
        "event_precision",
        "event_recall",
        "episodes_model",
        "episodes_measured",
        "charge_per_contact_measured_c",
        "energy_model_j",
    ):
        assert getattr(split, name) == getattr(early, name), name
    # over (3.5, 5.5] the electrical episodes stop at 4.6 s: recall falls; over (2.5, 4.5] not
    assert split.event_recall == pytest.approx(1.0) and same.event_recall < 0.9
    none = compute_window(data, t_end, cfg, t_end_electrical=float("nan"))
    assert np.isnan(none.electrical_lag_s)
    assert np.isnan(none.impact_rate_electrical_hz) and np.isnan(none.event_f1)
    assert np.isnan(none.charge_per_contact_measured_c) and np.isnan(none.energy_model_j)
    assert none.rms_yc_artificial_m == same.rms_yc_artificial_m
    assert np.isfinite(none.agreement_score)
    assert np.isnan(none.score_terms["events"]) and np.isnan(none.score_terms["charge"])


def test_the_lookahead_covers_the_detectors_hold():
    """leaf_electrometer's detector publishes an event when its extent and level have arrived:
    with the blocks cut anywhere, every event published with block j peaked less than
    EVENT_LOOKAHEAD_S before the last sample of block j - 1, so a window ending that far before
    a block whose events have all arrived lacks none (a TENG signal with contacts of 2-120 ms
    dwell, noise 1 % of the largest spike; the longest hold seen: 86 ms, the bound 154 ms)."""
    from leaf_common.teng import TengCircuit, TengParams
    from leaf_electrometer.detection import EventDetector
    from leaf_lab.compare.window import EVENT_LOOKAHEAD_S

    rng = np.random.default_rng(1)
    fine, dt = 20e-6, 0.002
    t = np.arange(int(20.0 / fine)) * fine
    gap, tc = np.full(t.size, 1e-3), 0.5
    while tc < 19.0:
        dwell, ramp = rng.uniform(0.002, 0.12), 0.005
        closing, touching = (t >= tc - ramp) & (t < tc), (t >= tc) & (t < tc + dwell)
        opening = (t >= tc + dwell) & (t < tc + dwell + ramp)
        gap[closing] = 1e-3 * (tc - t[closing]) / ramp
        gap[touching] = 0.0
        gap[opening] = 1e-3 * (t[opening] - tc - dwell) / ramp
        tc += dwell + ramp + rng.uniform(0.02, 0.4)
    _, _, v = TengCircuit(TengParams(), fine).step(gap)
    k = int(round(dt / fine))
    volts = v[: v.size // k * k].reshape(-1, k).mean(axis=1)
    volts = volts + rng.normal(0, 0.01 * np.abs(volts).max(), volts.size)
    for block in (10, 250):
        det, lasts, held, n = EventDetector("voltage", dt), [], [], 0
        for j0 in range(0, volts.size, block):
            values = volts[j0 : j0 + block]
            events = det.process(values, j0 * dt)
            lasts.append((j0 + len(values) - 1) * dt)
            n += len(events)
            held += [lasts[-2] - e.time_s for e in events if len(lasts) > 1]
        assert n > 50, n  # the contacts were detected
        assert max(held) < EVENT_LOOKAHEAD_S, (block, max(held))
