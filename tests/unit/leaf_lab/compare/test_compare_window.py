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


def test_window_end_waits_for_the_electrometers_events():
    """The electrometer node publishes a block's events right after the block, and its
    detector holds a spike until the baseline after it has arrived: a live window must not end
    after what the newest block vouches for (live windows lacked events analyze then had),
    unless the electrometer has stopped."""
    from types import SimpleNamespace as NS

    from leaf_lab.compare import ingest
    from leaf_lab.compare.window import ELECTROMETER_STALE_S, EVENT_LOOKAHEAD_S

    data = pair()
    free = window_end(data, CFG)
    t_block = T_MEAS[-1] - 1.0
    ns = round(t_block * 1e9)
    hdr = NS(stamp=NS(sec=ns // 10**9, nanosec=ns % 10**9))
    block = NS(header=hdr, quantity="current", sample_period_s=0.002, values=[0.0] * 5)
    ingest.add_sample_block(data, block, "voltage")  # another quantity still dates the events
    assert window_end(data, CFG) == pytest.approx(t_block - EVENT_LOOKAHEAD_S - CFG.settle_s)
    stale = pair()
    ns = round((T_MEAS[-1] - ELECTROMETER_STALE_S - 1.0) * 1e9)
    block.header = NS(stamp=NS(sec=ns // 10**9, nanosec=ns % 10**9))
    ingest.add_sample_block(stale, block, "voltage")
    assert window_end(stale, CFG) == free
