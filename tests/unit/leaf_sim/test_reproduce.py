"""reproduce_paper: table, figures, last line REPRODUCED n/m computed from the model."""

import re

import leaf_sim.reproduce as reproduce
from leaf_sim.reproduce import main

# The claims and their verdicts as the default model reproduces them today.
# A change of model, tolerance or claim list must change this table on purpose; new rows
# (flexible laminae, drag) are added here with their verdicts.
CLAIMS = {
    "Fig. 5A: artificial-leaf drop-test frequency": "REPRODUCED",
    "Fig. 5B: natural-leaf drop-test frequency": "REPRODUCED",
    "safety factor m_add/m_l of the petiole (Table 1, tau_U = 0.74 MPa)": "REPRODUCED",
    "the 3 g artificial leaf vs m_add": "REPRODUCED",
    "drag at 10 m/s on the natural lamina, 0.5 rho C_D S U^2 with C_D = 1": "REPRODUCED",
    "the wind alone does not detach the leaf (10 m/s)": "REPRODUCED",
    "Fig. 6: U = 4 m/s: constant contact for every mu, kappa": "REPRODUCED",
    "Fig. 6: U = 10 m/s: the leaves never collide, or A flips": "REPRODUCED",
    "Fig. 6: mu = 1, kappa = 1: constant contact or flip (every U)": "REPRODUCED",
    "Fig. 6: mu = 0.6, kappa = 1: multiple impacts at U = 5, 6, 8": "NOT REPRODUCED",
    "Fig. 6: mu = 0.6, kappa = 0.6: impacts at U = 5, flip at U = 6 and 8": "REPRODUCED",
    # the experiment (Fig. 4B/C) on the flexible model: its laminae stay in contact at 4 m/s
    # (docs/model.md "Reproducing the paper"): not reached today
    "Fig. 4B/C: repeated lamina contact-separation at 5-7 Hz "
    "(U = 4 m/s, mu = kappa = 1, flexible laminae)": "NOT REPRODUCED",
    "Fig. 4B/C: the petioles stay in contact meanwhile "
    "(U = 4 m/s, mu = kappa = 1, flexible laminae)": "NOT REPRODUCED",
    "Fig. 4B: charge per lamina contact "
    "(U = 4 m/s, mu = kappa = 1, flexible laminae, the rig's TENG)": "NOT REPRODUCED",
    "Fig. 4B: voltage per lamina contact "
    "(U = 4 m/s, mu = kappa = 1, flexible laminae, the rig's TENG into 10 MOhm)": "NOT REPRODUCED",
    "Fig. 4B: current spike per lamina contact "
    "(U = 4 m/s, mu = kappa = 1, flexible laminae, the rig's TENG into 10 MOhm)": "NOT REPRODUCED",
}


def test_reproduce_paper_end_to_end(tmp_path, capsys, monkeypatch):
    rows = []
    table = reproduce.print_table
    monkeypatch.setattr(reproduce, "print_table", lambda rs: (rows.extend(rs), table(rs)))
    assert main(["-o", str(tmp_path), "--workers", "2"]) == 0
    assert {r.claim: r.verdict for r in rows} == CLAIMS
    assert len(rows) == len(CLAIMS)  # no claim twice
    out = capsys.readouterr().out.strip().splitlines()
    m = re.fullmatch(r"REPRODUCED (\d+)/(\d+)", out[-1])
    assert m, out[-1]
    n, total = int(m.group(1)), int(m.group(2))
    assert total == len(CLAIMS)
    verdicts = [line for line in out if line.rstrip().endswith("REPRODUCED")]
    assert len(verdicts) == total
    assert n == sum(1 for v in verdicts if not v.rstrip().endswith("NOT REPRODUCED"))
    assert n == sum(v == "REPRODUCED" for v in CLAIMS.values())
    for name in ("drop_tests.png", "flower.png", "sweep.csv"):
        assert (tmp_path / name).stat().st_size > 1000
    assert out[0].startswith("conventions: psi leaf_frame")


