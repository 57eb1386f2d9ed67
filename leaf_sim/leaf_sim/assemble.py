"""From PairParams to the numeric parameter vector, damping R and the start state."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from leaf_sim import dynamics as d
from leaf_sim import turbulence
from leaf_sim.aero import MODEL_KPKV, MODEL_SINE, helmbold_kp
from leaf_sim.contact import contact_damping, touching, wrap_angle
from leaf_sim.equilibrium import continuation
from leaf_sim.errors import ModelError
from leaf_sim.params import LeafParams, PairParams
from leaf_sim.wind import MODE_CONSTANT, MODE_GUST, MODE_SERIES, MODE_TURBULENT, WindSeries


def effective_leaves(pair: PairParams) -> tuple[LeafParams, LeafParams]:
    """(natural, artificial) with mu applied to m_A and kappa to Kt_A (Eq. 7); the flexible
    model's leaves with their flexible_calibration first (leaf_sim.flex_calibration)."""
    import dataclasses

    if pair.lamina_model == "flexible":
        from leaf_sim.flex_calibration import calibrated

        g = pair.gravity_mps2
        pair = dataclasses.replace(
            pair, natural=calibrated(pair.natural, g), artificial=calibrated(pair.artificial, g)
        )
    a = pair.artificial
    r_a = damping_r(pair, a)  # R stays that of the prototype: the sweep changes m and Kt only
    art = dataclasses.replace(
        a,
        mass_kg=a.mass_kg * pair.mu,
        kt_nm_per_rad=a.kt_nm_per_rad * pair.kappa,
        damping_nms_per_rad=r_a,
        inertia_kgm2=None if a.inertia_kgm2 is None else a.inertia_kgm2 * pair.mu,
    )
    nat = dataclasses.replace(pair.natural, damping_nms_per_rad=damping_r(pair, pair.natural))
    return nat, art


def leaf_equilibrium(leaf: LeafParams, g: float) -> float:
    """phi_eq of one leaf alone: Kt (phi - phi0) + m g l cos thE(phi) = 0 (nearest phi0)."""
    mgl = leaf.mass_kg * g * leaf.lever_m

    def f(phi: float) -> float:
        return leaf.kt_nm_per_rad * (phi - leaf.theta_e.phi0_rad) + mgl * math.cos(
            float(leaf.theta_e(phi))
        )

    phi0 = leaf.theta_e.phi0_rad
    if mgl == 0.0 or f(phi0) == 0.0:
        return phi0
    # gravity pulls down: the root lies below phi0; scan downward for the first sign change
    a, fa = phi0, f(phi0)
    for k in range(1, 200):
        b = phi0 - 0.02 * k
        fb = f(b)
        if (fa > 0) != (fb > 0):
            return brentq(f, b, a, xtol=1e-12)
        a, fa = b, fb
    raise ModelError(f"{leaf.name}: no static equilibrium found below phi0 = {phi0:g} rad")


def k_eff(leaf: LeafParams, g: float, phi: float) -> float:
    """Linearised stiffness d/dphi [Kt (phi - phi0) + m g l cos thE] at phi."""
    eps = 1e-6
    dth = (float(leaf.theta_e(phi + eps)) - float(leaf.theta_e(phi - eps))) / (2 * eps)
    return (
        leaf.kt_nm_per_rad
        - leaf.mass_kg * g * leaf.lever_m * math.sin(float(leaf.theta_e(phi))) * dth
    )


def damping_r(pair: PairParams, leaf: LeafParams) -> float:
    """R: given, or R = 2 zeta sqrt(K_eff Jt) about the leaf's own equilibrium (notes sect. 8)."""
    if leaf.damping_nms_per_rad is not None:
        return leaf.damping_nms_per_rad
    phi = leaf_equilibrium(leaf, pair.gravity_mps2)
    k = max(k_eff(leaf, pair.gravity_mps2, phi), 1e-12)
    return 2.0 * leaf.damping_ratio * math.sqrt(k * leaf.jt_kgm2)


def _fill_leaf(p: np.ndarray, o: int, leaf: LeafParams, side: float, pair: PairParams) -> None:
    te = leaf.theta_e
    p[o + d.L_M] = leaf.mass_kg
    p[o + d.L_JT] = leaf.jt_kgm2
    p[o + d.L_L] = leaf.lever_m
    p[o + d.L_LP] = leaf.petiole_chord_m
    p[o + d.L_S] = leaf.area_m2
    p[o + d.L_R] = leaf.damping_nms_per_rad
    p[o + d.L_KT] = leaf.kt_nm_per_rad
    p[o + d.L_PHI0] = te.phi0_rad
    p[o + d.L_C0 : o + d.L_C3 + 1] = te.coeffs
    p[o + d.L_LO], p[o + d.L_HI] = te.range_rad
    p[o + d.L_BETA_REL] = math.atan2(math.sin(leaf.psi0_rad), side * math.cos(leaf.psi0_rad))
    width = leaf.area_m2 / leaf.lamina_length_m
    # aspect ratio with the flow along the leaf (notes sect. 2): AR = b^2 / S
    p[o + d.L_KP] = helmbold_kp(width**2 / leaf.area_m2)


