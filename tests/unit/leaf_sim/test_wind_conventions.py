"""Eq. 2 conventions: psi0 at the start in both readings of Eq. S5, the moment arm option."""

import math

import numpy as np
import pytest

from leaf_sim.params import load_pair
from leaf_sim.solver import Stepper, simulate


@pytest.mark.parametrize("convention", ["fixed", "leaf_frame"])
@pytest.mark.parametrize("side", ["tip", "stem"])
def test_initial_angle_of_attack_is_psi0(convention, side):
    # paper: psi0_N = 6 deg, psi0_A = 12 deg between each leaf and the flow at the start
    pair = load_pair(
        overrides={
            "wind.psi_convention": convention,
            "wind.wind_from": side,
            "wind.speed_mps": 6.0,
        }
    )
    s = Stepper(pair).state_at(0.0)
    assert np.degrees(s["psi"]) == pytest.approx([6.0, 12.0], abs=1e-9)
    assert np.all(s["wind_moment_nm"] > 0)  # air on the lower faces: lifts both leaves


def test_leaf_frame_psi_depends_only_on_phi_dot():
    # leaf-frame reading: a leaf at rest sees psi0 whatever its angle
    pair = load_pair(overrides={"wind.speed_mps": 6.0})
    for phi_a in (-0.4, 0.0, 0.3):
        s = Stepper(pair, y0=np.array([0.6, phi_a, 0.0, 0.0])).state_at(0.0)
        assert math.degrees(s["psi"][1]) == pytest.approx(12.0, abs=1e-9)
    # rising (phi' > 0) makes the relative air come more from above: psi decreases
    s = Stepper(pair, y0=np.array([0.6, 0.0, 0.0, 2.0])).state_at(0.0)
    assert math.degrees(s["psi"][1]) < 12.0


def test_explicit_shared_direction():
    pair = load_pair(
        overrides={
            "wind.psi_convention": "fixed",
            "wind.speed_mps": 6.0,
            "wind.direction_rad": math.pi,
        }
    )  # air moving in -x
    s = Stepper(pair, y0=np.array([0.6, 0.0, 0.0, 0.0])).state_at(0.0)
    # at rest, air along -x meets a lamina at angle thE from the tip side: psi = +thE (folded),
    # for both leaves; the natural leaf's tip is down here (thE < 0), so the air is on its upper
    # face (psi < 0) and pushes it down
    assert s["psi"] == pytest.approx(s["theta_e"], abs=1e-9)
    assert s["theta_e"][0] < -0.1 and s["wind_moment_nm"][0] < 0


def test_exact_moment_arm_adds_the_petiole_chord():
    base = {"wind.speed_mps": 6.0, "wind.gust_amplitude": 0.0}
    a = simulate(load_pair(overrides=base), 0.0)
    b = simulate(load_pair(overrides={**base, "aero.moment_arm": "exact"}), 0.0)
    pair = load_pair()
    for j, leaf in enumerate((pair.natural, pair.artificial)):
        phi, th = a.phi[0, j], a.theta_e[0, j]
        ratio = (leaf.lever_m + leaf.petiole_chord_m * math.cos(phi - th)) / leaf.lever_m
        assert b.wind_moment_nm[0, j] / a.wind_moment_nm[0, j] == pytest.approx(ratio, rel=1e-12)


@pytest.mark.parametrize("model", ["sine", "kpkv"])
def test_wind_moment_at_rest_is_eq2(model):
    # at rest Vr = U~(0) = U and psi = psi0: M = 0.5 rho S l U^2 CN(psi0) exactly (Eq. 2)
    from leaf_sim.aero import cn_array, helmbold_kp

    pair = load_pair(overrides={"wind.speed_mps": 6.0, "aero.model": model})
    s = Stepper(pair).state_at(0.0)
    a = pair.aero
    for j, leaf in enumerate((pair.natural, pair.artificial)):
        width = leaf.area_m2 / leaf.lamina_length_m
        kp = helmbold_kp(width**2 / leaf.area_m2)
        c = cn_array(
            [leaf.psi0_rad], model, cn90=a.cn90, kp=kp, kv=a.kv, alpha_m_deg=a.alpha_m_deg
        )[0]
        expected = 0.5 * a.rho_kg_m3 * leaf.area_m2 * leaf.lever_m * 6.0**2 * c
        assert s["wind_moment_nm"][j] == pytest.approx(expected, rel=1e-12)
