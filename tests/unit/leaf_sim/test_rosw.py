"""leaf_sim.rosw: the ROS34PW2 tableau (order 3 with any Jacobian approximation: a W-method)
and the dense linear algebra the flexible integrator uses."""

import numpy as np
import pytest

from leaf_sim import rosw as rw

A = np.array(
    [[0, 0, 0, 0], [rw.A21, 0, 0, 0], [rw.A31, rw.A32, 0, 0], [rw.A41, rw.A42, rw.A43, 0]]
)
C = np.array(
    [[0, 0, 0, 0], [rw.C21, 0, 0, 0], [rw.C31, rw.C32, 0, 0], [rw.C41, rw.C42, rw.C43, 0]]
)
M = np.array([rw.M1, rw.M2, rw.M3, rw.M4])
E = np.array([rw.E1, rw.E2, rw.E3, rw.E4])
T = (0.0, rw.T2, rw.T3, rw.T4)


def _f(t, y):
    """A forced Duffing oscillator: nonlinear and non-autonomous."""
    return np.array([y[1], -4 * y[0] - 0.3 * y[1] - 0.5 * y[0] ** 3 + np.sin(3 * t)])


def _run(n, jac):
    h, y, t = 2.0 / n, np.array([1.0, 0.0]), 0.0
    for _ in range(n):
        w = np.eye(2) / (h * rw.GAMMA) - jac(y)
        u = []
        for i in range(4):
            yi = y + sum(A[i, j] * u[j] for j in range(i))
            rhs = _f(t + T[i] * h, yi) + sum(C[i, j] * u[j] for j in range(i)) / h
            u.append(np.linalg.solve(w, rhs))
        y = y + sum(M[j] * u[j] for j in range(4))
        t += h
    return y


@pytest.mark.parametrize(
    "jac",
    [
        lambda y: np.array([[0.0, 1.0], [-4 - 1.5 * y[0] ** 2, -0.3]]),  # exact
        lambda y: np.array([[0.0, 0.0], [-1.0, 0.0]]),  # crude: a W-method keeps its order
    ],
)
def test_order_three_with_exact_and_crude_jacobian(jac):
    ref = _run(1600, jac)
    errs = [np.linalg.norm(_run(n, jac) - ref) for n in (50, 100, 200)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 2.8), orders  # 3 in theory; 3.0-3.2 measured


def test_consistency_of_the_tableau():
    """sum b = 1 and the embedded weights also: the estimate vanishes for y' = const."""
    g_inv = np.linalg.inv(rw._GAMMA)
    assert rw._B.sum() == pytest.approx(1.0, abs=1e-14)
    assert rw._BHAT.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.allclose(M, rw._B @ g_inv) and np.allclose(E, (rw._B - rw._BHAT) @ g_inv)
    # stiffly accurate: the last stage's row of alpha + gamma is b
    assert np.allclose(rw._ALPHA[3] + rw._GAMMA[3], rw._B, atol=1e-14)


def test_lu_solve_against_numpy_with_pivoting():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(9, 9))
    a[0, 0] = 0.0  # needs a row exchange
    b = rng.normal(size=9)
    lu, piv, x = a.copy(), np.empty(9, dtype=np.int64), b.copy()
    assert rw.lu_factor(lu, piv, 9)
    rw.lu_solve(lu, piv, x, 9)
    assert np.allclose(x, np.linalg.solve(a, b), rtol=1e-12, atol=1e-12)
    assert not rw.lu_factor(np.zeros((3, 3)), np.empty(3, dtype=np.int64), 3)
