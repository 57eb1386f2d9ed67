"""Static rest positions: a homotopy (continuation) solve that any model can use.

Why not one Newton/fsolve on the equations of motion: the penalty contact is ~10^3 times
stiffer than the petioles (kc = 2 N m/rad against Kt ~ 2e-3 N m/rad) and switches off with a
kink at zero penetration; the rest position sits a hair inside the contact, right next to the
kink, and fsolve stalled there for ~12 % of plausible petioles ("no static contact equilibrium
of the pair found"). Here the contact is kept active (a linear spring on the penetration,
no max(0, .)) so the equations are smooth, scaled to O(1), and the contact stiffness is ramped
from 0 (each part at its own rest, known) to its value (lambda = 0 -> 1), each step solved by
Newton from the previous solution, with the step halved when Newton does not converge. At the
end the caller checks that the contact is really active (penetration > 0); otherwise the parts
do not touch at rest and their free rest positions are the answer.

`continuation(residual, x0)` is generic (any number of unknowns, e.g. a flexible lamina's
segment angles): residual(x, lam) -> r with r(x0, 0) = 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from leaf_sim.errors import ModelError


def newton(
    residual: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    *,
    tol: float = 1e-10,
    max_iter: int = 40,
    max_step: float = 0.2,
) -> tuple[np.ndarray, bool]:
    """Damped Newton with a central-difference Jacobian; steps limited to max_step (rad) and
    backtracked until |r| decreases. Returns (x, converged: max|r| <= tol)."""
    x = np.array(x0, dtype=float)
    r = residual(x)
    n = x.size
    for _ in range(max_iter):
        norm = float(np.max(np.abs(r)))
        if not math.isfinite(norm):
            return x, False
        if norm <= tol:
            return x, True
        jac = np.empty((r.size, n))
        for j in range(n):
            h = 1e-7 * max(1.0, abs(x[j]))
            e = np.zeros(n)
            e[j] = h
            jac[:, j] = (residual(x + e) - residual(x - e)) / (2 * h)
        try:
            dx = np.linalg.lstsq(jac, -r, rcond=None)[0]
        except np.linalg.LinAlgError:
            return x, False
        big = float(np.max(np.abs(dx)))
        if big > max_step:
            dx *= max_step / big
        for _ in range(30):  # backtracking line search on max|r|
            xn = x + dx
            rn = residual(xn)
            if np.all(np.isfinite(rn)) and np.max(np.abs(rn)) < norm:
                break
            dx *= 0.5
        else:
            return x, False
        x, r = xn, rn
    return x, bool(np.max(np.abs(r)) <= tol)


def continuation(
    residual: Callable[[np.ndarray, float], np.ndarray],
    x0,
    *,
    tol: float = 1e-10,
    first_step: float = 0.05,
    min_step: float = 1e-6,
) -> np.ndarray:
    """Follow r(x, lam) = 0 from (x0, lam = 0) to lam = 1; ModelError if the path is lost."""
    x = np.array(x0, dtype=float)
    r0 = residual(x, 0.0)
    if not np.all(np.isfinite(r0)) or np.max(np.abs(r0)) > 1e-6:
        raise ModelError(
            f"continuation: x0 = {x0!r} is not a solution at lambda = 0 "
            f"(max |r| = {np.max(np.abs(r0)):.3g})"
        )
    lam, step = 0.0, first_step
    x_prev, lam_prev = x.copy(), 0.0
    while lam < 1.0:
        lam_new = min(1.0, lam + step)
        # secant predictor along the path, then Newton at fixed lambda
        guess = x if lam == lam_prev else x + (x - x_prev) * (lam_new - lam) / (lam - lam_prev)

        def at(v: np.ndarray, lam_new: float = lam_new) -> np.ndarray:
            return residual(v, lam_new)

        xn, ok = newton(at, guess, tol=tol)
        if not ok and lam != lam_prev:
            xn, ok = newton(at, x, tol=tol)
        if ok:
            x_prev, lam_prev = x, lam
            x, lam = xn, lam_new
            step = min(step * 2.0, 0.25)
            continue
        step *= 0.5
        if step < min_step:
            raise ModelError(
                f"no rest position found: the solution path was lost at "
                f"lambda = {lam:.6g} of 1 (contact stiffness ramp)"
            )
    return x
