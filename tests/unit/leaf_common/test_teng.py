"""TENG circuit against closed forms (contact-mode relations, teng.py docstring)."""

import numpy as np
import pytest

from leaf_common.errors import CommonError
from leaf_common.teng import EPS0, TengCircuit, TengParams, contact_crossings


def test_constant_gap_relaxes_exponentially():
    p = TengParams()
    x = 1e-3
    dt = 1e-6
    c = TengCircuit(p, dt, q0=0.0)
    q, i, v = c.step(np.full(2000, x))
    qsc = p.area_m2 * p.sigma_c_m2 * x / (p.d0_m + x)
    tau = p.area_m2 * EPS0 * p.load_ohm / (p.d0_m + x)
    t = dt * np.arange(1, 2001)
    # exact for a held gap: the integrator is the closed form, so only rounding remains
    assert q == pytest.approx(qsc * (1 - np.exp(-t / tau)), rel=1e-9, abs=1e-22)
    assert v == pytest.approx(i * p.load_ohm)


def test_slow_motion_follows_short_circuit_charge():
    p = TengParams()
    dt = 1e-5
    t = np.arange(0, 1, dt)
    gap = 2e-3 * (1 + np.sin(2 * np.pi * t)) / 2
    q, _, _ = TengCircuit(p, dt).step(gap)
    # RC <= 0.9 ms << 1 s period: lag error ~ RC * dQsc/dt, below 1 % of S sigma
    assert q == pytest.approx(p.q_sc(gap), abs=0.01 * p.area_m2 * p.sigma_c_m2)


def test_default_magnitudes_match_the_paper():
    p = TengParams()
    assert p.area_m2 * p.sigma_c_m2 == pytest.approx(0.9e-9)  # ~0.9 nC per contact (paper)


def test_crossings():
    t = np.linspace(0, 1, 11)
    gap = np.array([1, 1, 0, 0, 1, 1, 1, -0.5, 0, 2, 2], dtype=float)
    kinds = [k for _, k in contact_crossings(t, gap)]
    assert kinds == ["impact", "separation", "impact", "separation"]


def test_bad_parameters():
    with pytest.raises(CommonError, match="sigma_c_m2=-1"):
        TengParams(sigma_c_m2=-1)
    with pytest.raises(CommonError, match="dt_s=1.0"):
        TengCircuit(TengParams(), 1.0)
