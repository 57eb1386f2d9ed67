"""leaf_sim.flex_calibration: the flexible model's own petiole values (the leaf YAMLs'
flexible_calibration), used by lamina_model = flexible only; the rigid model is untouched."""

import dataclasses
import math

import numpy as np
import pytest

from leaf_sim import flex_calibration as fc
from leaf_sim.assemble import effective_leaves
from leaf_sim.errors import ModelError
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate


def _bare(pair):
    return dataclasses.replace(
        pair,
        natural=dataclasses.replace(pair.natural, flexible_calibration={}),
        artificial=dataclasses.replace(pair.artificial, flexible_calibration={}),
    )


def test_the_packaged_calibration_changes_the_film_and_the_petiole_once():
    pair = load_pair()
    art, nat = pair.artificial, pair.natural
    assert set(art.flexible_calibration) == {"e_pa", "damping_nms_per_rad"}
    assert set(nat.flexible_calibration) == {"d_m", "damping_nms_per_rad"}
    a = fc.calibrated(art)
    e = art.flexible_calibration["e_pa"]
    assert a.petiole["e_pa"] == e and a.flexible_calibration == {}
    # one PET film: the lamina's PET layer takes the same modulus, the others keep theirs
    layers = {ly["name"]: ly["e_pa"] for ly in a.lamina["layers"]}
    assert layers["PET"] == e and layers["silicone"] == 3.6e6
    assert a.kt_nm_per_rad > 2 * art.kt_nm_per_rad  # Kt through the NMSA at the higher E
    assert fc.calibrated(a) == a  # applying twice changes nothing
    n = fc.calibrated(nat)
    assert n.petiole["d_m"] == nat.flexible_calibration["d_m"] and n.petiole["e_pa"] == 20e6
    no_cal = dataclasses.replace(art, flexible_calibration={})
    assert fc.calibrated(no_cal) is no_cal


def test_rigid_model_never_reads_it_and_flexible_applies_it_before_kappa():
    pair, bare = load_pair(), _bare(load_pair())
    for got, want in zip(effective_leaves(pair), effective_leaves(bare)):
        assert dataclasses.replace(got, flexible_calibration={}) == want
    a, b = simulate(pair, 2.0), simulate(bare, 2.0)
    assert np.array_equal(a.phi, b.phi) and a.n_steps == b.n_steps  # bit-identical
    flex = dataclasses.replace(pair, lamina_model="flexible", kappa=0.6)
    art = effective_leaves(flex)[1]
    cal = pair.artificial.flexible_calibration
    assert art.kt_nm_per_rad == pytest.approx(0.6 * fc.calibrated(pair.artificial).kt_nm_per_rad)
    assert art.damping_nms_per_rad == cal["damping_nms_per_rad"]


def test_an_override_of_the_petiole_replaces_the_calibrated_one():
    flex = {"lamina_model": "flexible"}
    mine = effective_leaves(load_pair(overrides={**flex, "artificial.petiole.e_pa": 4e9}))[1]
    rigid = effective_leaves(load_pair(overrides={"artificial.petiole.e_pa": 4e9}))[1]
    assert mine.kt_nm_per_rad == rigid.kt_nm_per_rad  # what the user sets is what runs
    cal = load_pair().artificial.flexible_calibration
    assert mine.damping_nms_per_rad == cal["damping_nms_per_rad"]  # not overridden: kept
    kt = effective_leaves(load_pair(overrides={**flex, "natural.kt_nm_per_rad": 5e-3}))[0]
    assert kt.kt_nm_per_rad == 5e-3


@pytest.mark.parametrize(
    "cal, text",
    [
        ({"e_modulus": 1e9}, "unknown key(s) ['e_modulus']"),
        ({"d_m": 0.5}, "flexible_calibration.d_m = 0.5 m is out of range"),
        ({"kt_nm_per_rad": 1e-3, "d_m": 4e-3}, "not both"),
    ],
)
def test_a_bad_calibration_entry_is_one_clear_line(cal, text):
    with pytest.raises(ModelError) as exc:
        load_pair(overrides={"natural.flexible_calibration": cal})
    assert text in str(exc.value) and "\n" not in str(exc.value)


def test_the_fit_matches_frequency_and_decrement(monkeypatch):
    """The solver logic on a cheap stand-in for the flexible drop: a damped oscillator whose
    frequency and decay follow Kt and R (J fixed), fitted from a start 40 % / 50 % off."""
    import leaf_sim.flex_drop as fd

    j = 1.2e-5

    def oscillator(leaf, t, **_):
        w0 = math.sqrt(leaf.kt_nm_per_rad / j)
        a = leaf.damping_nms_per_rad / (2 * j)
        return -0.01 * np.exp(-a * t) * np.cos(math.sqrt(w0**2 - a**2) * t)

    monkeypatch.setattr(fd, "simulate_drop_flexible", oscillator)
    leaf = dataclasses.replace(effective_leaves(load_pair())[1], flexible_calibration={})
    truth = dataclasses.replace(leaf, kt_nm_per_rad=6e-3, damping_nms_per_rad=6e-5)
    t = np.arange(0.0, 2.0, 1 / 450)
    start = dataclasses.replace(leaf, kt_nm_per_rad=3.6e-3, damping_nms_per_rad=3e-5)
    fit = fc.fit_flexible_drop(t, oscillator(truth, t), start, which="kt_nm_per_rad")
    assert fit.success, fit.message
    assert fit.kt_nm_per_rad == pytest.approx(6e-3, rel=2e-3)
    assert fit.damping_nms_per_rad == pytest.approx(6e-5, rel=1e-2)
    # sensitivity: Kt ~ f^2, so 1 % in frequency is ~2 % in Kt
    assert fit.extra_std / fit.extra_value == pytest.approx(0.02, rel=0.1)


def test_the_ito_strain_of_a_flexible_run_uses_its_calibrated_petiole():
    from leaf_sim.sweep import ito_strain_table

    pair = load_pair()
    e = pair.artificial.flexible_calibration["e_pa"]
    flex = ito_strain_table(dataclasses.replace(pair, lamina_model="flexible"))
    art = dataclasses.replace(pair.artificial, petiole={**pair.artificial.petiole, "e_pa": e})
    same = ito_strain_table(dataclasses.replace(pair, artificial=art))  # 12 GPa: beyond PET
    rigid = ito_strain_table(pair)
    assert np.array_equal(flex[0], same[0]) and np.array_equal(flex[1], same[1])
    assert not np.array_equal(flex[1], rigid[1])


def test_a_flexible_run_is_valid_within_its_calibrated_petioles_tables():
    from leaf_sim import validity

    pair = load_pair()
    flex = validity.ranges(dataclasses.replace(pair, lamina_model="flexible"))
    m = validity.MARGIN_RAD
    for got, leaf in zip(flex, (pair.natural, pair.artificial)):
        lo, hi = fc.calibrated(leaf).theta_e.range_rad
        assert got == (lo - m, hi + m)
    # the calibrated natural petiole sags less: a narrower table than the packaged one
    rigid = validity.ranges(pair)
    assert rigid[0][0] < flex[0][0] and flex[0][1] < rigid[0][1]
