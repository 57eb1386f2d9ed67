"""analyze without a live run in the bag (own window grid), and its errors."""

from __future__ import annotations

import json

import pytest
from test_compare_node import _messages, write_bag


def test_analyze_bag_without_live_metrics(tmp_path, capsys):
    from leaf_lab.analyze import main

    same, diff = tmp_path / "same", tmp_path / "diff"
    write_bag(same, _messages(f_meas=4.0))
    write_bag(diff, _messages(f_meas=3.0))  # the measured artificial leaf flaps at 3 Hz
    scores = {}
    for bag in (same, diff):
        assert (
            main([str(bag), "--window-s", "2", "--rate-hz", "2", "--contact-gap-m", "0.0002"]) == 0
        )
        doc = json.loads((tmp_path / f"{bag.name}_analysis" / "summary.json").read_text())
        assert doc["live_vs_offline"]["recorded_windows"] == 0
        assert doc["windows"]["count"] >= 5  # 5 s of data, 2 s windows every 0.5 s
        scores[bag.name] = doc["whole_run"]["agreement_score"]
        run = doc["whole_run"]
    assert run["freq_artificial_measured_hz"] == pytest.approx(3.0, abs=0.05)
    assert scores["same"] > 0.9 and scores["diff"] < 0.6, scores
    assert "summary in" in capsys.readouterr().out


def test_analyze_reports_bad_input(tmp_path, capsys):
    from leaf_lab.analyze import main

    assert main([str(tmp_path / "missing_bag")]) == 2
    assert "cannot read bag" in capsys.readouterr().err
    only_model = tmp_path / "only_model"
    write_bag(only_model, [x for x in _messages(4.0) if x[0] == "/model/state"][:10])
    assert main([str(only_model)]) == 2
    assert "lacks /model/state or /tracking/leaves" in capsys.readouterr().err
    assert main([str(only_model), "--offset-mode", "guess"]) == 2
    assert "offset_mode='guess'" in capsys.readouterr().err
