"""Parameters as data: defaults load with units/sources, bad values are refused clearly."""

import math

import pytest
import yaml

from leaf_sim.errors import ModelError
from leaf_sim.params import load_pair


def test_defaults_load_and_every_yaml_value_has_unit_and_source():
    from importlib import resources

    pair = load_pair()
    assert pair.artificial.mass_kg == pytest.approx(3.0e-3)  # paper: 3 g
    assert pair.natural.area_m2 == pytest.approx(0.0026)  # paper: 0.13 x 0.02 m
    for name in ("natural_oleander.yaml", "artificial_prototype.yaml", "model_defaults.yaml"):
        data = yaml.safe_load(resources.files("leaf_sim").joinpath("data", name).read_text())

        _walk(data, name + ":")


def _walk(d: dict, path: str) -> None:
    for k, v in d.items():
        if isinstance(v, dict) and "value" in v:
            # issue 16 adds found / inferred / fitted (lamina data, drop-test fits)
            src = v.get("source")
            assert "unit" in v and (
                src in ("paper", "notes-inferred", "calibrated", "found", "inferred", "fitted")
                # the flexible model's calibration names the fit and its command
                or src.startswith("fitted: Fig. 5 drop test, flexible model, ros2 run leaf_sim ")
            ), f"{path}{k}"
        elif isinstance(v, dict):
            _walk(v, f"{path}{k}.")


def test_petiole_stiffness_matches_notes_table():
    # notes sect. 8: E_PET 3.5 GPa -> Kt 1.65e-3, 4.5 GPa -> 2.15e-3; natural d=3, lP=5 -> 3.7e-3
    # (tolerance 3 %: the notes' elastica vs the corotational NMSA, notes sect. 10 "3-4 digits")
    p35 = load_pair(overrides={"artificial.petiole.e_pa": 3.5e9})
    p45 = load_pair(overrides={"artificial.petiole.e_pa": 4.5e9})
    assert p35.artificial.kt_nm_per_rad == pytest.approx(1.65e-3, rel=0.03)
    assert p45.artificial.kt_nm_per_rad == pytest.approx(2.15e-3, rel=0.03)
    assert p45.natural.kt_nm_per_rad == pytest.approx(3.7e-3, rel=0.03)
    # thetaE slope ~1.7 (notes sect. 8: dthE/dphi = 1.69-1.72 at equilibrium), 5 %
    te = p45.artificial.theta_e
    phi_eq = math.radians(-26.9)
    slope = (te(phi_eq + 1e-4) - te(phi_eq - 1e-4)) / 2e-4
    assert slope == pytest.approx(1.71, rel=0.05)


@pytest.mark.parametrize(
    "key,value,fragment",
    [
        ("artificial.mass_kg", -1e-3, "artificial.mass_kg"),
        ("natural.lever_m", 0.0, "natural.lever_m"),
        ("wind.speed_mps", float("nan"), "wind.speed_mps"),
        ("artificial.petiole.e_pa", 50e9, "artificial.petiole.e_pa"),
        ("mu", 0.0, "mu"),
        ("wind.psi_convention", "sideways", "wind.psi_convention"),
    ],
)
def test_bad_values_name_parameter_value_and_range(key, value, fragment):
    with pytest.raises(ModelError) as exc:
        load_pair(overrides={key: value})
    msg = str(exc.value)
    assert fragment in msg
    assert ("allowed" in msg) or ("choose one of" in msg)
    assert repr(value) in msg or str(value) in msg


def test_unknown_override_key_is_refused():
    with pytest.raises(ModelError, match="unknown field 'mas_kg'"):
        load_pair(overrides={"artificial.mas_kg": 1e-3})


def test_missing_file_and_bad_yaml(tmp_path):
    with pytest.raises(ModelError, match="does not exist"):
        load_pair(natural_yaml=tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("mass_kg: [1, 2\n")
    with pytest.raises(ModelError, match="not valid YAML"):
        load_pair(natural_yaml=bad)
    partial = tmp_path / "partial.yaml"
    partial.write_text("name: x\nmass_kg: {value: 1.0e-3, unit: kg, source: paper}\n")
    with pytest.raises(ModelError, match="partial.yaml|natural: missing key"):
        load_pair(natural_yaml=partial)


def test_replace_keeps_validation():
    pair = load_pair()
    assert pair.replace({"mu": 0.6}).mu == 0.6
    with pytest.raises(ModelError, match="kappa"):
        pair.replace({"kappa": -1})


def test_replace_recomputes_petiole_stiffness_and_respects_a_given_kt():
    pair = load_pair()
    stiffer = pair.replace({"artificial.petiole.e_pa": 5.0e9})
    # Kt ~ E at fixed load shape; with the gravity geometry change ~ +30 % for 3.75 -> 5 GPa
    assert stiffer.artificial.kt_nm_per_rad > 1.2 * pair.artificial.kt_nm_per_rad
    assert pair.replace({"mu": 0.6}).artificial.kt_nm_per_rad == pair.artificial.kt_nm_per_rad
    given = pair.replace({"artificial.kt_nm_per_rad": 2.0e-3})
    assert given.artificial.kt_nm_per_rad == 2.0e-3
    assert given.artificial.stiffness_source == "table"
