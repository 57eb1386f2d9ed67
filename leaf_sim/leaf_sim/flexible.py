"""Equations of motion of the pair with flexible laminae (compiled with numba).

Each leaf J keeps Eq. 1's petiole: chord angle phi, apex angle thE(phi), spring Kt, damper R.
Its lamina is the pseudo-rigid-body chain of leaf_sim.laminate: n + 1 rigid pieces joined by
n hinges (relative angles q_1..q_n, springs EI/e, dampers), the first piece clamped to the
petiole apex P at the angle thE(phi). Piece k lies at the absolute angle
a_k = thE(phi) + q_1 + ... + q_k.

Inertia, in the spirit of Eq. 1 (Jt phi'' with the lamina turning about P at the rate phi'):
the kinetic energy is that of the chain turning about a fixed P with the piece rates
omega_k = phi' + q_1' + ... + q_k', T = 1/2 sum_k (m_k |v_k|^2 + I_k omega_k^2). The state holds
omega (velocities) besides (phi, q) (positions). For a rigid lamina (q = 0) this is
J_P phi'' = (moments about P), J_P = int mu x^2 dx the distributed inertia -- Eq. 1 with
Jt = J_P, which is what the rigid model gives with ``inertia_kgm2 = J_P``
(tests/unit/leaf_sim/test_flexible_rigid_limit.py).

Generalised forces: gravity, wind and the contacts along the laminae as forces on the chain
with moments about P, as Eq. 1/2 take them (``aero.moment_arm: exact`` adds the lP term, the
moment about O); the petiole contact (Eq. 3-4 on the rigid reference) as the rigid model has it,
Mc dgamma/dphi on phi. (Taking the true displacement of a lamina point -- P moving with lP, the
lamina turning at thE' -- for the along-lamina contacts would put their force on phi with a
lever the inertia, which follows Eq. 1's rotation about P, does not have: a spurious fast mode
of the first piece at ~5e4 1/s.)

Wind (``wind_load``): 'strip' -- strip theory, each piece gets 0.5 rho S_k |Vr_k|^2 CN(psi_k)
normal to it at its centroid, Vr_k = U~ w_hat - v_k from the piece's own velocity and psi_k from
its own direction (w_hat as the rigid model's psi convention, from the apex angle thE(phi)); or
'centre' -- Eq. 2 at the point at arc length l (the rigid model's load; used by the rigid-limit
test).

Contact: (i) the paper's Eq. 3-4 on the rigid reference of each leaf (the point at arc length l
on the straight line from P at thE(phi)) -- it depends on the petiole angles only and holds the
leaves' bases (the artificial leaf rests on the natural petiole/lamina base): "petiole" contact;
(ii) along the laminae: at matched stations sigma (fraction of lamina length) from the centre to
the tip, delta_i = gamma_N(sigma_i) - gamma_A(sigma_i) (Eq. 3 at each station: A stays above
N seen from O), the same penalty law Mc = max(0, kc delta + cc_i delta'), acting as forces
Mc grad(gamma) on the two station points. The tip station is the "tip"; the others "lamina".
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from leaf_sim.aero import MODEL_SINE, cn, fold_psi
from leaf_sim.contact import centre_sc, contact_moment, touching, wrap_angle
from leaf_sim.dynamics import (
    G_A,
    G_AERO,
    G_ALPHA_M,
    G_ARM,
    G_CC,
    G_CN90,
    G_CONTACT,
    G_G,
    G_KC,
    G_KV,
    G_PSIMODE,
    G_RHO,
    G_RREF,
    G_T,
    G_U,
    G_WMODE,
    L_BETA_FIX,
    L_BETA_REL,
    L_KP,
    L_KT,
    L_L,
    L_LP,
    L_PHI0,
    L_R,
    L_S,
    LEAF_BLOCK,
    PSI_LEAF,
    penetration,
    theta_e,
)
from leaf_sim.wind import wind_speed

# chain data ch[leaf, piece, field]
C_SEG, C_MASS, C_COM, C_INER, C_AREA, C_KH, C_CH, C_START = range(8)
N_CF = 8
# flexible scalars fp
F_N, F_WLOAD, F_LCONTACT, F_NST, F_CPIECE_N, F_COFF_N, F_CPIECE_A, F_COFF_A = range(8)
F_ST0 = 8
ST_PN, ST_ON, ST_PA, ST_OA, ST_CC, ST_W, ST_S, ST_K = range(8)
N_STF = 8
WLOAD_STRIP = 0
WLOAD_CENTRE = 1
# workspace W[leaf, row, field] (rows 0..n pieces, row n+1 the tip)
W_A, W_JX, W_JY, W_VX, W_VY, W_OM, W_FX, W_FY, W_M, W_TAU, W_CA, W_SA = range(12)
N_WF = 12

# contact flags
FLAG_PETIOLE = 1
FLAG_LAMINA = 2


def state_size(n: int) -> int:
    return 4 * (n + 1)


@njit(cache=True)
def _kinematics(j: int, y: np.ndarray, p: np.ndarray, ch: np.ndarray, n: int, W: np.ndarray):
    """Angles, joints, joint velocities (true) of leaf j into W; returns (th, dth, phi, w0)."""
    n1 = n + 1
    o = j * LEAF_BLOCK
    base = j * n1
    vb = 2 * n1 + j * n1
    phi = y[base]
    w0 = y[vb]
    th, dth = theta_e(phi, p, o)
    lp = p[o + L_LP]
    sp = math.sin(phi)
    cp = math.cos(phi)
    jx = lp * cp
    jy = lp * sp
    vx = -lp * w0 * sp
    vy = lp * w0 * cp
    a = th
    for k in range(n1):
        if k > 0:
            a += y[base + k]
        om = y[vb + k] + (dth - 1.0) * w0  # true absolute rate of piece k
        W[j, k, W_A] = a
        W[j, k, W_JX] = jx
        W[j, k, W_JY] = jy
        W[j, k, W_VX] = vx
        W[j, k, W_VY] = vy
        W[j, k, W_OM] = om
        W[j, k, W_FX] = 0.0
        W[j, k, W_FY] = 0.0
        W[j, k, W_M] = 0.0
        s = ch[j, k, C_SEG]
        ca = math.cos(a)
        sa = math.sin(a)
        W[j, k, W_CA] = ca
        W[j, k, W_SA] = sa
        jx += s * ca
        jy += s * sa
        vx -= om * s * sa
        vy += om * s * ca
    W[j, n1, W_JX] = jx
    W[j, n1, W_JY] = jy
    W[j, n1, W_VX] = vx
    W[j, n1, W_VY] = vy
    W[j, n1, W_A] = a
    W[j, n1, W_CA] = math.cos(a)
    W[j, n1, W_SA] = math.sin(a)
    return th, dth, phi, w0


@njit(cache=True)
def _point(j: int, k: int, off: float, W: np.ndarray):
    """(x, y, vx, vy) of the point at distance off along piece k of leaf j."""
    ca = W[j, k, W_CA]
    sa = W[j, k, W_SA]
    om = W[j, k, W_OM]
    return (
        W[j, k, W_JX] + off * ca,
        W[j, k, W_JY] + off * sa,
        W[j, k, W_VX] - om * off * sa,
        W[j, k, W_VY] + om * off * ca,
    )


@njit(cache=True)
def _apply(j: int, k: int, off: float, fx: float, fy: float, W: np.ndarray) -> None:
    W[j, k, W_FX] += fx
    W[j, k, W_FY] += fy
    W[j, k, W_M] += off * (W[j, k, W_CA] * fy - W[j, k, W_SA] * fx)


@njit(cache=True)
def _aero(
    ux: float,
    uy: float,
    vx: float,
    vy: float,
    ca: float,
    sa: float,
    area: float,
    p: np.ndarray,
    o: int,
    want_psi: bool,
):
    """(normal force along n = (-sin a, cos a), psi folded or 0 if not wanted) of a plate at
    angle a (ca, sa = cos a, sin a) in the free stream (ux, uy)."""
    rx = ux - vx
    ry = uy - vy
    vt = rx * ca + ry * sa
    vn = -rx * sa + ry * ca
    vr = math.sqrt(vt * vt + vn * vn)
    if int(p[G_AERO]) == MODEL_SINE:
        f = p[G_CN90] * vn * vr
    else:
        f = vr * vr * cn(math.atan2(vn, vt), 1, p[G_CN90], p[o + L_KP], p[G_KV], p[G_ALPHA_M])
    psi = fold_psi(math.atan2(vn, vt)) if want_psi else 0.0
    return 0.5 * p[G_RHO] * area * f, psi


@njit(cache=True)
def _cholesky_solve(H: np.ndarray, b: np.ndarray, n: int, x: np.ndarray) -> None:
    """Solve H x = b for the symmetric positive-definite n x n leading block (in place in H)."""
    for i in range(n):
        for k in range(i + 1):
            s = H[i, k]
            for m in range(k):
                s -= H[i, m] * H[k, m]
            if i == k:
                H[i, i] = math.sqrt(s) if s > 0.0 else 1e-300
            else:
                H[i, k] = s / H[k, k]
    for i in range(n):
        s = b[i]
        for m in range(i):
            s -= H[i, m] * x[m]
        x[i] = s / H[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for m in range(i + 1, n):
            s -= H[m, i] * x[m]
        x[i] = s / H[i, i]


@njit(cache=True)
def evaluate(
    t: float,
    y: np.ndarray,
    p: np.ndarray,
    ch: np.ndarray,
    fp: np.ndarray,
    ts: np.ndarray,
    us: np.ndarray,
    dy: np.ndarray,
    W: np.ndarray,
    H: np.ndarray,
    bv: np.ndarray,
    xv: np.ndarray,
    out: np.ndarray,
    solve: bool = True,
) -> None:
    """dy = f(t, y) (solve=False: the generalised forces tau - velocity terms in place of the
    accelerations, for the static equilibrium); out = (wind, Mc petiole, sum of station
    moments, flags, psi_N, psi_A, wind moment about P of N, of A)."""
    n = int(fp[F_N])
    n1 = n + 1
    u = wind_speed(t, int(p[G_WMODE]), p[G_U], p[G_A], p[G_T], ts, us)
    th0, dth0, phi0, w00 = _kinematics(0, y, p, ch, n, W)
    th1, dth1, phi1, w01 = _kinematics(1, y, p, ch, n, W)
    # generalised force directly on phi (petiole spring and damper, contact), wind moment, psi
    q00, mw0, psi0 = _loads(0, th0, phi0, w00, u, p, ch, fp, W)
    q01, mw1, psi1 = _loads(1, th1, phi1, w01, u, p, ch, fp, W)
    # (i) Eq. 3-4 on the rigid reference: the rigid model's contact, on phi only
    mc = 0.0
    flags = 0
    if p[G_CONTACT] != 0.0:
        o = LEAF_BLOCK
        r0 = centre_sc(
            math.sin(phi0), math.cos(phi0), W[0, 0, W_SA], W[0, 0, W_CA], dth0, p[L_L], p[L_LP]
        )
        r1 = centre_sc(
            math.sin(phi1),
            math.cos(phi1),
            W[1, 0, W_SA],
            W[1, 0, W_CA],
            dth1,
            p[o + L_L],
            p[o + L_LP],
        )
        delta = wrap_angle(r0[2] - r1[2])
        ddelta = r0[3] * w00 - r1[3] * w01
        if touching(delta):
            flags |= 1
        mc = contact_moment(delta, ddelta, p[G_KC], p[G_CC])
        q00 -= mc * r0[3]
        q01 += mc * r1[3]
    # (ii) stations along the laminae
    msum = 0.0
    if p[G_CONTACT] != 0.0 and fp[F_LCONTACT] != 0.0:
        nst = int(fp[F_NST])
        for i in range(nst):
            b = F_ST0 + i * N_STF
            kn, on = int(fp[b + ST_PN]), fp[b + ST_ON]
            ka, oa = int(fp[b + ST_PA]), fp[b + ST_OA]
            xn, yn, vxn, vyn = _point(0, kn, on, W)
            xa, ya, vxa, vya = _point(1, ka, oa, W)
            r2n = xn * xn + yn * yn
            r2a = xa * xa + ya * ya
            delta = wrap_angle(math.atan2(yn, xn) - math.atan2(ya, xa))
            ddelta = (xn * vyn - yn * vxn) / r2n - (xa * vya - ya * vxa) / r2a
            if touching(delta):
                flags |= 2
            ms = contact_moment(delta, ddelta, fp[b + ST_K], fp[b + ST_CC])
            if ms != 0.0:
                msum += ms
                fx, fy = -ms * ya / r2a, ms * xa / r2a  # +Mc grad(gamma_A)
                _apply(1, ka, oa, fx, fy, W)
                fx, fy = ms * yn / r2n, -ms * xn / r2n  # -Mc grad(gamma_N)
                _apply(0, kn, on, fx, fy, W)
    _accelerations(0, q00, y, ch, n1, W, H, bv, xv, dy, solve)
    _accelerations(1, q01, y, ch, n1, W, H, bv, xv, dy, solve)
    out[0] = u
    out[1] = mc
    out[2] = msum
    out[3] = flags
    out[4] = psi0
    out[5] = psi1
    out[6] = mw0
    out[7] = mw1


@njit(cache=True)
def _loads(j, th, phi, w0, u, p, ch, fp, W):
    """Gravity and wind on the pieces of leaf j (into W); returns (generalised force on phi
    from the petiole spring/damper and the lP wind term, wind moment about P, psi)."""
    n1 = int(fp[F_N]) + 1
    o = j * LEAF_BLOCK
    g = p[G_G]
    q0 = 0.0
    mw = 0.0
    psi_out = 0.0
    if p[G_PSIMODE] == PSI_LEAF:
        beta = th + p[o + L_BETA_REL]
    else:
        beta = p[o + L_BETA_FIX]
    ux = u * math.cos(beta)
    uy = u * math.sin(beta)
    px = W[j, 0, W_JX]
    py = W[j, 0, W_JY]
    strip = int(fp[F_WLOAD]) == WLOAD_STRIP
    for k in range(n1):
        c = ch[j, k, C_COM]
        _apply(j, k, c, 0.0, -ch[j, k, C_MASS] * g, W)  # gravity at the piece centroid
        if u != 0.0 and strip:
            x, yy, vx, vy = _point(j, k, c, W)
            ca = W[j, k, W_CA]
            sa = W[j, k, W_SA]
            mid = k == n1 // 2
            fn, psi = _aero(ux, uy, vx, vy, ca, sa, ch[j, k, C_AREA], p, o, mid)
            fx = -fn * sa
            fy = fn * ca
            _apply(j, k, c, fx, fy, W)
            mw += (x - px) * fy - (yy - py) * fx
            if mid:
                psi_out = psi
            if p[G_ARM] != 0.0:
                q0 += px * fy - py * fx
    if u != 0.0 and not strip:
        k = int(fp[F_CPIECE_N + 2 * j])
        off = fp[F_COFF_N + 2 * j]
        x, yy, vx, vy = _point(j, k, off, W)
        ca = W[j, k, W_CA]
        sa = W[j, k, W_SA]
        fn, psi = _aero(ux, uy, vx, vy, ca, sa, p[o + L_S], p, o, True)
        fx = -fn * sa
        fy = fn * ca
        _apply(j, k, off, fx, fy, W)
        mw += (x - px) * fy - (yy - py) * fx
        psi_out = psi
        if p[G_ARM] != 0.0:
            q0 += px * fy - py * fx
    q0 += -p[o + L_R] * w0 - p[o + L_KT] * (phi - p[o + L_PHI0])
    return q0, mw, psi_out


@njit(cache=True)
def _accelerations(j, q0, y, ch, n1, W, H, bv, xv, dy, solve) -> None:
    """Generalised forces, mass matrix and (solve) the piece accelerations of leaf j into dy."""
    base = j * n1
    vb = 2 * n1 + j * n1
    fsx = 0.0
    fsy = 0.0
    for k in range(n1 - 1, -1, -1):
        s = ch[j, k, C_SEG]
        bv[k] = W[j, k, W_M] + s * (W[j, k, W_CA] * fsy - W[j, k, W_SA] * fsx)
        fsx += W[j, k, W_FX]
        fsy += W[j, k, W_FY]
    bv[0] += q0
    for h in range(1, n1):
        qd = y[vb + h] - y[vb + h - 1]
        tq = -ch[j, h, C_KH] * y[base + h] - ch[j, h, C_CH] * qd
        bv[h] += tq
        bv[h - 1] -= tq
    after = 0.0
    for k in range(n1 - 1, -1, -1):
        W[j, k, W_TAU] = after  # mass beyond piece k
        after += ch[j, k, C_MASS]
    for i in range(n1):
        si = ch[j, i, C_SEG]
        mi = ch[j, i, C_MASS]
        ci = ch[j, i, C_COM]
        H[i, i] = ch[j, i, C_INER] + mi * ci * ci + si * si * W[j, i, W_TAU]
        cai = W[j, i, W_CA]
        sai = W[j, i, W_SA]
        for k in range(i + 1, n1):
            gk = ch[j, k, C_MASS] * ch[j, k, C_COM] + ch[j, k, C_SEG] * W[j, k, W_TAU]
            hik = si * gk
            cak = W[j, k, W_CA]
            sak = W[j, k, W_SA]
            # cos / sin of a_i - a_k from the cached ones
            H[i, k] = hik * (cai * cak + sai * sak)
            H[k, i] = H[i, k]
            sd = hik * (sai * cak - cai * sak)
            bv[i] -= sd * y[vb + k] * y[vb + k]
            bv[k] += sd * y[vb + i] * y[vb + i]
    if solve:
        _cholesky_solve(H, bv, n1, xv)
    else:
        for k in range(n1):
            xv[k] = bv[k]
    dy[base] = y[vb]
    for k in range(1, n1):
        dy[base + k] = y[vb + k] - y[vb + k - 1]
    for k in range(n1):
        dy[vb + k] = xv[k]


N_EVAL_OUT = 8


@njit(cache=True)
def contact_flags(y: np.ndarray, p: np.ndarray, ch: np.ndarray, fp: np.ndarray, W: np.ndarray):
    """(flags, index of the most distal touching station or -1) from the positions only."""
    n = int(fp[F_N])
    flags = 0
    distal = -1
    if p[G_CONTACT] == 0.0:
        return flags, distal
    gam = np.empty(2)
    for j in range(2):
        _kinematics(j, y, p, ch, n, W)
        o = j * LEAF_BLOCK
        th, dth = theta_e(y[j * (n + 1)], p, o)
        phi = y[j * (n + 1)]
        r = centre_sc(
            math.sin(phi), math.cos(phi), math.sin(th), math.cos(th), dth, p[o + L_L], p[o + L_LP]
        )
        gam[j] = r[2]
    if touching(wrap_angle(gam[0] - gam[1])):
        flags |= FLAG_PETIOLE
    if fp[F_LCONTACT] != 0.0:
        for i in range(int(fp[F_NST])):
            b = F_ST0 + i * N_STF
            xn, yn, _, _ = _point(0, int(fp[b + ST_PN]), fp[b + ST_ON], W)
            xa, ya, _, _ = _point(1, int(fp[b + ST_PA]), fp[b + ST_OA], W)
            if touching(wrap_angle(math.atan2(yn, xn) - math.atan2(ya, xa))):
                flags |= FLAG_LAMINA
                distal = i
    return flags, distal


@njit(cache=True)
def station_gaps(
    y: np.ndarray, p: np.ndarray, ch: np.ndarray, fp: np.ndarray, W: np.ndarray, gaps: np.ndarray
) -> None:
    """gaps[i] = (gamma_A - gamma_N) |r_A| at station i [m] (< 0: penetration)."""
    n = int(fp[F_N])
    for j in range(2):
        _kinematics(j, y, p, ch, n, W)
    for i in range(int(fp[F_NST])):
        b = F_ST0 + i * N_STF
        xn, yn, _, _ = _point(0, int(fp[b + ST_PN]), fp[b + ST_ON], W)
        xa, ya, _, _ = _point(1, int(fp[b + ST_PA]), fp[b + ST_OA], W)
        d = wrap_angle(math.atan2(ya, xa) - math.atan2(yn, xn))
        if d < -0.5 * math.pi:  # flipped round: far side, not inside
            d += 2.0 * math.pi
        gaps[i] = d * math.sqrt(xa * xa + ya * ya)


@njit(cache=True)
def rhs(
    t: float,
    y: np.ndarray,
    p: np.ndarray,
    ch: np.ndarray,
    fp: np.ndarray,
    ts: np.ndarray,
    us: np.ndarray,
) -> np.ndarray:
    n1 = int(fp[F_N]) + 1
    dy = np.empty(y.size)
    W = np.empty((2, n1 + 1, N_WF))
    H = np.empty((n1, n1))
    bv = np.empty(n1)
    xv = np.empty(n1)
    out = np.empty(N_EVAL_OUT)
    evaluate(t, y, p, ch, fp, ts, us, dy, W, H, bv, xv, out)
    return dy


@njit(cache=True)
def forces(
    y: np.ndarray, p: np.ndarray, ch: np.ndarray, fp: np.ndarray, ts: np.ndarray, us: np.ndarray
) -> np.ndarray:
    """Generalised forces (in the piece-rate coordinates) at rest: zero at a static equilibrium."""
    n1 = int(fp[F_N]) + 1
    dy = np.empty(y.size)
    W = np.empty((2, n1 + 1, N_WF))
    H = np.empty((n1, n1))
    bv = np.empty(n1)
    xv = np.empty(n1)
    out = np.empty(N_EVAL_OUT)
    evaluate(0.0, y, p, ch, fp, ts, us, dy, W, H, bv, xv, out, False)
    return dy[2 * n1 :]


@njit(cache=True)
def shapes(y: np.ndarray, p: np.ndarray, ch: np.ndarray, fp: np.ndarray, pts: np.ndarray) -> None:
    """pts[leaf, i, 0:2]: the joint frame points P, hinges..., tip (n + 2 points per leaf)."""
    n = int(fp[F_N])
    W = np.empty((2, n + 2, N_WF))
    for j in range(2):
        _kinematics(j, y, p, ch, n, W)
        for i in range(n + 2):
            pts[j, i, 0] = W[j, i, W_JX]
            pts[j, i, 1] = W[j, i, W_JY]


@njit(cache=True)
def observe_all(
    t: np.ndarray,
    y: np.ndarray,
    p: np.ndarray,
    ch: np.ndarray,
    fp: np.ndarray,
    ts: np.ndarray,
    us: np.ndarray,
    shape: np.ndarray,
    gaps: np.ndarray,
    gap_petiole: np.ndarray,
    flags: np.ndarray,
    wind: np.ndarray,
) -> None:
    """Per sample: the chain points, the station gaps, the Eq. 3-4 gap of the rigid references
    ((gamma_A - gamma_N) r_ref), the contact flags and the wind speed (one compiled loop)."""
    n = int(fp[F_N])
    n1 = n + 1
    W = np.empty((2, n + 2, N_WF))
    y4 = np.zeros(4)
    for i in range(t.size):
        shapes(y[i], p, ch, fp, shape[i])
        station_gaps(y[i], p, ch, fp, W, gaps[i])
        flags[i] = contact_flags(y[i], p, ch, fp, W)[0]
        y4[0] = y[i, 0]
        y4[1] = y[i, n1]
        gap_petiole[i] = -penetration(y4, p) * p[G_RREF]
        wind[i] = wind_speed(t[i], int(p[G_WMODE]), p[G_U], p[G_A], p[G_T], ts, us)
