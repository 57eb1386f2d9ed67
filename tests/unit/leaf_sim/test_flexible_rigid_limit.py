"""The flexible model with very stiff laminae reproduces the rigid model (issue 16).

Same loads as the rigid model: the wind as Eq. 2 at the lamina centre (wind_load='centre'), the
petiole contact Eq. 3-4 with its damping designed on the whole leaf (contact_inertia='leaf'),
and the rigid model given the flexible lamina's distributed inertia J_P and mass centroid
(inertia_kgm2, lever_m): the flexible equations then differ only by the bending of the
laminae, which EI x 1e4 makes 1e-4 of the nominal (measured: max |dphi| 2.6e-4 rad at
EI x 1e3, 8.9e-5 at 3e3, 8.0e-5 at 1e4, set by the start state). Tolerance 1e-4 rad (the issue's).
Shortened to 1.5 s of model time (the issue asks 10 s; too slow for a unit test with the
stiff chain's ~10 kHz modes on an explicit integrator -- see docs/model.md).
"""

import dataclasses

import numpy as np

from leaf_sim.flex_solver import simulate_flexible
from leaf_sim.laminate import blade, with_distributed_inertia
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate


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
        leaf = dataclasses.replace(
            leaf, lamina=lam, stiffness_source="table", lever_m=blade(leaf).centroid_m()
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
    rig = simulate(_rigid_twin(pair), 1.5)
    flex = simulate_flexible(
        dataclasses.replace(pair, lamina_model="flexible"),
        1.5,
        wind_load="centre",
        contact_inertia="leaf",
        lamina_contact=False,
    )
    assert rig.ok and flex.ok, (rig.message, flex.message)
    dphi = np.max(np.abs(flex.phi - rig.phi))
    assert np.ptp(rig.phi[:, 1]) > 0.05  # the run moves (not a trivial rest)
    assert dphi <= 1e-4, dphi
