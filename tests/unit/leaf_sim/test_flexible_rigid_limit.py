"""The flexible model with very stiff laminae reproduces the rigid model (issue 16).

Same loads as the rigid model: the wind as Eq. 2 at the lamina centre (wind_load='centre'), the
petiole contact Eq. 3-4 with its damping designed on the whole leaf (contact_inertia='leaf'),
and the rigid model given the flexible lamina's distributed inertia J_P and mass centroid
(inertia_kgm2, lever_m): the flexible equations then differ only by the bending of the
laminae, which EI x 1e4 makes 1e-4 of the nominal (measured: max |dphi| 2.6e-4 rad at
EI x 1e3, 8.9e-5 at 3e3, 8.0e-5 at 1e4 over 1.5 s, set by the start state; over 10 s at EI x 1e4
8.0e-5 at t = 0 and 1.7e-5 after). Tolerance 1e-4 rad over the issue's 10 s run (the stiff
chain's ~10 kHz modes are no cost to the flexible model's implicit integrator).
"""

import dataclasses

import numpy as np

from leaf_sim.flex_solver import simulate_flexible
from leaf_sim.laminate import blade, with_distributed_inertia
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate

T_END_S = 10.0


def _stiff_pair(u):
    pair = load_pair(overrides={"wind.speed_mps": u, "lamina_segments": 3})
    leaves = {}
    for name in ("natural", "artificial"):
        leaf = getattr(pair, name)
        lam = dict(leaf.lamina)
        lam["ei_nm2"] = 1e4 * blade(leaf).ei_nm2
        lam["damping_ratio"] = 0.0
        # lever = the blade's mass centroid (A: 50.04 mm, not the YAML's 50.0), so that the
        # Eq. 2 centre, the Eq. 3-4 point and gravity's arm are the same point in both models
        # the same petiole in both models: the flexible model's calibrated one is not this test's
        leaf = dataclasses.replace(
            leaf,
            lamina=lam,
            stiffness_source="table",
            lever_m=blade(leaf).centroid_m(),
            flexible_calibration={},
        )
        leaves[name] = leaf
    return dataclasses.replace(pair, **leaves)


def _rigid_twin(pair):
    out = {}
    for name in ("natural", "artificial"):
        leaf = getattr(pair, name)
        b = blade(leaf)
        assert leaf.lever_m == b.centroid_m()
        out[name] = with_distributed_inertia(leaf)
    return dataclasses.replace(pair, **out)


def test_stiff_flexible_model_is_the_rigid_model_at_6_mps():
    pair = _stiff_pair(6.0)
    rig = simulate(_rigid_twin(pair), T_END_S)
    flex = simulate_flexible(
        dataclasses.replace(pair, lamina_model="flexible"),
        T_END_S,
        wind_load="centre",
        contact_inertia="leaf",
        lamina_contact=False,
    )
    assert rig.ok and flex.ok, (rig.message, flex.message)
    dphi = np.max(np.abs(flex.phi - rig.phi))
    assert np.ptp(rig.phi[:, 1]) > 0.05  # the run moves (not a trivial rest)
    assert dphi <= 1e-4, dphi
