"""summary.json/.md before the figures, one time axis, the contact table (no ROS)."""

import json

import numpy as np
import pytest
from synth import fill

from leaf_lab.compare import summary
from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.data import CompareData

T = np.arange(0, 4, 1 / 250)


def _data():
    data = CompareData()
    fill(data, "model", T)
    fill(data, "measured", T)
    data.run_start_s = 0.0
    for t in (1.125, 2.125):  # electrical contacts with charge
        data.electrical_events.append(t + 0.002, 0, -0.6e-9, np.nan, 10e6)
        data.electrical_events.append(t + 0.08, 1, 0.6e-9, np.nan, 10e6)
    data.electrical_event_messages = 4
    data.electrometer_blocks, data.electrometer_complete_s = 1, 4.0  # events complete to 4 s
    return data


def test_numbers_are_written_before_the_figures(tmp_path, monkeypatch):
    """A stop that kills the writer while it plots still leaves summary.json and summary.md."""

    def die(*args, **kwargs):
        raise KeyboardInterrupt  # stands for a SIGKILL in the middle of plotting

    monkeypatch.setattr(summary, "_figures", die)
    with pytest.raises(KeyboardInterrupt):
        summary.write_summary(tmp_path, _data(), CompareConfig(), [], "t")
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["whole_run"]["episodes_measured"] == 2
    assert doc["whole_run"]["charge_per_contact_measured_c"] == pytest.approx(0.6e-9)
    assert doc["time_zero_s"] == 0.0
    assert set(doc["figures"]) == {
        "deflection",
        "voltage_separation",
        "events",
        "impact_rate",
        "charge_per_contact",
    }
    md = (tmp_path / "summary.md").read_text()
    assert "| charge per contact |" in md and "0.6 nC" in md
    assert not list(tmp_path.glob("*.png"))


def test_figures_are_written(tmp_path):
    paths = summary.write_summary(tmp_path, _data(), CompareConfig(), [], "t")
    for key in ("deflection", "events", "impact_rate", "charge_per_contact"):
        assert paths[key].stat().st_size > 1000, key


def test_analyze_takes_the_recorded_configuration_options_override():
    from leaf_lab.analyze import config_from

    rec = dict(
        CompareConfig(offset_mode="estimate", window_s=3.0).__dict__,
        electrical_quantity="current",
        field_of_a_newer_version=1,
    )
    cfg, quantity, notes = config_from(rec, {"window_s": None, "merge_gap_s": 0.05})
    assert (cfg.offset_mode, cfg.window_s, cfg.merge_gap_s, quantity) == (
        "estimate",
        3.0,
        0.05,
        "current",
    )
    assert "/compare/config" in notes[0] and "merge_gap_s" in notes[1]
    cfg, quantity, notes = config_from(None, {})
    assert cfg == CompareConfig() and quantity == "voltage" and "defaults" in notes[0]


def test_the_teng_prediction_is_the_same_in_chunks_and_at_once():
    """Live, the prediction is extended tick by tick; analyze computes it in one pass: the very
    same numbers (so analyze reproduces the live charge and energy exactly)."""
    from leaf_lab.compare.episodes import teng_prediction

    cfg = CompareConfig()
    live, offline = CompareData(), CompareData()
    fill(offline, "model", T + 1.797e9)
    for lo in range(0, len(T), 137):  # ticks
        fill(live, "model", T[lo : lo + 137] + 1.797e9)
        teng_prediction(live, cfg)
    a, b = teng_prediction(live, cfg), teng_prediction(offline, cfg)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.p, b.p)
    assert np.ptp(a.q) > 0.1e-9
