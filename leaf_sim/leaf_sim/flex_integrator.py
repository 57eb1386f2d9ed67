"""The flexible model's integrator: Rosenbrock-W ROS34PW2 (leaf_sim.rosw) in one compiled
loop, with dense output and located contact events.

Why implicit (unlike the rigid model's Dormand-Prince): the stiff petiole penalty on the light
root piece of each lamina chain has an eigenvalue of ~ -1e4 +- 6e3i 1/s (at rest in contact; the
next fastest ~ -1e3), which held Dormand-Prince 5(4) to h ~ 0.3 ms by stability alone (27 000
steps per 10 s at U = 6 m/s). The L-stable W-method takes the steps that accuracy asks for.

Jacobian: forward differences of evaluate() (ny + 1 calls), kept over steps (a W-method keeps
its order with an approximate Jacobian) and refreshed where the contact set changes, after a
rejected step with a Jacobian older than the step, and every JAC_MAX_AGE accepted steps.
Dense output: cubic Hermite on (y, f) at both ends of a step (third order, as the method).
Events: where a contact flag of leaf_sim.flexible.contact_flags changes (the petiole contact,
or any station along the laminae), located by bisection on the dense output; the events and
the samples inside a step are leaf_sim.stepping's, shared with the rigid integrator.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from leaf_sim import rosw as rw
from leaf_sim import stepping as sp
from leaf_sim.contact import centre_sc
from leaf_sim.dynamics import G_RREF, L_L, L_LP, LEAF_BLOCK
from leaf_sim.flexible import (
    F_N,
    F_ST0,
    FLAG_LAMINA,
    FLAG_PETIOLE,
    N_EVAL_OUT,
    N_STF,
    N_WF,
    ST_OA,
    ST_ON,
    ST_PA,
    ST_PN,
    _kinematics,
    _point,
    contact_flags,
    evaluate,
)
from leaf_sim.stepping import (
    STATUS_EVENT_OVERFLOW,
    STATUS_MAX_STEPS,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_STEP_TOO_SMALL,
)

JAC_MAX_AGE = (
    12  # accepted steps one Jacobian serves at most (8-20: the same cost; 50+: more steps)
)

LOC_PETIOLE = 1
LOC_LAMINA = 2
LOC_TIP = 3
EVENT_COLUMNS = 7  # t, kind, location, station, flags after, approach rate rad/s and m/s


@njit(cache=True)
def approach_rate(y: np.ndarray, p: np.ndarray, ch: np.ndarray, fp: np.ndarray, W, st: int):
    """(d(gamma_N - gamma_A)/dt [rad/s], the same times |r_A| [m/s]) at a contact point: the
    relative normal velocity of the two laminae there, > 0 approaching (the rigid model's
    rel_velocity sign). st >= 0: station st along the laminae (|r_A| its distance from O);
    st < 0: the petiole contact (Eq. 3-4 centres of the rigid references, r_ref as the rigid
    model's gap)."""
    n = int(fp[F_N])
    if st < 0:
        rate = np.empty(2)
        for j in range(2):
            th, dth, phi, w0 = _kinematics(j, y, p, ch, n, W)
            o = j * LEAF_BLOCK
            r = centre_sc(
                math.sin(phi),
                math.cos(phi),
                math.sin(th),
                math.cos(th),
                dth,
                p[o + L_L],
                p[o + L_LP],
            )
            rate[j] = r[3] * w0
        d = rate[0] - rate[1]
        return d, d * p[G_RREF]
    for j in range(2):
        _kinematics(j, y, p, ch, n, W)
    b = F_ST0 + st * N_STF
    xn, yn, vxn, vyn = _point(0, int(fp[b + ST_PN]), fp[b + ST_ON], W)
    xa, ya, vxa, vya = _point(1, int(fp[b + ST_PA]), fp[b + ST_OA], W)
    d = (xn * vyn - yn * vxn) / (xn * xn + yn * yn) - (xa * vya - ya * vxa) / (xa * xa + ya * ya)
    return d, d * math.sqrt(xa * xa + ya * ya)


@njit(cache=True)
def dense_eval(rc: np.ndarray, told: float, h: float, t: float, out: np.ndarray) -> None:
    sp.dense(sp.DENSE_HERMITE, rc, told, h, t, out)


@njit(cache=True)
def _f(t, y, p, ch, fp, ts, us, dy, W, H, bv, xv, out) -> None:
    evaluate(t, y, p, ch, fp, ts, us, dy, W, H, bv, xv, out)


@njit(cache=True)
def _jacobian(t, y, f0, p, ch, fp, ts, us, J, yp, fpert, W, H, bv, xv, out) -> None:
    """J = df/dy by forward differences (ny calls of evaluate)."""
    ny = y.size
    for k in range(ny):
        yp[k] = y[k]
    for k in range(ny):
        e = 1.5e-8 * max(abs(y[k]), 1e-2)
        yp[k] = y[k] + e
        evaluate(t, yp, p, ch, fp, ts, us, fpert, W, H, bv, xv, out)
        yp[k] = y[k]
        inv = 1.0 / e
        for i in range(ny):
            J[i, k] = (fpert[i] - f0[i]) * inv


@njit(cache=True)
def integrate(
    t0: float,
    y0: np.ndarray,
    h0: float,
    t_end: float,
    t_out: np.ndarray,
    y_out: np.ndarray,
    p: np.ndarray,
    ch: np.ndarray,
    fp: np.ndarray,
    ts: np.ndarray,
    us: np.ndarray,
    rtol: float,
    atol: float,
    max_step: float,
    max_steps: int,
    ev: np.ndarray,
    rc: np.ndarray,
):
    """Integrate from t0 to t_end; y_out rows for t_out in (t0, t_end]; events into ev rows
    (EVENT_COLUMNS: t, kind +1 impact / -1 separation, location, station index, flags after,
    approach rate at the contact point in rad/s and m/s).
    rc (>= 4 rows) receives the dense output of the last accepted step (y0, y1, f0, f1).

    Returns (status, t, y, h_next, n_out, n_events, n_steps, t_last_step, h_last_step)."""
    if ev.shape[1] < EVENT_COLUMNS:
        raise ValueError("integrate: the event buffer needs EVENT_COLUMNS columns")
    ny = y0.size
    n1 = int(fp[F_N]) + 1
    y = y0.copy()
    t = t0
    h = min(h0, max_step)
    f0 = np.empty(ny)
    f1 = np.empty(ny)
    fs = np.empty(ny)
    u1 = np.empty(ny)
    u2 = np.empty(ny)
    u3 = np.empty(ny)
    u4 = np.empty(ny)
    yt = np.empty(ny)
    yn = np.empty(ny)
    ytmp = np.empty(ny)
    J = np.empty((ny, ny))
    A = np.empty((ny, ny))
    piv = np.empty(ny, dtype=np.int64)
    W = np.empty((2, n1 + 1, N_WF))
    H = np.empty((n1, n1))
    bv = np.empty(n1)
    xv = np.empty(n1)
    out = np.empty(N_EVAL_OUT)
    _f(t, y, p, ch, fp, ts, us, f0, W, H, bv, xv, out)
    n_out = 0
    while n_out < t_out.size and t_out[n_out] <= t0:
        y_out[n_out, :] = y
        n_out += 1
    n_ev = 0
    n_steps = 0
    status = STATUS_OK
    t_last = t
    h_last = 0.0
    f_old, d_old = contact_flags(y, p, ch, fp, W)
    if t_end <= t0:
        return status, t, y, h, n_out, n_ev, n_steps, t_last, h_last
    jac_age = -1  # -1: no Jacobian yet
    n_rej = 0  # rejections in a row
    h_lu = -1.0  # the step the factors in A are for (-1: none valid)
    h_acc = 0.0  # the last accepted step and its error (Gustafsson's predictive controller)
    err_acc = 1.0
    while t < t_end:
        if n_steps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        if h < 1e-12:
            status = STATUS_STEP_TOO_SMALL
            break
        if jac_age < 0 or jac_age >= JAC_MAX_AGE:
            _jacobian(t, y, f0, p, ch, fp, ts, us, J, ytmp, fs, W, H, bv, xv, out)
            jac_age = 0
            h_lu = -1.0
        last = False
        h_free = h
        if t + h >= t_end:
            h = t_end - t
            last = True
        if h != h_lu:
            dg = 1.0 / (h * rw.GAMMA)
            for i in range(ny):
                for k in range(ny):
                    A[i, k] = -J[i, k]
                A[i, i] += dg
            if not rw.lu_factor(A, piv, ny):
                h_lu = -1.0
                h *= 0.5
                continue
            h_lu = h
        ih = 1.0 / h
        # stage 1
        for i in range(ny):
            u1[i] = f0[i]
        rw.lu_solve(A, piv, u1, ny)
        # stage 2
        for i in range(ny):
            yt[i] = y[i] + rw.A21 * u1[i]
        _f(t + rw.T2 * h, yt, p, ch, fp, ts, us, fs, W, H, bv, xv, out)
        for i in range(ny):
            u2[i] = fs[i] + ih * rw.C21 * u1[i]
        rw.lu_solve(A, piv, u2, ny)
        # stage 3
        for i in range(ny):
            yt[i] = y[i] + rw.A31 * u1[i] + rw.A32 * u2[i]
        _f(t + rw.T3 * h, yt, p, ch, fp, ts, us, fs, W, H, bv, xv, out)
        for i in range(ny):
            u3[i] = fs[i] + ih * (rw.C31 * u1[i] + rw.C32 * u2[i])
        rw.lu_solve(A, piv, u3, ny)
        # stage 4
        for i in range(ny):
            yt[i] = y[i] + rw.A41 * u1[i] + rw.A42 * u2[i] + rw.A43 * u3[i]
        _f(t + rw.T4 * h, yt, p, ch, fp, ts, us, fs, W, H, bv, xv, out)
        for i in range(ny):
            u4[i] = fs[i] + ih * (rw.C41 * u1[i] + rw.C42 * u2[i] + rw.C43 * u3[i])
        rw.lu_solve(A, piv, u4, ny)
        err = 0.0
        finite = True
        for i in range(ny):
            yn[i] = y[i] + rw.M1 * u1[i] + rw.M2 * u2[i] + rw.M3 * u3[i] + rw.M4 * u4[i]
            e = rw.E1 * u1[i] + rw.E2 * u2[i] + rw.E3 * u3[i] + rw.E4 * u4[i]
            sc = atol + rtol * max(abs(y[i]), abs(yn[i]))
            err += (e / sc) ** 2
            if not math.isfinite(yn[i]):
                finite = False
        err = math.sqrt(err / ny)
        if not finite or not math.isfinite(err):
            if h < 1e-9:
                status = STATUS_NOT_FINITE
                break
            h *= 0.1
            if jac_age > 0:
                jac_age = JAC_MAX_AGE
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** (-1.0 / (rw.ORDER_EMBEDDED + 1)))
            n_rej += 1
            if n_rej >= 2 and jac_age > 0:
                jac_age = JAC_MAX_AGE  # a stale Jacobian may be why: refresh it
            continue
        t_new = t_end if last else t + h
        _f(t_new, yn, p, ch, fp, ts, us, f1, W, H, bv, xv, out)
        for i in range(ny):
            rc[0, i] = y[i]
            rc[1, i] = yn[i]
            rc[2, i] = f0[i]
            rc[3, i] = f1[i]
        f_new, d_new = contact_flags(yn, p, ch, fp, W)
        for bit in (FLAG_PETIOLE, FLAG_LAMINA):
            if (f_old & bit) == (f_new & bit):
                continue
            b = sp.locate(
                sp.KIND_FLEXIBLE, sp.DENSE_HERMITE, rc, t, h, t_new, bit, f_old, p, ch, fp, W, ytmp
            )
            if n_ev < ev.shape[0]:
                fb, db = contact_flags(ytmp, p, ch, fp, W)
                impact = (f_new & bit) != 0
                ev[n_ev, 0] = b
                ev[n_ev, 1] = 1.0 if impact else -1.0
                if bit == FLAG_PETIOLE:
                    ev[n_ev, 2] = LOC_PETIOLE
                    ev[n_ev, 3] = -1.0
                    st = -1
                else:
                    st = db if impact else d_old
                    ev[n_ev, 2] = LOC_TIP if st == int(fp[3]) - 1 else LOC_LAMINA
                    ev[n_ev, 3] = st
                ev[n_ev, 4] = fb
                if bit == FLAG_PETIOLE or st >= 0:
                    ev[n_ev, 5], ev[n_ev, 6] = approach_rate(ytmp, p, ch, fp, W, st)
                else:
                    ev[n_ev, 5] = ev[n_ev, 6] = np.nan
            else:
                status = STATUS_EVENT_OVERFLOW
            n_ev += 1
        if f_new != f_old:
            jac_age = JAC_MAX_AGE  # the penalty switched: the Jacobian changed
        else:
            jac_age += 1
        f_old, d_old = f_new, d_new
        n_out = sp.sample(sp.DENSE_HERMITE, rc, t, h, t_new, t_out, y_out, n_out, ytmp)
        t_last = t
        h_last = h
        t = t_new
        for i in range(ny):
            y[i] = yn[i]
            f0[i] = f1[i]
        n_steps += 1
        # step control as in Hairer & Wanner's RODAS: no growth right after a rejection,
        # Gustafsson's predictive factor, and the step kept (factors reused) for a gain < 1.2
        fac_max = 1.0 if n_rej > 0 else 5.0
        e = max(err, 1e-10)
        fac = 0.9 * e ** (-1.0 / 3.0)
        if h_acc > 0.0:
            fac = min(fac, 0.9 * (h / h_acc) * (err_acc / (e * e)) ** (1.0 / 3.0))
        fac = min(fac_max, max(0.2, fac))
        h_acc = h
        err_acc = max(1e-2, err)
        n_rej = 0
        if 1.0 <= fac <= 1.2 and not last:
            fac = 1.0
        h = min((h_free if last else h) * fac, max_step)
    return status, t, y, h, n_out, n_ev, n_steps, t_last, h_last
