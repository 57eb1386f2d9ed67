"""The experiment scan (issue 16): its measurement on series it did not generate, and a small
version of the scan on the model itself (a few 4 s runs) whose statements are computed."""

import csv
import math
from types import SimpleNamespace

import numpy as np
import pytest

from leaf_sim import experiment_scan as es
from leaf_sim.errors import ModelError
from leaf_sim.experiment_scan_cli import main, write_csv
from leaf_sim.params import load_pair


@pytest.fixture(scope="module")
def base():
    return load_pair()


def _run(t_end=6.0, tip_hz=6.0, petioles=True, phi_n=0.78):
    """Three stations: the two inner ones stay down, the tip opens 0..3 mm at tip_hz."""
    t = np.arange(0.0, t_end + 1e-9, 1e-3)
    tip = 1.5e-3 * (1.0 - np.cos(2 * math.pi * tip_hz * t))
    stations = np.column_stack([np.zeros_like(t), np.zeros_like(t), tip])
    phi = np.tile([phi_n, -0.3], (t.size, 1))
    return SimpleNamespace(
        t_s=t,
        phi=phi,
        station_gap_m=stations,
        lamina_gap_min_m=stations.min(axis=1),
        lamina_gap_mean_m=tip / 3.0,  # the tip's third of the blade area apart
        petioles_in_contact=np.full(t.size, petioles),
        status="ok",
        model=SimpleNamespace(
            station_s_a=np.array([0.06, 0.09, 0.105]), station_w=np.array([1.0, 1.0, 1.0])
        ),
    )


def test_tip_clapping_is_counted_on_its_station_while_the_middle_stays_down(base):
    fig = es.measure_run(_run(), base)
    # onsets at k / 6 s for t in [2, 6]: 24 episodes in 4 s
    assert fig["rate_hz"] == pytest.approx(6.0, abs=0.3)
    assert fig["rate_station_m"] == 0.105
    assert fig["min_gap_rate_hz"] == 0.0  # the laminae as a whole never part
    assert fig["lamina_contact_fraction"] == 1.0
    assert fig["petiole_contact_fraction"] == 1.0
    assert fig["valid"]
    # the rig's TENG (S sigma = 0.9 nC): a third of the blade 3 mm apart as parallel plates
    # gives at most 0.9/3 * 3/3.05 = 0.295 nC; the 1 mm mean gap 0.9 * 1/1.05 = 0.857 nC
    assert 0.2 < fig["swing_nc"] <= 0.296
    assert 0.05 < fig["charge_nc"] <= fig["swing_nc"]
    assert 0.7 < fig["swing_nc_mean_gap"] <= 0.858
    assert fig["charge_nc_mean_gap"] > fig["charge_nc"]
    assert fig["peak_voltage_v"] == pytest.approx(fig["peak_current_ua"] * 1e-6 * 10e6)


def test_only_the_valid_part_counts(base):
    run = _run()
    lo = es.validity.ranges(base)[0][0]
    run.phi[run.t_s >= 4.0, 0] = lo - 0.1  # the natural leaf leaves its beam table at 4 s
    fig = es.measure_run(run, base)
    assert not fig["valid"]
    assert fig["valid_until_s"] == pytest.approx(4.0, abs=2e-3)
    assert fig["episodes"] == 12  # onsets in [2, 4) only
    whole = es.measure_run(run, base, include_invalid=True)
    assert whole["episodes"] == 24
    assert not whole["valid"]


def test_target_needs_all_three_and_validity(base):
    row = es.run_point  # noqa: F841 - the target is a property of the row
    fields = {f: math.nan for f in es.CSV_FIELDS}
    fields.update(
        group="map",
        seed=0,
        segments=3,
        episodes=30,
        n_steps=1,
        wind_from="tip",
        valid=True,
        status="ok",
        message="ok",
        invalid_reason="",
        rate_hz=6.0,
        petiole_contact_fraction=0.95,
        charge_nc=0.7,
    )
    assert es.ScanRow(**fields).meets_target
    for change in (
        {"rate_hz": 4.0},
        {"petiole_contact_fraction": 0.8},
        {"charge_nc": 0.3},
        {"valid": False},
        {"status": "failed"},
    ):
        assert not es.ScanRow(**{**fields, **change}).meets_target, change


def test_plan_refuses_bad_values_with_one_line():
    with pytest.raises(ModelError, match="ei_natural = -1"):
        es.plan([-1.0])
    with pytest.raises(ModelError, match="turbulence = 2"):
        es.plan(turbulence=[2.0])
    with pytest.raises(ModelError, match="scan groups"):
        es.plan(groups=["nope"])
    pts = es.plan([1e-4], [0.0, 0.3], [0, 1], groups=["map"])
    assert [(p.turbulence, p.seed) for p in pts] == [(0.0, 0), (0.3, 0), (0.3, 1)]


