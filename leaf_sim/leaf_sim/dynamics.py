"""Equations of motion of the leaf pair (Eq. 1 + Eq. 2 + penalty contact), compiled with numba.

State y = [phi_N, phi_A, phi'_N, phi'_A]. Per leaf J (notes sect. 0, sign note):

    Jt phi'' = -R phi' - Kt (phi - phi0) - m g l cos(thE(phi)) + M_wind + Q_contact,  Jt = m l^2

phi0 is the unloaded chord angle (0 for the straight artificial petiole). Wind (Eq. 2 with
CD sin + CL cos = CN, notes sect. 2/3): the air moves along w_hat with speed U~(t); the lamina
centre C moves with vC; Vr = U~ w_hat - vC; psi = atan2(Vr.n, Vr.t) (> 0: air on the lower face,
pushes up); M_wind = 0.5 rho S |Vr|^2 CN(psi) arm.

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

from leaf_sim.aero import cn, fold_psi
from leaf_sim.contact import centre, contact_moment, wrap_angle
from leaf_sim.wind import wind_speed

# per-leaf block layout in the parameter vector
L_M, L_L, L_LP, L_S, L_R, L_KT, L_PHI0, L_C0, L_C1, L_C2, L_C3 = range(11)
L_LO, L_HI, L_BETA_REL, L_BETA_FIX, L_KP = 11, 12, 13, 14, 15
LEAF_BLOCK = 16
G0 = 2 * LEAF_BLOCK
(G_RHO, G_G, G_AERO, G_ALPHA_M, G_CN90, G_KV, G_WMODE, G_U, G_A, G_T, G_PSIMODE, G_ARM,
 G_KC, G_CC, G_CONTACT, G_RREF, G_DIRFIX) = range(G0, G0 + 17)
N_PARAMS = G0 + 17

PSI_FIXED = 0
PSI_LEAF = 1

N_OBS = 17  # observe() columns
(O_TH_N, O_TH_A, O_GAM_N, O_GAM_A, O_YC_N, O_YC_A, O_XC_N, O_XC_A, O_PSI_N, O_PSI_A,
 O_GAP, O_FORCE, O_WIND, O_MW_N, O_MW_A, O_MC, O_DDELTA) = range(N_OBS)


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
def _wind_moment(t: float, phi: float, dphi: float, th: float, dth: float, u: float,
                 p: np.ndarray, o: int):
    """(M_wind, psi folded) for one leaf."""
    lev = p[o + L_L]
    chord = p[o + L_LP]
    st, ct = math.sin(th), math.cos(th)
    vx = -chord * dphi * math.sin(phi) - lev * dth * dphi * st
    vy = chord * dphi * math.cos(phi) + lev * dth * dphi * ct
    if p[G_PSIMODE] == PSI_LEAF:
        beta = th + p[o + L_BETA_REL]
    else:
        beta = p[o + L_BETA_FIX]
    rx = u * math.cos(beta) - vx
    ry = u * math.sin(beta) - vy
    vt = rx * ct + ry * st
    vn = -rx * st + ry * ct
    psi = math.atan2(vn, vt)
    vr2 = vt * vt + vn * vn
    kp = p[o + L_KP]
    coef = cn(psi, int(p[G_AERO]), p[G_CN90], kp, p[G_KV], p[G_ALPHA_M])
    arm = lev
    if p[G_ARM] != 0.0:
        arm = lev + chord * math.cos(phi - th)
    m = 0.5 * p[G_RHO] * p[o + L_S] * vr2 * coef * arm
    return m, fold_psi(psi)


@njit(cache=True)
def evaluate(t: float, y: np.ndarray, p: np.ndarray, ts: np.ndarray, us: np.ndarray,
             dy: np.ndarray, obs: np.ndarray) -> None:
    """Right-hand side into dy (len 4); observed quantities into obs (len N_OBS)."""
    u = wind_speed(t, int(p[G_WMODE]), p[G_U], p[G_A], p[G_T], ts, us)
    obs[O_WIND] = u
    gam = np.empty(2)
    dgam = np.empty(2)
    for j in range(2):
        o = j * LEAF_BLOCK
        phi = y[j]
        dphi = y[2 + j]
        th, dth = theta_e(phi, p, o)
        xc, yc, g, dg = centre(phi, th, dth, p[o + L_L], p[o + L_LP])
        gam[j] = g
        dgam[j] = dg
        obs[O_TH_N + j] = th
        obs[O_GAM_N + j] = g
        obs[O_YC_N + j] = yc
        obs[O_XC_N + j] = xc
        m = p[o + L_M]
        lev = p[o + L_L]
        mom = -p[o + L_R] * dphi - p[o + L_KT] * (phi - p[o + L_PHI0])
        mom -= m * p[G_G] * lev * math.cos(th)
        mw = 0.0
        psi = 0.0
        if u != 0.0:
            mw, psi = _wind_moment(t, phi, dphi, th, dth, u, p, o)
        obs[O_PSI_N + j] = psi
        obs[O_MW_N + j] = mw
        dy[j] = dphi
        dy[2 + j] = (mom + mw) / (m * lev * lev)
    delta = wrap_angle(gam[0] - gam[1])
    ddelta = dgam[0] * y[2] - dgam[1] * y[3]
    mc = 0.0
    if p[G_CONTACT] != 0.0:
        mc = contact_moment(delta, ddelta, p[G_KC], p[G_CC])
        if mc != 0.0:
            o_n, o_a = 0, LEAF_BLOCK
            dy[2] -= mc * dgam[0] / (p[o_n + L_M] * p[o_n + L_L] ** 2)
            dy[3] += mc * dgam[1] / (p[o_a + L_M] * p[o_a + L_L] ** 2)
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
    g = np.empty(2)
    for j in range(2):
        o = j * LEAF_BLOCK
        th, dth = theta_e(y[j], p, o)
        g[j] = centre(y[j], th, dth, p[o + L_L], p[o + L_LP])[2]
    return wrap_angle(g[0] - g[1])


@njit(cache=True)
def observe_many(t: np.ndarray, y: np.ndarray, p: np.ndarray, ts: np.ndarray,
                 us: np.ndarray) -> np.ndarray:
    out = np.empty((t.size, N_OBS))
    dy = np.empty(4)
    for i in range(t.size):
        evaluate(t[i], y[i], p, ts, us, dy, out[i])
    return out
