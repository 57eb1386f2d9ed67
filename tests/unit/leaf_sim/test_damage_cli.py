"""`damage_check`: the paper's numbers in the report, pass/fail exit codes."""

from leaf_sim.damage_cli import main


def test_default_prototype_passes_with_the_papers_numbers(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    # d = 3 mm, tau_U = 0.74 MPa -> m_add = 190 g (model_notes sect. 1 table)
    assert "m_add = 190" in out
    assert "RESULT: PASS" in out


def test_a_heavy_device_in_strong_wind_fails(capsys):
    assert main(["--device-mass-g", "150", "--wind", "15"]) == 1
    out = capsys.readouterr().out
    assert "FAIL petiole shear" in out and "RESULT: FAIL" in out


def test_bad_input_names_the_value(capsys):
    assert main(["--d-mm", "-1"]) == 2
    assert "d_m" in capsys.readouterr().err
