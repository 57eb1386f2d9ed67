"""Equations of motion of the leaf pair (Eq. 1 + Eq. 2 + penalty contact), compiled with numba.

State y = [phi_N, phi_A, phi'_N, phi'_A]. Per leaf J (notes sect. 0, sign note):

    Jt phi'' = -R phi' - Kt (phi - phi0) - m g l cos(thE(phi)) + M_wind + Q_contact,  Jt = m l^2

(Jt = LeafParams.jt_kgm2: m l^2 as Eq. 1 unless inertia_kgm2 is given, e.g. the distributed
lamina's J_P.)

phi0 is the unloaded chord angle (0 for the straight artificial petiole). Wind (Eq. 2 with
CD sin + CL cos = CN, notes sect. 2/3): the air moves along w_hat with speed U~(t); the lamina
centre C moves with vC; Vr = U~ w_hat - vC; psi = atan2(Vr.n, Vr.t) (> 0: air on the lower face,
pushes up); M_wind = 0.5 rho S |Vr|^2 CN(psi) arm. U~(t) is leaf_sim.wind.wind_speed (Eq. 8, plus
turbulence modes or a measured series in the tables ts, us).

w_hat convention (notes sect. 3 and 10), with beta_rel = atan2(sin psi0, side cos psi0),
side = -1 for wind from the tip, +1 from the stem:
  * "fixed":      w_hat at angle thE(phi(0)) + beta_rel, frozen (or an explicit shared angle);
  * "leaf_frame": w_hat at angle thE(phi(t)) + beta_rel: the flow keeps psi0 to the current
    lamina and psi changes only through phi' (the paper's "psi depends on phi-dot").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from leaf_sim.aero import MODEL_KPKV, MODEL_SINE, cn, fold_psi
from leaf_sim.contact import centre, centre_sc, contact_moment, wrap_angle
from leaf_sim.wind import wind_speed

# per-leaf block layout in the parameter vector
L_M, L_L, L_LP, L_S, L_R, L_KT, L_PHI0, L_C0, L_C1, L_C2, L_C3 = range(11)
L_LO, L_HI, L_BETA_REL, L_BETA_FIX, L_KP, L_JT = 11, 12, 13, 14, 15, 16
LEAF_BLOCK = 17
G0 = 2 * LEAF_BLOCK
(
    G_RHO,
    G_G,
    G_AERO,
    G_ALPHA_M,
    G_CN90,
    G_KV,
    G_WMODE,
    G_U,
    G_A,
    G_T,
    G_PSIMODE,
    G_ARM,
    G_KC,
    G_CC,
    G_CONTACT,
    G_RREF,
    G_DIRFIX,
) = range(G0, G0 + 17)
N_PARAMS = G0 + 17

PSI_FIXED = 0
PSI_LEAF = 1

N_OBS = 17  # observe() columns
(
    O_TH_N,
    O_TH_A,
    O_GAM_N,
    O_GAM_A,
    O_YC_N,
    O_YC_A,
    O_XC_N,
    O_XC_A,
    O_PSI_N,
    O_PSI_A,
    O_GAP,
    O_FORCE,
    O_WIND,
    O_MW_N,
    O_MW_A,
    O_MC,
    O_DDELTA,
) = range(N_OBS)


@njit(cache=True)
def theta_e(phi: float, p: np.ndarray, o: int):
    """(thE, dthE/dphi): cubic about phi0 inside [lo, hi], linear (C1) extrapolation outside."""
    lo = p[o + L_LO]
    hi = p[o + L_HI]
    pc = min(max(phi, lo), hi)
    x = pc - p[o + L_PHI0]
    c0, c1, c2, c3 = p[o + L_C0], p[o + L_C1], p[o + L_C2], p[o + L_C3]
    th = c0 + x * (c1 + x * (c2 + x * c3))
    dth = c1 + x * (2.0 * c2 + 3.0 * c3 * x)
    return th + dth * (phi - pc), dth


@njit(cache=True)
def _wind_moment(
    phi: float,
    dphi: float,
    th: float,
    dth: float,
    sp: float,
    cp: float,
    st: float,
    ct: float,
    u: float,
    p: np.ndarray,
    o: int,
    full: bool,
):
    """(M_wind, psi folded to [-pi/2, pi/2]; psi only if full) for one leaf."""
    lev = p[o + L_L]
    chord = p[o + L_LP]
    vx = -chord * dphi * sp - lev * dth * dphi * st
    vy = chord * dphi * cp + lev * dth * dphi * ct
    if p[G_PSIMODE] == PSI_LEAF:
        beta = th + p[o + L_BETA_REL]
    else:
        beta = p[o + L_BETA_FIX]
    rx = u * math.cos(beta) - vx
    ry = u * math.sin(beta) - vy
    vt = rx * ct + ry * st
    vn = -rx * st + ry * ct
    vr = math.sqrt(vt * vt + vn * vn)
    psi = 0.0
    if full:
        psi = fold_psi(math.atan2(vn, vt))
    if int(p[G_AERO]) == MODEL_SINE:
        # |Vr|^2 CN90 sin(psi) = CN90 vn |Vr|: no trigonometry in the hot path
        force = p[G_CN90] * vn * vr
    else:
        force = (
            vr
            * vr
            * cn(math.atan2(vn, vt), MODEL_KPKV, p[G_CN90], p[o + L_KP], p[G_KV], p[G_ALPHA_M])
        )
    arm = lev
    if p[G_ARM] != 0.0:
        arm = lev + chord * (cp * ct + sp * st)  # l + lP cos(phi - thE)
    return 0.5 * p[G_RHO] * p[o + L_S] * force * arm, psi


@njit(cache=True)
def _leaf(phi: float, dphi: float, u: float, p: np.ndarray, o: int, full: bool):
    """One leaf: (phi'' without contact, thE, gamma, dgamma/dphi, xC, yC, psi, M_wind)."""
    th, dth = theta_e(phi, p, o)
    lev = p[o + L_L]
    sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(th), math.cos(th)
    xc, yc, g, dg = centre_sc(sp, cp, st, ct, dth, lev, p[o + L_LP])
    m = p[o + L_M]
    mom = -p[o + L_R] * dphi - p[o + L_KT] * (phi - p[o + L_PHI0])
    mom -= m * p[G_G] * lev * ct
    mw = 0.0
    psi = 0.0
    if u != 0.0:
        mw, psi = _wind_moment(phi, dphi, th, dth, sp, cp, st, ct, u, p, o, full)
    return (mom + mw) / p[o + L_JT], th, g, dg, xc, yc, psi, mw


@njit(cache=True)
def evaluate(
    t: float,
    y: np.ndarray,
    p: np.ndarray,
    ts: np.ndarray,
    us: np.ndarray,
    dy: np.ndarray,
    obs: np.ndarray,
    full: bool = True,
) -> None:
    """Right-hand side into dy (len 4); observed quantities into obs (len N_OBS).

    full=False skips psi (output only) in the integrator's inner stages."""
    u = wind_speed(t, int(p[G_WMODE]), p[G_U], p[G_A], p[G_T], ts, us)
    # scalars, no temporaries: this runs ~6 times per step
    acc_n, th_n, g_n, dg_n, xc_n, yc_n, psi_n, mw_n = _leaf(y[0], y[2], u, p, 0, full)
    acc_a, th_a, g_a, dg_a, xc_a, yc_a, psi_a, mw_a = _leaf(y[1], y[3], u, p, LEAF_BLOCK, full)
    delta = wrap_angle(g_n - g_a)
    ddelta = dg_n * y[2] - dg_a * y[3]
    mc = 0.0
    if p[G_CONTACT] != 0.0:
        mc = contact_moment(delta, ddelta, p[G_KC], p[G_CC])
        if mc != 0.0:
            acc_n -= mc * dg_n / p[L_JT]
            acc_a += mc * dg_a / p[LEAF_BLOCK + L_JT]
    dy[0] = y[2]
    dy[1] = y[3]
    dy[2] = acc_n
    dy[3] = acc_a
    obs[O_WIND] = u
    obs[O_TH_N], obs[O_TH_A] = th_n, th_a
    obs[O_GAM_N], obs[O_GAM_A] = g_n, g_a
    obs[O_YC_N], obs[O_YC_A] = yc_n, yc_a
    obs[O_XC_N], obs[O_XC_A] = xc_n, xc_a
    obs[O_PSI_N], obs[O_PSI_A] = psi_n, psi_a
    obs[O_MW_N], obs[O_MW_A] = mw_n, mw_a
    obs[O_MC] = mc
    # gap: -penetration when touching, else the angular separation A above N (0..2 pi), x r_ref
    sep = -delta if (delta < 0.5 * math.pi) else 2.0 * math.pi - delta
    obs[O_GAP] = sep * p[G_RREF]
    obs[O_DDELTA] = ddelta
    # a contact moment Mc on gamma is a normal force ~ Mc / r at the lamina centre
    obs[O_FORCE] = mc / p[G_RREF]


@njit(cache=True)
def rhs(t: float, y: np.ndarray, p: np.ndarray, ts: np.ndarray, us: np.ndarray) -> np.ndarray:
    dy = np.empty(4)
    obs = np.empty(N_OBS)
    evaluate(t, y, p, ts, us, dy, obs)
    return dy


@njit(cache=True)
def penetration(y: np.ndarray, p: np.ndarray) -> float:
    """delta = gamma_N - gamma_A wrapped to (-pi, pi] (> 0: A below N)."""
    th, dth = theta_e(y[0], p, 0)
    g_n = centre(y[0], th, dth, p[L_L], p[L_LP])[2]
    th, dth = theta_e(y[1], p, LEAF_BLOCK)
    g_a = centre(y[1], th, dth, p[LEAF_BLOCK + L_L], p[LEAF_BLOCK + L_LP])[2]
    return wrap_angle(g_n - g_a)


@njit(cache=True)
def observe_many(
    t: np.ndarray, y: np.ndarray, p: np.ndarray, ts: np.ndarray, us: np.ndarray
) -> np.ndarray:
    out = np.empty((t.size, N_OBS))
    dy = np.empty(4)
    for i in range(t.size):
        evaluate(t[i], y[i], p, ts, us, dy, out[i])
    return out