def pack(pair: PairParams, series: WindSeries | None = None) -> tuple[np.ndarray, ...]:
    """(p, ts, us, nat, art): parameter vector and wind table for the compiled model."""
    nat, art = effective_leaves(pair)
    p = np.zeros(d.N_PARAMS)
    side = -1.0 if pair.wind.wind_from == "tip" else 1.0
    _fill_leaf(p, 0, nat, side, pair)
    _fill_leaf(p, d.LEAF_BLOCK, art, side, pair)
    a, w, c = pair.aero, pair.wind, pair.contact
    p[d.G_RHO] = a.rho_kg_m3
    p[d.G_G] = pair.gravity_mps2
    p[d.G_AERO] = MODEL_SINE if a.model == "sine" else MODEL_KPKV
    p[d.G_ALPHA_M] = math.radians(a.alpha_m_deg)
    p[d.G_CN90] = a.cn90
    p[d.G_KV] = a.kv
    set_wind(p, w.speed_mps, w.gust_amplitude, w.gust_period_s, series is not None)
    turb = None
    if series is None and w.turbulence_intensity > 0.0 and w.speed_mps > 0.0:
        turb = turbulence.modes(
            w.turbulence_intensity,
            w.turbulence_length_scale_m,
            w.speed_mps,
            spectrum=w.turbulence_spectrum,
            seed=w.turbulence_seed,
            cutoff_hz=w.turbulence_cutoff_hz,
            n_modes=w.turbulence_modes,
        )
        p[d.G_WMODE] = MODE_TURBULENT
    p[d.G_PSIMODE] = d.PSI_LEAF if w.psi_convention == "leaf_frame" else d.PSI_FIXED
    p[d.G_ARM] = 0.0 if a.moment_arm == "paper" else 1.0
    p[d.G_KC] = c.kc_nm_per_rad
    p[d.G_CC] = contact_damping(c.kc_nm_per_rad, art.jt_kgm2, nat.jt_kgm2, c.damping_ratio)
    p[d.G_CONTACT] = 1.0 if c.enabled else 0.0
    p[d.G_DIRFIX] = np.nan if w.direction_rad is None else w.direction_rad
    # gap_m = (gamma_A - gamma_N) * r_ref with r_ref = |O C_A| of the unloaded artificial leaf
    p[d.G_RREF] = art.petiole_chord_m + art.lever_m
    if turb is not None:
        ts, us = turb.omega, np.concatenate([turb.amplitude, turb.phase])
    elif series is None:
        ts, us = np.zeros(1), np.zeros(1)
    else:
        ts, us = series.t_s, series.speed_mps
    return p, ts, us, nat, art


def set_wind(p: np.ndarray, speed: float, amp: float, period: float, series: bool) -> None:
    p[d.G_U] = speed
    p[d.G_A] = amp
    p[d.G_T] = period
    if series:
        p[d.G_WMODE] = MODE_SERIES
    else:
        p[d.G_WMODE] = MODE_GUST if amp != 0.0 else MODE_CONSTANT


def freeze_wind_direction(p: np.ndarray, y: np.ndarray) -> None:
    """Fixed convention: w_hat from psi0 and each leaf's lamina angle at the start state."""
    for j in range(2):
        o = j * d.LEAF_BLOCK
        if math.isnan(p[d.G_DIRFIX]):
            th = d.theta_e(y[j], p, o)[0]
            p[o + d.L_BETA_FIX] = th + p[o + d.L_BETA_REL]
        else:
            p[o + d.L_BETA_FIX] = p[d.G_DIRFIX]


def start_state(pair: PairParams, p: np.ndarray, nat: LeafParams, art: LeafParams) -> np.ndarray:
    """'unloaded': both at phi0 at rest; 'equilibrium': static rest of the pair without wind."""
    if pair.start == "unloaded":
        return np.array([nat.theta_e.phi0_rad, art.theta_e.phi0_rad, 0.0, 0.0])
    g = pair.gravity_mps2
    y = np.array([leaf_equilibrium(nat, g), leaf_equilibrium(art, g), 0.0, 0.0])
    if p[d.G_CONTACT] == 0.0 or not touching(d.penetration(y, p)):
        return y
    return np.array([*pair_rest(p, y[:2]), 0.0, 0.0])


def pair_rest(p: np.ndarray, free_rest: np.ndarray) -> np.ndarray:
    """[phi_N, phi_A] of the pair resting in contact, from the leaves' own rest positions
    (leaf_sim.equilibrium: the contact stiffness ramped 0 -> kc on the smooth active-contact
    equations). ModelError naming the petiole if there is none with the leaves in contact."""
    scale = np.array(
        [
            p[d.L_M] * p[d.G_G] * p[d.L_L],
            p[d.LEAF_BLOCK + d.L_M] * p[d.G_G] * p[d.LEAF_BLOCK + d.L_L],
        ]
    )
    if not np.all(scale > 0):  # no gravity: nothing presses the leaves together
        return np.asarray(free_rest, dtype=float)

    def residual(x: np.ndarray, lam: float) -> np.ndarray:
        mom_n, g_n, dg_n = _static_moment(x[0], p, 0)
        mom_a, g_a, dg_a = _static_moment(x[1], p, d.LEAF_BLOCK)
        mc = lam * p[d.G_KC] * wrap_angle(g_n - g_a)  # contact kept active: smooth
        return np.array([(mom_n - mc * dg_n) / scale[0], (mom_a + mc * dg_a) / scale[1]])

    x = continuation(residual, free_rest)
    delta = d.penetration(np.array([x[0], x[1], 0.0, 0.0]), p)
    if not touching(delta):
        raise ModelError(
            f"no static contact equilibrium of the pair: the path ends with the "
            f"leaves apart (penetration {delta:.3g} rad) although they overlap "
            f"at their own rest positions"
        )
    return x


def _static_moment(phi: float, p: np.ndarray, o: int) -> tuple[float, float, float]:
    """(moment of spring and gravity on one leaf at rest, gamma, dgamma/dphi)."""
    acc, _, g, dg, _, _, _, _ = d._leaf(phi, 0.0, 0.0, p, o, False)
    return acc * p[o + d.L_M] * p[o + d.L_L] ** 2, g, dg
