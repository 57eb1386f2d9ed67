"""Dormand-Prince 5(4) with dense output and located contact events for the flexible model.

The same method as leaf_sim.integrator (one compiled loop, Hairer's dense output), on a state
of any size, with events where a contact flag of leaf_sim.flexible.contact_flags changes (the
petiole contact, or any station along the laminae), located by bisection on the dense output.
Why explicit again: the fastest modes are the upper bending modes of the chain (~50-300 Hz at
3-4 hinges) and the station contacts (~100-200 Hz); DP5 is stable to h ~ 2-5 ms there, above
what accuracy asks for anyway.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from leaf_sim.flexible import (
    F_N,
    FLAG_LAMINA,
    FLAG_PETIOLE,
    N_EVAL_OUT,
    N_WF,
    contact_flags,
    evaluate,
)
from leaf_sim.integrator import (
    A21,
    A31,
    A32,
    A41,
    A42,
    A43,
    A51,
    A52,
    A53,
    A54,
    A61,
    A62,
    A63,
    A64,
    A65,
    B1,
    B3,
    B4,
    B5,
    B6,
    D1,
    D3,
    D4,
    D5,
    D6,
    D7,
    E1,
    E3,
    E4,
    E5,
    E6,
    E7,
    STATUS_EVENT_OVERFLOW,
    STATUS_MAX_STEPS,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_STEP_TOO_SMALL,
)

LOC_PETIOLE = 1
LOC_LAMINA = 2
LOC_TIP = 3


@njit(cache=True)
def dense_eval(rc: np.ndarray, told: float, h: float, t: float, out: np.ndarray) -> None:
    th = (t - told) / h
    th1 = 1.0 - th
    for i in range(out.size):
        out[i] = rc[0, i] + th * (rc[1, i] + th1 * (rc[2, i] + th * (rc[3, i] + th1 * rc[4, i])))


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
    (t, kind +1 impact / -1 separation, location, station index, flags after).

    Returns (status, t, y, h_next, n_out, n_events, n_steps, t_last_step, h_last_step)."""
    ny = y0.size
    n1 = int(fp[F_N]) + 1
    y = y0.copy()
    t = t0
    h = min(h0, max_step)
    k1 = np.empty(ny)
    k2 = np.empty(ny)
    k3 = np.empty(ny)
    k4 = np.empty(ny)
    k5 = np.empty(ny)
    k6 = np.empty(ny)
    k7 = np.empty(ny)
    yt = np.empty(ny)
    yn = np.empty(ny)
    ytmp = np.empty(ny)
    W = np.empty((2, n1 + 1, N_WF))
    H = np.empty((n1, n1))
    bv = np.empty(n1)
    xv = np.empty(n1)
    out = np.empty(N_EVAL_OUT)
    evaluate(t, y, p, ch, fp, ts, us, k1, W, H, bv, xv, out)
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
    while t < t_end:
        if n_steps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        if h < 1e-12:
            status = STATUS_STEP_TOO_SMALL
            break
        last = False
        h_free = h
        if t + h >= t_end:
            h = t_end - t
            last = True
        for i in range(ny):
            yt[i] = y[i] + h * A21 * k1[i]
        evaluate(t + h / 5, yt, p, ch, fp, ts, us, k2, W, H, bv, xv, out)
        for i in range(ny):
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
        evaluate(t + 0.3 * h, yt, p, ch, fp, ts, us, k3, W, H, bv, xv, out)
        for i in range(ny):
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        evaluate(t + 0.8 * h, yt, p, ch, fp, ts, us, k4, W, H, bv, xv, out)
        for i in range(ny):
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        evaluate(t + 8 / 9 * h, yt, p, ch, fp, ts, us, k5, W, H, bv, xv, out)
        for i in range(ny):
            yt[i] = y[i] + h * (
                A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]
            )
        evaluate(t + h, yt, p, ch, fp, ts, us, k6, W, H, bv, xv, out)
        for i in range(ny):
            yn[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        evaluate(t + h, yn, p, ch, fp, ts, us, k7, W, H, bv, xv, out)
        err = 0.0
        finite = True
        for i in range(ny):
            e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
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
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err**-0.2)
            continue
        for i in range(ny):
            ydiff = yn[i] - y[i]
            bspl = h * k1[i] - ydiff
            rc[0, i] = y[i]
            rc[1, i] = ydiff
            rc[2, i] = bspl
            rc[3, i] = ydiff - h * k7[i] - bspl
            rc[4, i] = h * (
                D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]
            )
        t_new = t_end if last else t + h
        f_new, d_new = contact_flags(yn, p, ch, fp, W)
        for bit in (FLAG_PETIOLE, FLAG_LAMINA):
            if (f_old & bit) == (f_new & bit):
                continue
            a, b = t, t_new
            for _ in range(50):
                mid = 0.5 * (a + b)
                dense_eval(rc, t, h, mid, ytmp)
                fm, _ = contact_flags(ytmp, p, ch, fp, W)
                if (fm & bit) == (f_old & bit):
                    a = mid
                else:
                    b = mid
            if n_ev < ev.shape[0]:
                dense_eval(rc, t, h, b, ytmp)
                fb, db = contact_flags(ytmp, p, ch, fp, W)
                impact = (f_new & bit) != 0
                ev[n_ev, 0] = b
                ev[n_ev, 1] = 1.0 if impact else -1.0
                if bit == FLAG_PETIOLE:
                    ev[n_ev, 2] = LOC_PETIOLE
                    ev[n_ev, 3] = -1.0
                else:
                    st = db if impact else d_old
                    ev[n_ev, 2] = LOC_TIP if st == int(fp[3]) - 1 else LOC_LAMINA
                    ev[n_ev, 3] = st
                ev[n_ev, 4] = fb
            else:
                status = STATUS_EVENT_OVERFLOW
            n_ev += 1
        f_old, d_old = f_new, d_new
        while n_out < t_out.size and t_out[n_out] <= t_new:
            dense_eval(rc, t, h, t_out[n_out], ytmp)
            y_out[n_out, :] = ytmp
            n_out += 1
        t_last = t
        h_last = h
        t = t_new
        for i in range(ny):
            y[i] = yn[i]
            k1[i] = k7[i]
        n_steps += 1
        fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
        h = min((h_free if last else h) * fac, max_step)
    return status, t, y, h, n_out, n_ev, n_steps, t_last, h_last
