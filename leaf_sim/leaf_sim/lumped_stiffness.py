"""Kt and thetaE(phi) of a leaf from the NMSA beam solver (leaf_sim.petiole), cached."""

from __future__ import annotations

import dataclasses
from functools import lru_cache

from leaf_sim.params import PairParams, ThetaE


def resolve_stiffness(pair: PairParams) -> PairParams:
    """Replace Kt and thetaE(phi) of leaves with stiffness_source 'petiole' by the NMSA result."""
    out = pair
    for attr in ("natural", "artificial"):
        leaf = getattr(pair, attr)
        if leaf.stiffness_source != "petiole":
            continue
        res = petiole_lumped(
            attr,
            leaf.mass_kg,
            leaf.lever_m,
            leaf.petiole_chord_m,
            tuple(sorted(leaf.petiole.items())),
            pair.gravity_mps2,
        )
        if res is None:
            continue  # beam solver unavailable: keep the tabulated values
        kt, phi0, coeffs, rng = res
        # stiffness_source stays 'petiole': a later replace() of E, d, m or l recomputes it
        new = dataclasses.replace(leaf, kt_nm_per_rad=kt, theta_e=ThetaE(phi0, coeffs, rng))
        out = dataclasses.replace(out, **{attr: new})
    return out


@lru_cache(maxsize=64)
def petiole_lumped(
    kind: str, mass_kg: float, lever_m: float, chord_m: float, petiole_items: tuple, g: float
):
    """(Kt, phi0, (c0..c3), range) from leaf_sim.petiole, or None if it is not importable."""
    try:
        from leaf_sim import petiole as pet
    except ImportError:
        return None
    opts = dict(petiole_items)
    opts.pop("kind", None)
    if kind == "artificial":
        geom = pet.artificial_petiole(e_pa=float(opts["e_pa"]))
    else:
        geom = pet.natural_petiole(
            d_m=float(opts["d_m"]),
            e_pa=float(opts["e_pa"]),
            chord_m=chord_m,
            orientation=str(opts.get("orientation", "vertical_to_horizontal")),
        )
    resp = pet.analyse_petiole(geom, mass_kg, lever_m, g=g)
    table = resp.phi_table_rad
    rng = (float(min(table)), float(max(table)))
    coeffs = tuple(float(c) for c in resp.theta_e_poly)
    coeffs = (coeffs + (0.0, 0.0, 0.0, 0.0))[:4]
    return float(resp.kt_nm_per_rad), float(resp.phi0_rad), coeffs, rng
