"""Adaptive Dormand-Prince 5(4) integrator with dense output and contact events (numba).

Why an explicit method although ode23s (stiff) was used in the paper: the stiffest mode is the
contact spring (kc = 2 N m/rad on Jt ~ 5e-6 kg m^2 -> ~80 Hz, |lambda| ~ 500 1/s); DP5 is
stable up to h ~ 6 ms at that rate, far above the 1-2 ms steps that accuracy and the contact
switching need anyway, so no Jacobian is needed. One compiled loop, no Python per step.

Dense output: Hairer's 4th-order continuous extension of DOPRI5. Events: a sign change of the
penetration delta over an accepted step is located by bisection on the dense output. What
follows an accepted step (events, samples) is leaf_sim.stepping's, shared with the flexible
model's integrator.

numba's cache of this module holds the inlined right-hand side (dynamics, wind) but is keyed
on this file only: a change there needs a change here (or an emptied __pycache__) to recompile.
(Changed with the dynamics' L_JT slot, issue 16.)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from leaf_sim import stepping as sp
from leaf_sim.dynamics import N_OBS, O_DDELTA, evaluate
from leaf_sim.stepping import (  # noqa: F401  (re-exported: the status codes' old home)
    STATUS_EVENT_OVERFLOW,
    STATUS_MAX_STEPS,
    STATUS_MESSAGES,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_STEP_TOO_SMALL,
)

EVENT_IMPACT = 1
EVENT_SEPARATION = -1

# Dormand-Prince 5(4) tableau
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = 71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40
D1, D3, D4 = -12715105075 / 11282082432, 87487479700 / 32700410799, -10690763975 / 1880347072
D5, D6, D7 = 701980252875 / 199316789632, -1453857185 / 822651844, 69997945 / 29380423


@njit(cache=True)
def dense_eval(rc: np.ndarray, told: float, h: float, t: float, out: np.ndarray) -> None:
    sp.dense(sp.DENSE_DP5, rc, told, h, t, out)


@njit(cache=True)
def integrate(
    t0: float,
    y0: np.ndarray,
    h0: float,
    t_end: float,
    t_out: np.ndarray,
    y_out: np.ndarray,
    p: np.ndarray,
    ts: np.ndarray,
    us: np.ndarray,
    rtol: float,
    atol: float,
    max_step: float,
    max_steps: int,
    ev_t: np.ndarray,
    ev_kind: np.ndarray,
    ev_vel: np.ndarray,
    rc: np.ndarray,
):
    """Integrate from t0 to exactly t_end; fill y_out rows for t_out in (t0, t_end].

    Returns (status, t, y, h_next, n_out, n_events, n_steps, t_last_step, h_last_step);
    rc receives the dense-output coefficients of the last accepted step.
    """
    y = y0.copy()
    t = t0
    h = min(h0, max_step)
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    k5 = np.empty(4)
    k6 = np.empty(4)
    k7 = np.empty(4)
    yt = np.empty(4)
    yn = np.empty(4)
    obs = np.empty(N_OBS)
    ytmp = np.empty(4)
    evaluate(t, y, p, ts, us, k1, obs, False)
    n_out = 0
    while n_out < t_out.size and t_out[n_out] <= t0:
        y_out[n_out, :] = y
        n_out += 1
    n_ev = 0
    n_steps = 0
    status = STATUS_OK
    t_last = t
    h_last = 0.0
    no_ch = np.zeros((1, 1, 1))  # the flexible model's tables: unused by the rigid kind
    no_fp = np.zeros(1)
    no_w = np.zeros((1, 1, 1))
    f_old, _ = sp.model_flags(sp.KIND_RIGID, y, p, no_ch, no_fp, no_w)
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
        for i in range(4):
            yt[i] = y[i] + h * A21 * k1[i]
        evaluate(t + h / 5, yt, p, ts, us, k2, obs, False)
        for i in range(4):
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
        evaluate(t + 0.3 * h, yt, p, ts, us, k3, obs, False)
        for i in range(4):
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        evaluate(t + 0.8 * h, yt, p, ts, us, k4, obs, False)
        for i in range(4):
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        evaluate(t + 8 / 9 * h, yt, p, ts, us, k5, obs, False)
        for i in range(4):
            yt[i] = y[i] + h * (
                A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]
            )
        evaluate(t + h, yt, p, ts, us, k6, obs, False)
        for i in range(4):
            yn[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        evaluate(t + h, yn, p, ts, us, k7, obs, False)
        err = 0.0
        finite = True
        for i in range(4):
            e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
            sc = atol + rtol * max(abs(y[i]), abs(yn[i]))
            err += (e / sc) ** 2
            if not math.isfinite(yn[i]):
                finite = False
        err = math.sqrt(err / 4.0)
        if not finite or not math.isfinite(err):
            if h < 1e-9:
                status = STATUS_NOT_FINITE
                break
            h *= 0.1
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err**-0.2)
            continue
        # accepted: dense-output coefficients
        for i in range(4):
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
        f_new, _ = sp.model_flags(sp.KIND_RIGID, yn, p, no_ch, no_fp, no_w)
        if f_new != f_old:
            b = sp.locate(
                sp.KIND_RIGID, sp.DENSE_DP5, rc, t, h, t_new, 1, f_old, p, no_ch, no_fp, no_w, ytmp
            )
            if n_ev < ev_t.size:
                evaluate(b, ytmp, p, ts, us, k2, obs)
                ev_t[n_ev] = b
                ev_kind[n_ev] = EVENT_IMPACT if f_new else EVENT_SEPARATION
                ev_vel[n_ev] = obs[O_DDELTA]
            else:
                status = STATUS_EVENT_OVERFLOW
            n_ev += 1
        f_old = f_new
        n_out = sp.sample(sp.DENSE_DP5, rc, t, h, t_new, t_out, y_out, n_out, ytmp)
        t_last = t
        h_last = h
        t = t_new
        for i in range(4):
            y[i] = yn[i]
            k1[i] = k7[i]
        n_steps += 1
        fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
        # after a step clipped to t_end, continue from the unclipped size (Stepper calls)
        h = min((h_free if last else h) * fac, max_step)
    return status, t, y, h, n_out, n_ev, n_steps, t_last, h_last
