"""Penalty contact between the leaves (Eqs. 3-4): A must stay on top of N.

gamma_J = atan2(yC_J, xC_J) is the angle of the lamina centre C seen from O (both O at the
origin, notes sect. 4). Penetration delta = gamma_N - gamma_A > 0 means A is below N.
Contact moment (Kelvin-Voigt on delta, no adhesion): Mc = max(0, kc delta + cc delta').
It acts as generalised forces Q_A = +Mc dgamma_A/dphi_A and Q_N = -Mc dgamma_N/dphi_N, which is
the work-consistent form of a spring on the gamma penetration.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def centre(phi: float, th: float, dth: float, lever: float, chord: float):
    """(xC, yC, gamma, dgamma/dphi) for chord angle phi and apex angle thE (Eq. 4)."""
    xc = chord * math.cos(phi) + lever * math.cos(th)
    yc = chord * math.sin(phi) + lever * math.sin(th)
    dx = -chord * math.sin(phi) - lever * math.sin(th) * dth
    dy = chord * math.cos(phi) + lever * math.cos(th) * dth
    r2 = xc * xc + yc * yc
    return xc, yc, math.atan2(yc, xc), (xc * dy - yc * dx) / r2


@njit(cache=True)
def centre_sc(sp: float, cp: float, st: float, ct: float, dth: float, lever: float, chord: float):
    """centre() from precomputed sin/cos of phi and thE."""
    xc = chord * cp + lever * ct
    yc = chord * sp + lever * st
    dx = -chord * sp - lever * st * dth
    dy = chord * cp + lever * ct * dth
    return xc, yc, math.atan2(yc, xc), (xc * dy - yc * dx) / (xc * xc + yc * yc)


@njit(cache=True)
def wrap_angle(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


@njit(cache=True)
def touching(delta: float) -> bool:
    """Penetration only counts for 0 < delta < 90 deg: a leaf that flipped round (gamma wraps
    past +-180 deg) is on the far side, not inside the other leaf."""
    return 0.0 < delta < 0.5 * math.pi


@njit(cache=True)
def contact_moment(delta: float, ddelta: float, kc: float, cc: float) -> float:
    if not touching(delta):
        return 0.0
    m = kc * delta + cc * ddelta
    return m if m > 0.0 else 0.0


def contact_damping(kc: float, jt_a: float, jt_n: float, zeta: float) -> float:
    """cc for a contact damping ratio zeta on the reduced inertia (notes sect. 4)."""
    return 2.0 * zeta * math.sqrt(kc * jt_a * jt_n / (jt_a + jt_n))