def test_cli_bad_value_is_one_line_and_csv_round_trip(tmp_path, capsys, base):
    assert main(["--ei-natural", "0", "-o", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ei_natural = 0" in err[0]
    rows = [es.run_point(base, es.ScanPoint("map", 2.5e-4, None, 0.0, 0.2, 4.0, 0, 3, 2.5))]
    path = tmp_path / "scan.csv"
    write_csv(rows, path)
    with open(path, newline="") as fh:
        back = es.rows_from_csv(list(csv.DictReader(fh)))
    assert back[0].to_row().keys() == rows[0].to_row().keys()
    for k, v in rows[0].to_row().items():
        w = back[0].to_row()[k]
        assert (w == v) or (isinstance(v, float) and math.isnan(v) and math.isnan(w)), k
    assert main(["--from-csv", str(path), "-o", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "experiment_scan.png").stat().st_size > 0
    assert "## Verdict" in (tmp_path / "o" / "experiment_scan.md").read_text()


# --- the small scan on the model (4 s runs, 2 s counted) -----------------------------------


def _point(ei_n, ti, wind_from="tip"):
    return es.ScanPoint("map", ei_n, None, ti, 0.2, 4.0, 0, 3, 4.0, wind_from)


def test_default_midrib_lamina_lies_on_the_natural_one(base):
    """EI_N 2.5e-4 (the inferred midrib, default), no turbulence: valid, no contact-separation,
    the laminae and the petioles in contact throughout."""
    r = es.run_point(base, _point(es.MIDRIB_INFERRED_EI, 0.0))
    assert r.status == "ok" and r.valid
    assert r.episodes == 0
    assert r.lamina_contact_fraction > 0.99
    assert r.petiole_contact_fraction > 0.99


def test_softer_natural_lamina_leaves_the_beam_table_with_the_wind_from_the_tip(base):
    """EI_N 1e-4: the tip-facing natural lamina bends and its petiole is pushed below its
    beam table (aeroelastic, docs/model.md): the run is invalid, not a clapping result. With the
    packaged petioles; the flexible model's calibrated ones (natural d 4.30 mm, stiffer; the
    leaf YAMLs' flexible_calibration) keep this 4 s run valid."""
    import dataclasses

    bare = dataclasses.replace(
        base,
        natural=dataclasses.replace(base.natural, flexible_calibration={}),
        artificial=dataclasses.replace(base.artificial, flexible_calibration={}),
    )
    r = es.run_point(bare, _point(1e-4, 0.0))
    assert r.status == "ok" and not r.valid
    assert r.valid_until_s < 1.0
    assert r.phi_natural_min_deg < 19.0


def test_turbulence_makes_the_laminae_clap_with_the_wind_from_the_stem(base):
    """Wind from the stem (no divergence), EI_N 1e-4: no contact-separation in the steady gust,
    repeated contact-separation with 30 % turbulence, petioles in contact, both valid."""
    calm = es.run_point(base, _point(1e-4, 0.0, "stem"))
    gusty = es.run_point(base, _point(1e-4, 0.3, "stem"))
    assert calm.valid and gusty.valid
    assert calm.episodes == 0
    assert gusty.episodes >= 2 and gusty.rate_hz > calm.rate_hz
    assert gusty.petiole_contact_fraction > 0.9


def test_validity_uses_the_calibrated_petioles_beam_tables(base):
    """The flexible model runs the leaf YAMLs' flexible_calibration (a stiffer natural petiole:
    a narrower beam table); a chord angle inside the packaged table but outside the calibrated
    one is not valid -- in the scan and in reproduce_paper's experiment rows."""
    from leaf_sim.experiment import experiment_pair, measure, model_pair

    pair = experiment_pair(base)
    cal_lo = es.validity.ranges(model_pair(pair))[0][0]
    pkg_lo = es.validity.ranges(es.without_calibration(pair))[0][0]
    assert pkg_lo < cal_lo  # the packaged YAMLs carry a calibration that narrows the table
    run = _run(phi_n=0.5 * (pkg_lo + cal_lo))
    run.events = []
    assert not es.measure_run(run, pair)["valid"]
    assert es.measure_run(run, es.without_calibration(pair))["valid"]
    assert "outside the beam table" in measure(run, pair).invalid_reason
    assert measure(run, es.without_calibration(pair)).invalid_reason == ""
