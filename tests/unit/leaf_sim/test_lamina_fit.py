"""drop_test --lamina flexible --data: the lamina's EI (and damping) with the petiole's Kt and R
from tracked base/centre/tip markers (leaf_sim.lamina_fit), judged on a drop the fit did not
generate: 8 hinges (the fit assumes 3), 0.3 mm Gaussian marker noise, 3 % of the frames lost,
other leaves' markers in the file, a natural lamina softer than the YAML's prior.

Measured (2 s at 900 fps, same truth): EI -5 % (the 3-hinge chain's discretisation: its tip
deflection alone is 2.5 % low), Kt -0.8 %, R -2 %, damping ratio -36 % (a hinge's damping ratio
means a different modal damping at another hinge count); the 1-sigma from the Jacobian
(0.04 % on EI) does not cover the discretisation bias, which docs/model.md states.
"""

import csv
import dataclasses

import numpy as np
import yaml

from leaf_sim import drop_cli
from leaf_sim import lamina_fit as lf

TRUE_EI = 1.6e-4  # the YAML's prior is 2.5e-4


def _write_tracks(path, t, mk, rng):
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "t_s", "marker", "x_px", "y_px", "valid", "x_mm", "y_mm"])
        for i, ti in enumerate(t):
            for j, part in enumerate(lf.MARKERS):
                x, y = mk[i, j] * 1e3
                lost = not np.isfinite(x)
                w.writerow(
                    [i, f"{ti:.6f}", f"natural_{part}", 0, 0, int(not lost)]
                    + (["nan", "nan"] if lost else [f"{x:.4f}", f"{y:.4f}"])
                )
            w.writerow([i, f"{ti:.6f}", "artificial_tip", 0, 0, 1, "12.0", "-3.0"])


def test_lamina_fit_recovers_ei_and_petiole_from_a_finer_noisier_drop(tmp_path, capsys):
    _, leaf = drop_cli.load_leaf("natural", None)
    # the packaged (rigid model's) petiole, as the tolerances below were measured on it; the
    # CLI is told so with --uncalibrated (its default start: the flexible calibration)
    leaf = dataclasses.replace(leaf, flexible_calibration={})
    truth = lf._with(
        leaf,
        np.array([TRUE_EI, 0.08, 1.2 * leaf.kt_nm_per_rad, 0.8 * leaf.damping_nms_per_rad]),
    )
    t = np.arange(0.0, 1.5, 1.0 / 450)
    mk = lf.drop_markers(truth, t, segments=8)
    rng = np.random.default_rng(7)
    mk = mk + rng.normal(0.0, 0.3e-3, mk.shape)
    mk[rng.random(t.size) < 0.03] = np.nan
    data = tmp_path / "tracks.csv"
    _write_tracks(data, t, mk, rng)
    out = tmp_path / "out"
    code = drop_cli.main(
        ["--leaf", "natural", "--lamina", "flexible", "--uncalibrated", "--data", str(data)]
        + ["-o", str(out)]
    )
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "ei_nm2" in printed and "+-" in printed
    y = yaml.safe_load((out / "natural_fitted.yaml").read_text())
    ei = y["lamina"]["ei_nm2"]
    assert ei["source"] == "fitted" and "tracks.csv" in ei["note"] and "1-sigma" in ei["note"]
    assert abs(ei["value"] / TRUE_EI - 1) <= 0.10  # measured -5 %
    assert abs(y["kt_nm_per_rad"]["value"] / truth.kt_nm_per_rad - 1) <= 0.03
    r = y["damping_nms_per_rad"]["value"] / truth.damping_nms_per_rad
    assert 0.9 <= r <= 1.1
    zeta = y["lamina"].get("damping_ratio", {}).get("value")
    assert zeta is not None and 0.5 <= zeta / 0.08 <= 1.5  # biased by the hinge count
    assert (out / "drop_test.png").exists()
    # the file is a leaf YAML the model loads (ranges checked), with the fitted lamina
    from leaf_sim.laminate import lamina_ei
    from leaf_sim.params import load_pair

    got = load_pair(natural_yaml=out / "natural_fitted.yaml").natural
    assert lamina_ei(got) == ei["value"] and got.kt_nm_per_rad == y["kt_nm_per_rad"]["value"]


def test_a_csv_without_markers_is_one_clear_line(tmp_path, capsys):
    bad = tmp_path / "leaves.csv"
    bad.write_text("t_s,natural_y_c_m\n0.0,0.01\n")
    code = drop_cli.main(["--leaf", "natural", "--lamina", "flexible", "--data", str(bad)])
    err = capsys.readouterr().err
    assert code == 2
    assert "tracks.csv with columns" in err and err.count("\n") == 1
