"""leaf_sim.flex_drop: the drop test with a flexible lamina; drop_test --lamina flexible."""

import dataclasses

import numpy as np
import pytest

from leaf_sim.assemble import effective_leaves
from leaf_sim.drop_cli import main
from leaf_sim.flex_drop import simulate_drop_flexible
from leaf_sim.identify import natural_frequency_hz, simulate_drop
from leaf_sim.laminate import blade, with_distributed_inertia
from leaf_sim.params import load_pair

T = np.arange(0.0, 1.5, 1e-3)


@pytest.fixture(scope="module")
def art():
    # the packaged petiole as the rigid model has it (its flexible_calibration dropped)
    return dataclasses.replace(effective_leaves(load_pair())[1], flexible_calibration={})


def test_a_stiff_lamina_drops_as_the_rigid_leaf_with_its_distributed_inertia(art):
    lam = dict(art.lamina, ei_nm2=1e4 * blade(art).ei_nm2, damping_ratio=0.0)
    stiff = dataclasses.replace(art, lamina=lam, lever_m=blade(art).centroid_m())
    y_flex = simulate_drop_flexible(stiff, T)
    y_rigid = simulate_drop(with_distributed_inertia(stiff), T, quantity="y_c")
    assert np.max(np.abs(y_flex - y_rigid)) < 2e-4 * np.ptp(y_rigid) + 1e-6
    phi = simulate_drop_flexible(stiff, T, quantity="phi")
    assert np.max(np.abs(phi - simulate_drop(with_distributed_inertia(stiff), T))) < 1e-3


def test_the_bending_lamina_swings_slower(art):
    f_flex = natural_frequency_hz(T, simulate_drop_flexible(art, T))
    f_jp = natural_frequency_hz(T, simulate_drop(with_distributed_inertia(art), T, quantity="y_c"))
    assert f_flex < f_jp < natural_frequency_hz(T, simulate_drop(art, T, quantity="y_c"))


def test_drop_test_cli_flexible(tmp_path, capsys):
    assert main(["--lamina", "flexible", "--duration", "1", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "model drop (flexible lamina): frequency" in out
    assert (tmp_path / "drop_test.png").stat().st_size > 1000
    assert main(["--lamina", "flexible", "--data", "x.csv", "-o", str(tmp_path)]) == 2
    assert main(["--lamina", "flexible", "--lamina-segments", "1", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # --data with --lamina flexible is the lamina fit (test_lamina_fit.py): a missing file
    assert len(err) == 2 and "no such file" in err[0] and "2..12" in err[1], err


def test_the_flexible_calibration_brings_the_drops_into_fig5_and_leaves_rigid_alone():
    from leaf_sim.reproduce import drop_rows

    pair = load_pair()
    flex = drop_rows(dataclasses.replace(pair, lamina_model="flexible"), None)
    assert [r.ok for r in flex] == [True, True], [r.model for r in flex]
    # the rigid rows are those of the YAMLs without the section (Eq. 1 never reads it)
    bare = dataclasses.replace(
        pair,
        natural=dataclasses.replace(pair.natural, flexible_calibration={}),
        artificial=dataclasses.replace(pair.artificial, flexible_calibration={}),
    )
    assert [r.model for r in drop_rows(pair, None)] == [r.model for r in drop_rows(bare, None)]
    # and without it the flexible drops are far outside (2.72 / 3.45 Hz)
    low = drop_rows(dataclasses.replace(bare, lamina_model="flexible"), None)
    assert not any(r.ok for r in low), [r.model for r in low]
