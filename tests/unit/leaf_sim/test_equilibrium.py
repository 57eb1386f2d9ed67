"""Static rest of the pair (equilibrium + assemble.start_state) over plausible petioles."""

import numpy as np
import pytest

from leaf_sim import assemble
from leaf_sim import dynamics as d
from leaf_sim.equilibrium import continuation
from leaf_sim.errors import ModelError
from leaf_sim.params import load_pair
from leaf_sim.wind import MODE_CONSTANT

# issue 16: fsolve found no rest for ~12 % of d 2.0-4.0 mm, lP 5/8 mm, mu 0.6/1/1.4, among them
# d = 3.7 mm with mu 0.6 / 1.0 and d = 2.5 mm with mu 1.0 (lP 5 mm); a coarse cut of that grid
GRID = [
    (dd, lp, mu)
    for dd in (2.0, 2.5, 3.0, 3.7, 4.0)
    for lp in (5e-3, 8e-3)
    for mu in (0.6, 1.0, 1.4)
]


@pytest.mark.parametrize("d_mm,lp_m,mu", GRID)
def test_rest_position_is_found_and_is_a_rest(d_mm, lp_m, mu):
    pair = load_pair(
        overrides={"natural.petiole.d_m": d_mm * 1e-3, "natural.petiole_chord_m": lp_m, "mu": mu}
    )
    p, ts, us, nat, art = assemble.pack(pair)
    y = assemble.start_state(pair, p, nat, art)
    # judged by the equations of motion themselves (with the max(0, .) contact), not by the
    # solver's own smooth residual: no wind, zero velocity -> zero acceleration
    q = p.copy()
    q[d.G_U], q[d.G_WMODE] = 0.0, MODE_CONSTANT
    acc = d.rhs(0.0, y, q, np.zeros(1), np.zeros(1))[2:]
    # 1e-6 rad/s^2 against ~10^2 rad/s^2 of gravity alone: a rest to 1e-8 relative
    assert np.max(np.abs(acc)) < 1e-6, (y, acc)
    delta = d.penetration(y, p)
    # A rests on N (a hair inside the penalty surface), or (a soft natural petiole that sags
    # below A) the two hang apart at their own rests
    assert delta < 1e-2


def test_continuation_reports_a_lost_path():
    # x^2 = 1 - 2 lam has a solution only up to lam = 0.5
    with pytest.raises(ModelError, match="lost at lambda"):
        continuation(lambda x, lam: np.array([x[0] ** 2 - (1.0 - 2.0 * lam)]), [1.0])


def test_continuation_follows_a_stiff_coupled_path():
    # two soft springs coupled by a stiff one (1e4 x), the rigid pair's conditioning
    def r(x, lam):
        k = 1e4 * lam
        return np.array([x[0] - 1.0 + k * (x[0] - x[1]), x[1] + 1.0 - k * (x[0] - x[1])])

    x = continuation(r, [1.0, -1.0])
    k = 1e4
    exact = np.array([1.0, -1.0]) / (1.0 + 2.0 * k)  # from the linear system
    np.testing.assert_allclose(x, exact, rtol=1e-6, atol=1e-12)


def test_continuation_refuses_a_wrong_start():
    with pytest.raises(ModelError, match="not a solution at lambda = 0"):
        continuation(lambda x, lam: np.array([x[0] - 2.0]), [1.0])
