"""./leafwind demo: argument checks and the headline table (no rig started)."""

import pytest

from leaf_lab import demo


@pytest.mark.parametrize(
    "args, what",
    [
        (["--mu", "0.01"], "--mu 0.01: allowed 0.05..5"),
        (["--kappa", "7"], "--kappa 7.0: allowed 0.05..5"),
        (["--wind-speed", "40"], "allowed 0..30 m/s"),
    ],
)
def test_out_of_range_factors_get_one_line(args, what, capsys, tmp_path):
    assert demo.main(args + ["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert what in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_defaults_are_the_repeated_impact_regime():
    a = demo.build_parser().parse_args([])
    assert (a.mu, a.kappa, a.wind_speed) == (0.6, 1.0, 6.0)
    assert "repeated contact-separation" in demo._regime(a)


def test_headline_table_names_the_weak_terms():
    run = {
        "match_source": "electrical",
        "impact_rate_model_hz": 0.5,
        "impact_rate_electrical_hz": 0.5,
        "episodes_model": 6,
        "episodes_measured": 6,
        "charge_per_contact_model_c": 0.648e-9,
        "charge_per_contact_measured_c": 0.64e-9,
        "energy_model_j": 2e-6,
        "energy_measured_j": None,
        "load_ohm": 1e7,
        "event_f1": 1.0,
        "event_precision": 1.0,
        "event_recall": 1.0,
        "agreement_score": 0.8,
        "score_terms": {"angle": 0.3, "events": 1.0},
        "outcome_model": "multiple_impacts",
        "outcome_measured": "multiple_impacts",
    }
    text = demo.headline_table(run)
    assert "0.648 nC" in text and "0.64 nC" in text and "10 MOhm" in text
    assert "energy into the load" in text and "n/a" in text  # no measured energy
    assert "terms below 0.9: angle 0.30" in text


def test_lamina_reaches_the_launch(monkeypatch, tmp_path, capsys):
    """--lamina flexible: the model sim's lamina (the world's too with --world-like-model: its
    own YAMLs have no lamina data) on the launch command line."""
    cmds = []

    class FakeLaunch:
        def __init__(self, cmd, **_):
            cmds.append(cmd)

    monkeypatch.setattr(demo.subprocess, "Popen", FakeLaunch)
    monkeypatch.setattr(demo, "_wait", lambda *a, **k: 0)
    monkeypatch.setattr(demo, "_summarise", lambda *a: 0)
    monkeypatch.setattr(demo, "_ros2", lambda: "ros2")
    assert demo.main(["--lamina", "flexible", "--out", str(tmp_path)]) == 0
    assert demo.main(["--lamina", "flexible", "--world-like-model", "--out", str(tmp_path)]) == 0
    assert "lamina:=flexible" in cmds[0] and "world_lamina:=rigid" in cmds[0]
    assert "world_lamina:=flexible" in cmds[1]
    assert "flexible laminae" in capsys.readouterr().out