def test_reproduce_paper_bad_parameter_file(tmp_path, capsys):
    assert main(["-o", str(tmp_path), "--natural", str(tmp_path / "missing.yaml")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_drag_rows_come_from_the_model_inputs():
    # issue 16: the drag row was fixed arithmetic (rho, C_D, area hard-coded)
    from leaf_sim.params import load_pair

    base = {r.claim: r for r in reproduce.damage_rows(load_pair())}
    big = {
        r.claim: r for r in reproduce.damage_rows(load_pair(overrides={"natural.area_m2": 0.0052}))
    }
    name = "drag at 10 m/s on the natural lamina, 0.5 rho C_D S U^2 with C_D = 1"
    assert base[name].ok and base[name].model.startswith("0.159 N")
    assert not big[name].ok and big[name].model.startswith("0.317 N")  # twice the area
    thin = {
        r.claim: r for r in reproduce.damage_rows(load_pair(overrides={"aero.rho_kg_m3": 0.61}))
    }
    assert not thin[name].ok  # half the air density: 8 g, not the paper's 16 g
    held = "the wind alone does not detach the leaf (10 m/s)"
    assert base[held].ok and "max C_N = 1.45" in base[held].model


def test_bad_lamina_options_are_one_line(tmp_path, capsys):
    assert main(["-o", str(tmp_path), "--lamina-segments", "40"]) == 2
    assert main(["-o", str(tmp_path), "--experiment-duration", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "lamina_segments = 40" in err[0] and "0.5..600" in err[1], err


def test_fig6_compare_reports_changes_and_validity(tmp_path, capsys, monkeypatch):
    import dataclasses

    from leaf_sim.sweep import PAPER_KAPPA, PAPER_MU, PAPER_U, _no_run

    def fake_sweep(us, mus, kas, *, t_end_s, workers, pair):
        out = []
        for u in us:
            for m in mus:
                for k in kas:
                    r = _no_run(u, m, k, t_end_s, "ok", "ok", pair.lamina_model)
                    outcome = "constant_contact" if u == 4 else "flip"
                    if (u, m, k) in ((5, 0.6, 1), (6, 0.6, 1), (8, 0.6, 1), (5, 0.6, 0.6)):
                        outcome = "multiple_impacts"
                    if pair.lamina_model == "flexible" and (u, m, k) == (4, 1.0, 1.0):
                        outcome = "multiple_impacts"  # the one change, valid to 2.5 s
                        r = dataclasses.replace(r, valid_until_s=2.5)
                    else:
                        r = dataclasses.replace(r, valid=True, valid_until_s=t_end_s)
                    out.append(dataclasses.replace(r, outcome=outcome))
        return out

    monkeypatch.setattr(reproduce, "run_sweep", fake_sweep)
    assert main(["-o", str(tmp_path), "--fig6-compare", "--duration", "3"]) == 0
    text = (tmp_path / "fig6_compare.md").read_text()
    assert text == capsys.readouterr().out.split("sweeps in")[0]
    assert "rigid 45/45, flexible 44/45" in text
    rows = {line.split(" | ")[0][2:]: line for line in text.splitlines() if line.startswith("| ")}
    u4 = rows["U = 4 m/s: constant contact for every mu, kappa"]
    assert "| holds | does not hold (1/9 runs left the validity at 2.5-2.5 s) |" in u4
    assert "(4, 1, 1): constant_contact -> multiple_impacts (valid to 2.5 s)" in u4
    mu1 = rows["mu = 1, kappa = 1: constant contact or flip (every U)"]
    assert "| holds | does not hold (1/5 runs left the validity at 2.5-2.5 s) |" in mu1
    assert len(PAPER_U) * len(PAPER_MU) * len(PAPER_KAPPA) == 45
    for name in ("sweep_rigid.csv", "sweep_flexible.csv"):
        assert (tmp_path / name).read_text().count("\n") == 46
