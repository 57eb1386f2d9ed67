"""reproduce_paper: table, figures, last line REPRODUCED n/m computed from the model."""

import re

from leaf_sim.reproduce import main


def test_reproduce_paper_end_to_end(tmp_path, capsys):
    assert main(["-o", str(tmp_path), "--workers", "2"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    m = re.fullmatch(r"REPRODUCED (\d+)/(\d+)", out[-1])
    assert m, out[-1]
    n, total = int(m.group(1)), int(m.group(2))
    assert total == 10  # 2 drop tests + 3 damage figures + 5 Fig. 6 statements
    verdicts = [line for line in out if line.rstrip().endswith("REPRODUCED")]
    assert len(verdicts) == total
    assert n == sum(1 for v in verdicts if not v.rstrip().endswith("NOT REPRODUCED"))
    assert n >= 8  # drop tests, damage, and >= 4 Fig. 6 statements (docs/model.md)
    for name in ("drop_tests.png", "flower.png", "sweep.csv"):
        assert (tmp_path / name).stat().st_size > 1000
    assert out[0].startswith("conventions: psi leaf_frame")


def test_reproduce_paper_bad_parameter_file(tmp_path, capsys):
    assert main(["-o", str(tmp_path), "--natural", str(tmp_path / "missing.yaml")]) == 2
    assert "does not exist" in capsys.readouterr().err
