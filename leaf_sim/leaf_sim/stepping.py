"""What the rigid and the flexible integrators share (compiled with numba): status codes, dense
output, contact-flag events located by bisection, and sampling the output grid.

leaf_sim.integrator (the rigid Eq. 1-4 pair, Dormand-Prince 5(4)) and leaf_sim.flex_integrator
(the flexible laminae, Rosenbrock-W ROS34PW2) differ only in how one step is taken; everything
after an accepted step -- which contact flags changed, where (bisection on the step's dense
output), and the samples inside the step -- is this module's, for both. The model is chosen by
a kind switch rather than a function argument: numba does not cache a kernel that takes another
kernel as an argument, and the flexible kernels take minutes to compile on a loaded machine.

numba's on-disk cache of a kernel is keyed on its own file only: this module inlines
leaf_sim.flexible.contact_flags and leaf_sim.dynamics.penetration, as flex_integrator inlines
flexible.evaluate and integrator inlines dynamics.evaluate -- after a change there, touch this
file and the integrators (or empty __pycache__) so that they recompile.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from leaf_sim.contact import touching
from leaf_sim.dynamics import penetration
from leaf_sim.flexible import FLAG_PETIOLE, contact_flags

STATUS_OK = 0
STATUS_STEP_TOO_SMALL = 1
STATUS_NOT_FINITE = 2
STATUS_MAX_STEPS = 3
STATUS_EVENT_OVERFLOW = 4  # non-fatal: integration finished, some events were not stored

STATUS_MESSAGES = {
    STATUS_OK: "ok",
    STATUS_STEP_TOO_SMALL: "step size fell below 1e-12 s (the model is too stiff or singular)",
    STATUS_NOT_FINITE: "the state became NaN/inf (diverging motion or invalid parameters)",
    STATUS_MAX_STEPS: "maximum number of steps reached before t_end",
    STATUS_EVENT_OVERFLOW: "ok, but more contact events than the event buffer holds",
}

KIND_RIGID = 0  # leaf_sim.dynamics: state (phi_N, phi_A, phi'_N, phi'_A), one contact flag
KIND_FLEXIBLE = 1  # leaf_sim.flexible: chains, petiole + along-lamina flags

DENSE_DP5 = 0  # Hairer's 4th-order continuous extension of DOPRI5: rc = 5 coefficient rows
DENSE_HERMITE = 1  # cubic Hermite: rc = (y0, y1, f0, f1)

BISECTIONS = 50


@njit(cache=True)
def dense(dense_kind: int, rc: np.ndarray, told: float, h: float, t: float, out: np.ndarray):
    """The state at t inside the step [told, told + h] from its dense output rc."""
    s = (t - told) / h
    if dense_kind == DENSE_DP5:
        s1 = 1.0 - s
        for i in range(out.size):
            out[i] = rc[0, i] + s * (rc[1, i] + s1 * (rc[2, i] + s * (rc[3, i] + s1 * rc[4, i])))
    else:
        s2 = s * s
        s3 = s2 * s
        h00 = 2 * s3 - 3 * s2 + 1
        h10 = s3 - 2 * s2 + s
        h01 = -2 * s3 + 3 * s2
        h11 = s3 - s2
        for i in range(out.size):
            out[i] = h00 * rc[0, i] + h01 * rc[1, i] + h * (h10 * rc[2, i] + h11 * rc[3, i])


@njit(cache=True)
def model_flags(kind: int, y: np.ndarray, p: np.ndarray, ch: np.ndarray, fp: np.ndarray, W):
    """(contact flags, index of the most distal touching station or -1) from the positions."""
    if kind == KIND_RIGID:
        return (FLAG_PETIOLE if touching(penetration(y, p)) else 0), -1
    return contact_flags(y, p, ch, fp, W)


@njit(cache=True)
def locate(
    kind: int,
    dense_kind: int,
    rc: np.ndarray,
    t: float,
    h: float,
    t_new: float,
    bit: int,
    f_old: int,
    p: np.ndarray,
    ch: np.ndarray,
    fp: np.ndarray,
    W: np.ndarray,
    ytmp: np.ndarray,
) -> float:
    """The first time in (t, t_new] where flag `bit` differs from f_old's (bisection on the dense
    output; ytmp is left holding the state there)."""
    a, b = t, t_new
    for _ in range(BISECTIONS):
        mid = 0.5 * (a + b)
        dense(dense_kind, rc, t, h, mid, ytmp)
        fm, _ = model_flags(kind, ytmp, p, ch, fp, W)
        if (fm & bit) == (f_old & bit):
            a = mid
        else:
            b = mid
    dense(dense_kind, rc, t, h, b, ytmp)
    return b


@njit(cache=True)
def sample(
    dense_kind: int,
    rc: np.ndarray,
    t: float,
    h: float,
    t_new: float,
    t_out: np.ndarray,
    y_out: np.ndarray,
    n_out: int,
    ytmp: np.ndarray,
) -> int:
    """Fill the output rows whose times fall in the step (up to t_new); returns the new count."""
    while n_out < t_out.size and t_out[n_out] <= t_new:
        dense(dense_kind, rc, t, h, t_out[n_out], ytmp)
        y_out[n_out, :] = ytmp
        n_out += 1
    return n_out
