"""Rosenbrock-W method ROS34PW2 (Rang & Angermann 2005, BIT 45:761): the tableau, transformed
for a stage loop without Jacobian-vector products, and the small dense linear algebra.

Why a Rosenbrock-W method for the flexible model: its fastest mode is the stiff petiole
penalty (kc = 2 N m/rad) acting on the light root piece of a lamina chain (an eigenvalue of
~ -1e4 +- 6e3i 1/s at rest in contact, against ~ -1e3 for the next ones): an explicit method is
stability-limited to h ~ 0.3 ms there. ROS34PW2 is L-stable, stiffly accurate, of order 3 with
an embedded order-2 estimate, and a W-method: its order holds with any matrix in place of the
Jacobian, so one finite-difference Jacobian serves several steps (refreshed where the contact
set changes, after a rejected step, and every few steps).

Stage form (Hairer & Wanner, Solving ODEs II, IV.7, the transformed variables
u_i = sum_j gamma_ij k_j): (I / (h gamma) - J) u_i = f(t + alpha_i h, y + sum_j a_ij u_j)
+ sum_j c_ij u_j / h; y1 = y + sum_j m_j u_j; error estimate sum_j (m_j - mhat_j) u_j.
The time derivative of f is left out of the stage equations: for a W-method that is an
admissible Jacobian approximation of the autonomised system, not a loss of order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

GAMMA = 0.435866521508459
# original coefficients alpha_ij, gamma_ij (i > j), b, bhat (Rang & Angermann 2005, Table 4)
_ALPHA = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [0.87173304301691801, 0.0, 0.0, 0.0],
        [0.84457060015369423, -0.11299064236484185, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]
)
_GAMMA = np.array(
    [
        [GAMMA, 0.0, 0.0, 0.0],
        [-0.87173304301691801, GAMMA, 0.0, 0.0],
        [-0.90338057013044082, 0.054180672388095326, GAMMA, 0.0],
        [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, GAMMA],
    ]
)
_B = np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, GAMMA])
_BHAT = np.array([0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295])

_GINV = np.linalg.inv(_GAMMA)
_A_T = _ALPHA @ _GINV
_C_T = np.diag(np.diag(_GINV)) - _GINV
_M_T = _B @ _GINV
_E_T = (_B - _BHAT) @ _GINV
STAGE_T = tuple(float(x) for x in _ALPHA.sum(axis=1))
# compile-time constants for numba (global tuples are frozen into the kernel)
A21 = float(_A_T[1, 0])
A31, A32 = float(_A_T[2, 0]), float(_A_T[2, 1])
A41, A42, A43 = float(_A_T[3, 0]), float(_A_T[3, 1]), float(_A_T[3, 2])
C21 = float(_C_T[1, 0])
C31, C32 = float(_C_T[2, 0]), float(_C_T[2, 1])
C41, C42, C43 = float(_C_T[3, 0]), float(_C_T[3, 1]), float(_C_T[3, 2])
M1, M2, M3, M4 = (float(x) for x in _M_T)
E1, E2, E3, E4 = (float(x) for x in _E_T)
T2, T3, T4 = STAGE_T[1], STAGE_T[2], STAGE_T[3]
ORDER_EMBEDDED = 2  # the error estimate is O(h^3): step factor err^(-1/3)


@njit(cache=True)
def lu_factor(a: np.ndarray, piv: np.ndarray, n: int) -> bool:
    """In-place LU with partial pivoting of the leading n x n block; False if singular."""
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        piv[k] = p
        if big == 0.0 or not math.isfinite(big):
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@njit(cache=True)
def lu_solve(a: np.ndarray, piv: np.ndarray, b: np.ndarray, n: int) -> None:
    """b <- A^-1 b with the factors of lu_factor."""
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]
