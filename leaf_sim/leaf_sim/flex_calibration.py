"""The flexible model's own petiole calibration from the Fig. 5 drop test (issue 16).

The packaged petioles (E_PET of the artificial film, d of the natural petiole) were calibrated
on Eq. 1's rigid lamina with its point mass m l^2. The flexible model has the lamina's
distributed inertia J_P (~1.33 m l^2) and its bending, so the same petioles drop at 2.72 /
3.45 Hz instead of 3.52 / 4.64 Hz. Each leaf YAML therefore carries a separate section
``flexible_calibration`` (values fitted by ``drop_test --lamina flexible --calibrate``), used
only where ``lamina_model`` is ``flexible`` (``assemble.effective_leaves``); the rigid model never
reads it. Keys:

* ``e_pa``: the petiole's modulus; for a leaf whose lamina has a layer named PET (the artificial
  leaf: one 200 um PET film forms petiole and blade) the same value is that layer's modulus, so
  the fit changes one material value, not two independent stiffnesses.
* ``d_m``: the (natural) petiole's diameter.
* ``kt_nm_per_rad``: a lumped Kt (table stiffness) instead of a material/geometry value.
* ``damping_nms_per_rad``: the petiole's R of the flexible drop.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import least_squares

from leaf_sim.errors import ModelError
from leaf_sim.params import LeafParams, ThetaE, check_range

CAL_RANGES = {  # wide on purpose: an effective value outside the material's range is a finding
    "e_pa": (1e5, 1e11, "Pa"),
    "d_m": (2e-4, 2e-2, "m"),
    "kt_nm_per_rad": (1e-6, 10.0, "N m/rad"),
    "damping_nms_per_rad": (0.0, 1.0, "N m s/rad"),
}
FIT_CHOICES = ("e_pa", "d_m", "kt_nm_per_rad")
FILM_LAYER = "PET"
SOURCE = "fitted: Fig. 5 drop test, flexible model"


def validate(cal: dict, prefix: str) -> None:
    unknown = set(cal) - set(CAL_RANGES)
    if unknown:
        raise ModelError(
            f"{prefix}.flexible_calibration: unknown key(s) {sorted(unknown)}; "
            f"allowed {sorted(CAL_RANGES)}"
        )
    for key, (lo, hi, unit) in CAL_RANGES.items():
        if key in cal:
            check_range(f"{prefix}.flexible_calibration.{key}", cal[key], lo, hi, unit)
    if "kt_nm_per_rad" in cal and ("e_pa" in cal or "d_m" in cal):
        raise ModelError(
            f"{prefix}.flexible_calibration: give kt_nm_per_rad or e_pa/d_m, not both"
        )


def _film_layers(lamina: dict, e_pa: float) -> dict:
    layers = lamina.get("layers")
    if not layers or not any(ly.get("name") == FILM_LAYER for ly in layers):
        return lamina
    new = dict(lamina)
    new["layers"] = [dict(ly, e_pa=e_pa) if ly.get("name") == FILM_LAYER else ly for ly in layers]
    return new


def calibrated(leaf: LeafParams, g: float = 9.806, cal: dict | None = None) -> LeafParams:
    """The leaf as the flexible model uses it: its flexible_calibration (or cal) applied, Kt and
    thetaE(phi) recomputed by the NMSA where E or d changed; the result carries no calibration
    any more (applying twice changes nothing)."""
    cal = leaf.flexible_calibration if cal is None else cal
    if not cal:
        return leaf
    validate(cal, leaf.name)
    petiole, lamina = dict(leaf.petiole), dict(leaf.lamina)
    kt, theta = leaf.kt_nm_per_rad, leaf.theta_e
    source = leaf.stiffness_source
    for key in ("e_pa", "d_m"):
        if key in cal:
            petiole[key] = float(cal[key])
    if "e_pa" in cal:
        lamina = _film_layers(lamina, float(cal["e_pa"]))
    if "e_pa" in cal or "d_m" in cal:
        from leaf_sim.lumped_stiffness import petiole_lumped

        res = petiole_lumped(
            str(petiole.get("kind", leaf.name)),
            leaf.mass_kg,
            leaf.lever_m,
            leaf.petiole_chord_m,
            tuple(sorted(petiole.items())),
            g,
        )
        if res is None:
            raise ModelError("flexible_calibration: E or d needs the beam solver leaf_sim.petiole")
        kt, phi0, coeffs, rng = res
        theta, source = ThetaE(phi0, coeffs, rng), "petiole"
    if "kt_nm_per_rad" in cal:
        kt, source = float(cal["kt_nm_per_rad"]), "table"
    damping = leaf.damping_nms_per_rad
    if "damping_nms_per_rad" in cal:
        damping = float(cal["damping_nms_per_rad"])
    return dataclasses.replace(
        leaf,
        petiole=petiole,
        lamina=lamina,
        kt_nm_per_rad=kt,
        theta_e=theta,
        stiffness_source=source,
        damping_nms_per_rad=damping,
        flexible_calibration={},
    )


def fit_flexible_drop(
    t_s,
    values,
    leaf: LeafParams,
    *,
    which: str,
    g: float = 9.806,
    segments: int = 3,
):
    """`which` (e_pa, d_m or kt_nm_per_rad) and R such that the flexible drop (leaf_sim.flex_drop:
    the lamina bending, J_P) has the record's frequency and log decrement -- the two numbers a
    Fig. 5 drop gives (identify.natural_frequency_hz / log_decrement on both).

    Why not a least-squares fit of the waveform (identify.fit_drop's way): the flexible drop's
    shape (its bending mode, its sag) differs from a rigid lamina's, so a waveform fit to the
    rigid model's curve trades frequency for shape (it left the artificial leaf at 3.48 Hz for a
    3.52 Hz record). leaf: the effective leaf (R set), its flexible_calibration ignored.
    Returns identify.DropFit; extra_std / damping_std hold the change of the value for a 1 %
    change of the record's frequency / log decrement (the sensitivity, not a noise figure)."""
    from leaf_sim.flex_drop import simulate_drop_flexible
    from leaf_sim.identify import DropFit, _check_record, log_decrement, natural_frequency_hz

    if which not in FIT_CHOICES:
        raise ModelError(f"calibration parameter {which!r}; allowed {list(FIT_CHOICES)}")
    if which == "d_m" and "d_m" not in leaf.petiole:
        raise ModelError(f"the {leaf.name} petiole has no diameter d; fit 'e_pa'")
    if leaf.damping_nms_per_rad is None:
        raise ModelError("fit_flexible_drop: leaf.damping_nms_per_rad must be set")
    t, x = _check_record(t_s, values)
    f_rec = natural_frequency_hz(t, x)
    d_rec, zeta = log_decrement(t, x)
    v0 = float(leaf.kt_nm_per_rad if which == "kt_nm_per_rad" else leaf.petiole[which])
    base = dataclasses.replace(leaf, flexible_calibration={})

    def make(p: np.ndarray) -> LeafParams:
        cal = {which: math.exp(p[0]), "damping_nms_per_rad": math.exp(p[1])}
        return calibrated(base, g, cal)

    def figures(p: np.ndarray) -> np.ndarray:
        y = simulate_drop_flexible(make(p), t, g=g, quantity="y_c", segments=segments)
        return np.array([math.log(natural_frequency_hz(t, y)), math.log(log_decrement(t, y)[0])])

    target = np.array([math.log(f_rec), math.log(d_rec)])
    p0 = np.array([math.log(v0), math.log(leaf.damping_nms_per_rad)])
    sol = least_squares(
        lambda p: figures(p) - target,
        p0,
        method="trf",
        bounds=(p0 - 4.0, p0 + 4.0),
        diff_step=1e-2,  # the zero-crossing estimators are piecewise smooth: not too small
        xtol=1e-6,
        ftol=1e-10,
    )
    best = make(sol.x)
    val = math.exp(sol.x[0])
    try:  # dlog(value)/dlog(record figure): how far 1 % in the record moves each value
        sens = np.linalg.inv(sol.jac)
    except np.linalg.LinAlgError:
        sens = np.full((2, 2), np.nan)
    y = simulate_drop_flexible(best, t, g=g, quantity="y_c", segments=segments)
    return DropFit(
        kt_nm_per_rad=float(best.kt_nm_per_rad),
        kt_std=math.nan,
        damping_nms_per_rad=float(best.damping_nms_per_rad),
        damping_std=float(best.damping_nms_per_rad * abs(sens[1, 1]) * 0.01),
        frequency_hz=f_rec,
        log_decrement=d_rec,
        damping_ratio=zeta,
        residual_rms=float(np.sqrt(np.mean((y - y.mean() - (x - x.mean())) ** 2))),
        extra_name=which,
        extra_value=val,
        extra_std=float(val * abs(sens[0, 0]) * 0.01),
        success=bool(sol.success) and float(np.max(np.abs(sol.fun))) < 1e-3,
        message=f"{sol.message}; |log mismatch| {float(np.max(np.abs(sol.fun))):.2g}",
    )
