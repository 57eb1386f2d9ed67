"""leaf_sim.flex_integrator (Rosenbrock-W) against scipy's Radau on the same equations.

U = 6 m/s, mu = 0.6, default laminae (3 hinges, strip wind, contact along the laminae): the
first 0.6 s hold the stiff petiole contact (eigenvalue ~ -1e4 +- 6e3i 1/s) and its release at
~0.35 s, the lamina tip staying in contact. Reference: solve_ivp(Radau, rtol 1e-8) on
leaf_sim.flexible.rhs from the same start state. Tolerance 1e-5 rad (measured 1e-7 over the
10 s run of bench/model.py at rtol 1e-6 against Radau rtol 1e-6).
"""

import numpy as np
from scipy.integrate import solve_ivp

from leaf_sim import flex_solver as fs
from leaf_sim import flexible as fx
from leaf_sim.params import load_pair

T_END_S = 0.6


def test_rosenbrock_run_matches_radau_through_the_petiole_release():
    pair = load_pair(overrides={"lamina_model": "flexible", "wind.speed_mps": 6.0, "mu": 0.6})
    res = fs.simulate_flexible(pair, T_END_S)
    assert res.ok, res.message
    m = res.model
    y0 = fs.start_state(pair, m)
    fs.freeze_wind_direction(m, y0)
    ref = solve_ivp(
        lambda t, y: fx.rhs(t, y, m.p, m.ch, m.fp, m.ts, m.us),
        (0.0, T_END_S),
        y0,
        method="Radau",
        rtol=1e-8,
        atol=1e-10,
        t_eval=res.t_s,
    )
    assert ref.success, ref.message
    n1 = m.n + 1
    assert np.max(np.abs(ref.y[[0, n1]].T - res.phi)) <= 1e-5
    # the petiole contact is released once, where the reference's petiole gap opens
    seps = [e for e in res.events if e.location == "petiole" and e.kind == "separation"]
    assert len(seps) == 1
    ref_obs = fs.observe(m, res.t_s, np.ascontiguousarray(ref.y.T))
    opened = res.t_s[np.flatnonzero(~ref_obs["petioles_in_contact"])[0]]
    assert abs(seps[0].t_s - opened) <= 1.5e-3  # one output interval (1 ms) and a margin
