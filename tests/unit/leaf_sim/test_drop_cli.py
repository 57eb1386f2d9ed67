"""`drop_test` on model-generated data with 1 % noise writes a parameter file that reproduces
the input within the model issue's tolerance (Kt and R within 3 %). The fit assumes the
lamina's distributed inertia J_P (issue 16), so the data are generated with it; the written file
carries that inertia."""

import csv
import dataclasses

import numpy as np
import pytest

from leaf_sim import identify
from leaf_sim.drop_cli import load_leaf, main
from leaf_sim.laminate import with_distributed_inertia
from leaf_sim.params import load_pair


@pytest.mark.parametrize("which", ["artificial", "natural"])
def test_fitted_file_reproduces_the_generating_leaf(tmp_path, which):
    _, leaf = load_leaf(which, None)
    true = dataclasses.replace(
        with_distributed_inertia(leaf),
        kt_nm_per_rad=leaf.kt_nm_per_rad * 1.2,
        damping_nms_per_rad=leaf.damping_nms_per_rad * 0.8,
    )
    t = np.arange(0.0, 2.0, 1 / 900)  # 900 fps camera, 2 s after release
    x = identify.simulate_drop(true, t, quantity="y_c")
    rng = np.random.default_rng(7)
    x_noisy = x + 0.01 * np.ptp(x) * rng.standard_normal(t.size)  # 1 % noise
    data = tmp_path / "leaves.csv"
    with data.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "t_s", f"{which}_valid", f"{which}_y_c_m"])
        w.writerows((i, ti, 1, xi) for i, (ti, xi) in enumerate(zip(t, x_noisy)))
    out = tmp_path / "out"
    assert main(["--leaf", which, "--data", str(data), "-o", str(out)]) == 0
    fitted = out / f"{which}_fitted.yaml"
    pair = load_pair(
        natural_yaml=fitted if which == "natural" else None,
        artificial_yaml=fitted if which == "artificial" else None,
    )
    got = getattr(pair, which)
    assert got.inertia_kgm2 == pytest.approx(true.inertia_kgm2, rel=1e-9)
    assert got.kt_nm_per_rad == pytest.approx(true.kt_nm_per_rad, rel=0.03)
    assert got.damping_nms_per_rad == pytest.approx(true.damping_nms_per_rad, rel=0.03)
    # and the file reproduces the clean motion itself
    again = identify.simulate_drop(got, t, quantity="y_c")
    assert np.max(np.abs(again - x)) < 0.03 * np.ptp(x)
    assert (out / "drop_test.png").stat().st_size > 10_000


def test_point_mass_fit_of_a_distributed_leaf_is_off(tmp_path, capsys):
    """--inertia point on a J_P drop: Kt comes out too low (the calibration issue 16 names)."""
    _, leaf = load_leaf("artificial", None)
    t = np.arange(0.0, 2.0, 1 / 900)
    x = identify.simulate_drop(with_distributed_inertia(leaf), t, quantity="y_c")
    data = tmp_path / "leaves.csv"
    with data.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "artificial_y_c_m"])
        w.writerows(zip(t, x))
    kt = {}
    for inertia in ("point", "distributed"):
        out = tmp_path / inertia
        assert main(["--data", str(data), "--inertia", inertia, "-o", str(out)]) == 0
        kt[inertia] = load_pair(artificial_yaml=out / "artificial_fitted.yaml").artificial
    assert kt["distributed"].kt_nm_per_rad == pytest.approx(leaf.kt_nm_per_rad, rel=0.01)
    assert kt["point"].kt_nm_per_rad < 0.7 * leaf.kt_nm_per_rad
    assert kt["point"].inertia_kgm2 is None
    assert "(distributed)" in capsys.readouterr().out


def test_missing_columns_are_named(tmp_path, capsys):
    data = tmp_path / "x.csv"
    data.write_text("time,height\n0,1\n")
    assert main(["--data", str(data), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "t_s" in err and "artificial_y_c_m" in err


def test_model_only_drop_reports_the_frequency(tmp_path, capsys):
    assert main(["--leaf", "artificial", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    f = float(out.split("frequency")[1].split("Hz")[0])
    assert 3.4 <= f <= 4.0  # issue 3: artificial leaf 3.5-4 Hz
