"""`sweep` CLI: CSV rows and classes equal the core's; the flower PNG opens."""

import csv
from importlib import resources

import pytest
from PIL import Image

from leaf_sim.errors import ModelError
from leaf_sim.params import load_pair
from leaf_sim.sweep import run_one
from leaf_sim.sweep_cli import main


def test_small_grid_csv_and_flower(tmp_path):
    out = tmp_path / "sw"
    code = main(
        [
            "--u",
            "5",
            "8",
            "--mu",
            "0.6",
            "1.0",
            "--kappa",
            "1.0",
            "--duration",
            "4",
            "-o",
            str(out),
            "--workers",
            "2",
            "--no-progress",
            "--plot-runs",
            "5,0.6,1",
        ]
    )
    assert code == 0
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert [(float(r["u_mps"]), float(r["mu"]), float(r["kappa"])) for r in rows] == [
        (5.0, 0.6, 1.0),
        (5.0, 1.0, 1.0),
        (8.0, 0.6, 1.0),
        (8.0, 1.0, 1.0),
    ]
    for col in (
        "outcome",
        "impact_rate_hz",
        "mean_separation_m",
        "max_petiole_stress_pa",
        "safety_factor",
        "max_ito_strain",
    ):
        assert col in rows[0]
    pair = load_pair()
    for r in rows:
        core = run_one(pair, float(r["u_mps"]), float(r["mu"]), float(r["kappa"]), 4.0)
        assert r["outcome"] == core.outcome
        assert float(r["impact_rate_hz"]) == pytest.approx(core.impact_rate_hz)
    with Image.open(out / "flower.png") as im:
        assert im.size[0] > 500 and im.size[1] > 500
    assert (out / "run_U5_mu0.6_kappa1.png").exists()


def test_bad_value_is_refused(tmp_path, capsys):
    assert main(["--u", "-3", "-o", str(tmp_path / "x"), "--no-progress"]) == 2
    assert "u_values" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    from leaf_sim.sweep_cli import _client

    with pytest.raises(ModelError, match="cannot connect"):
        _client("tcp://127.0.0.1:1")


def test_dask_scheduler_gives_the_local_results(tmp_path):
    from distributed import LocalCluster

    args = ["--u", "5", "6", "--mu", "0.6", "--kappa", "1.0", "--duration", "3", "--no-progress"]
    assert main(args + ["-o", str(tmp_path / "local"), "--workers", "1"]) == 0
    with LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_port=0,
    ) as cluster:
        assert (
            main(args + ["-o", str(tmp_path / "dask"), "--scheduler", cluster.scheduler_address])
            == 0
        )
    local = (tmp_path / "local" / "sweep.csv").read_text()
    remote = (tmp_path / "dask" / "sweep.csv").read_text()
    assert local == remote  # same code, same inputs: identical rows


def test_turbulence_options_reach_the_runs_and_rows_carry_validity(tmp_path):
    rows = {}
    for ti in ("0", "0.15"):
        out = tmp_path / f"t{ti}"
        assert (
            main(
                [
                    "--u",
                    "5",
                    "--mu",
                    "0.6",
                    "--kappa",
                    "1.0",
                    "--duration",
                    "3",
                    "--turbulence-intensity",
                    ti,
                    "--seed",
                    "3",
                    "--turbulence-spectrum",
                    "kaimal",
                    "-o",
                    str(out),
                    "--workers",
                    "1",
                    "--no-progress",
                ]
            )
            == 0
        )
        rows[ti] = next(csv.DictReader((out / "sweep.csv").open()))
    assert rows["0"]["max_petiole_stress_pa"] != rows["0.15"]["max_petiole_stress_pa"]
    for r in rows.values():
        assert r["status"] == "ok" and r["valid"] == "True" and r["invalid_reason"] == ""
        assert float(r["valid_until_s"]) == pytest.approx(3.0)


def test_bad_turbulence_is_one_line(tmp_path, capsys):
    assert (
        main(
            ["--u", "5", "--turbulence-intensity", "2", "-o", str(tmp_path / "x"), "--no-progress"]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "wind.turbulence_intensity" in err and "Traceback" not in err


def test_flexible_laminae_rows(tmp_path):
    """--lamina flexible runs flex_solver: the row says so and is classified on the laminae's
    gap along them (the same run through flex_solver directly gives the same figures)."""
    import yaml

    from leaf_sim import validity
    from leaf_sim.flex_solver import simulate_flexible
    from leaf_sim.outcome import classify

    # the packaged petioles, not the flexible model's calibrated ones: with those the laminae
    # of this run only meet after it left the model's validity (docs/model.md)
    files = {}
    for leaf, name in (("natural", "natural_oleander"), ("artificial", "artificial_prototype")):
        data = yaml.safe_load(
            resources.files("leaf_sim").joinpath("data", f"{name}.yaml").read_text()
        )
        data.pop("flexible_calibration")
        files[leaf] = tmp_path / f"{leaf}.yaml"
        files[leaf].write_text(yaml.safe_dump(data))
    out = tmp_path / "fx"
    args = ["--u", "8", "--mu", "0.6", "--kappa", "1", "--duration", "0.6", "--workers", "1"]
    args += ["--lamina", "flexible", "--lamina-segments", "3", "--no-progress", "-o", str(out)]
    args += ["--plot-runs", "8,0.6,1"]
    args += ["--natural", str(files["natural"]), "--artificial", str(files["artificial"])]
    assert main(args) == 0
    (row,) = list(csv.DictReader((out / "sweep.csv").open()))
    assert row["lamina"] == "flexible" and row["status"] == "ok"
    pair = load_pair(
        files["natural"],
        files["artificial"],
        overrides={"lamina_model": "flexible", "mu": 0.6, "wind.speed_mps": 8.0},
    )
    ref = simulate_flexible(pair, 0.6)
    # this run swings over (beam tables left): the figures come from its valid part
    bad, _ = validity.first_invalid(ref.phi, validity.ranges(pair))
    assert bad is not None and row["valid"] == "False"
    oc = classify(ref.t_s[:bad], ref.lamina_gap_min_m[:bad], ref.phi[:bad, 1])
    assert oc.contact_fraction > 0  # the laminae touched (the petioles stay apart)
    assert float(row["contact_fraction"]) == pytest.approx(oc.contact_fraction, abs=1e-9)
    assert int(row["n_impacts"]) == oc.n_impacts
    assert float(row["petiole_contact_fraction"]) == pytest.approx(
        ref.petioles_in_contact[:bad].mean(), abs=0.02
    )
    assert row["safety_factor"] == "nan"  # not computed for bent laminae (docstring)
    assert (out / "run_U8_mu0.6_kappa1.png").stat().st_size > 1000
    rigid = run_one(load_pair(), 8.0, 0.6, 1.0, 0.6)
    assert rigid.lamina == "rigid" and rigid.petiole_contact_fraction != rigid.contact_fraction


def test_bad_lamina_segments_is_one_line(tmp_path, capsys):
    code = main(["--lamina", "flexible", "--lamina-segments", "1", "-o", str(tmp_path / "x")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lamina_segments = 1" in err[0], err
