"""Design sweep U x mu x kappa (Eq. 7) in parallel; the paper's 45-run grid is the default."""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass

import numpy as np

from leaf_sim import damage
from leaf_sim.errors import ModelError
from leaf_sim.outcome import DEFAULT_FLIP_ANGLE_RAD, classify
from leaf_sim.params import PairParams, load_pair

PAPER_U = (4.0, 5.0, 6.0, 8.0, 10.0)
PAPER_MU = (0.6, 1.0, 1.4)
PAPER_KAPPA = (0.6, 1.0, 1.4)
TAU_ULTIMATE_PA = damage.TAU_U_PA  # paper: mean ultimate shear stress, 0.74 MPa
ITO_ULTIMATE_STRAIN = damage.ITO_ULTIMATE_STRAIN  # paper, after Cairns et al. 2001: 0.022


STATUSES = ("ok", "failed", "setup_failed", "crashed")


@dataclass(frozen=True)
class RunResult:
    """One sweep point. outcome is one of OUTCOME_NAMES, or "failed" (status/message say why).

    status: ok; failed (the solver stopped; figures up to there); setup_failed (no run: bad
    parameters, no rest position, ...); crashed (an unexpected error in the worker).
    valid / valid_until_s / invalid_reason: the run stayed inside the petioles' beam tables
    (leaf_sim.validity) up to valid_until_s; every figure except the flip class is taken from
    that valid part only (after a flip the tables are extrapolated: not physics).
    max_petiole_stress_pa: Jourawski shear at the natural petiole base from the added loads
    (A's weight, inertia, wind; max over time); safety_factor = breaking shear force / that
    load (the paper's m_add/m_device when there is no wind); max_ito_strain of the artificial
    petiole's ITO layer (curvature of the dynamics' petiole at phi_A times the ITO fibre
    distance of the laminate, max over time), ito_cracks if > 0.022.

    lamina: the model of the run, rigid (Eq. 1-4) or flexible (leaf_sim.flex_solver). With
    flexible laminae the outcome, impacts, contact fraction and separation are those of the
    *laminae* (their smallest gap along them, lamina_gap_min_m: where the TENG faces touch),
    petiole_contact_fraction the time share the petioles touch (rigid: NaN), and the petiole
    stress / safety factor are not computed (NaN: Eq. 5's lumped y_c'' is not the bent
    laminae's); the ITO strain is the petiole's, the same petiole model as the dynamics'.
    """

    u_mps: float
    mu: float
    kappa: float
    t_end_s: float
    outcome: str
    impact_rate_hz: float
    n_impacts: int
    contact_fraction: float
    mean_separation_m: float
    max_phi_artificial_rad: float
    max_petiole_stress_pa: float
    safety_factor: float
    max_ito_strain: float
    ito_cracks: bool
    valid: bool
    valid_until_s: float
    invalid_reason: str
    status: str
    message: str
    lamina: str = "rigid"
    petiole_contact_fraction: float = float("nan")

    def to_row(self) -> dict:
        return asdict(self)


CSV_FIELDS = tuple(RunResult.__dataclass_fields__)


def _no_run(
    u_mps: float,
    mu: float,
    kappa: float,
    t_end_s: float,
    status: str,
    message: str,
    lamina: str = "rigid",
) -> RunResult:
    nan = float("nan")
    return RunResult(
        float(u_mps),
        float(mu),
        float(kappa),
        float(t_end_s),
        "failed",
        nan,
        0,
        nan,
        nan,
        nan,
        nan,
        nan,
        nan,
        False,
        False,
        0.0,
        "",
        status,
        message,
        lamina,
    )


def ito_strain_table(pair: PairParams) -> tuple[np.ndarray, np.ndarray]:
    """(phi_A table, ITO strain table) of the artificial petiole *as the dynamics models it*.

    One petiole model: the curvature comes from the same NMSA petiole that gives Kt and
    theta_E(phi) to the dynamics (PET at the calibrated E_PET, which stands for the whole
    laminate's bending stiffness: the drop test calibrated it); the laminate (PET/ITO/silicone)
    only gives the ITO fibre's distance from its neutral axis. The curvature at a given phi does
    not depend on the lamina's mass (the load only scales along the table), so one table
    serves every mu. The flexible model's petiole is its calibrated one (flexible_calibration).
    """
    from leaf_sim import petiole, sections

    a = pair.artificial
    if pair.lamina_model == "flexible":
        from leaf_sim.flex_calibration import calibrated

        a = calibrated(a, pair.gravity_mps2)
    e = float(a.petiole.get("e_pa", 4.5e9))
    geom = petiole.artificial_petiole(e_pa=e)
    resp = petiole.analyse_petiole(geom, a.mass_kg, a.lever_m, g=pair.gravity_mps2)
    width = float(a.area_m2 / a.lamina_length_m)
    laminate = sections.layered(width, sections.artificial_leaf_layers(e_pet_pa=e))
    z_ito = laminate.distance_from_neutral_axis_m(petiole.ITO_LAYER)[1]
    return (np.asarray(resp.phi_table_rad), np.asarray(resp.max_curvature_table_per_m) * z_ito)


def ito_table(pair: PairParams):
    """Kept name: the sweep's ITO table (ito_strain_table)."""
    return ito_strain_table(pair)


def run_one(
    pair: PairParams,
    u_mps: float,
    mu: float,
    kappa: float,
    t_end_s: float,
    ito_table=None,
    settle_s: float = 0.0,
) -> RunResult:
    """One sweep point (top-level, picklable). Never raises for a bad point: the row says."""
    from leaf_sim import validity

    lamina = pair.lamina_model
    try:
        p = pair.replace({"wind.speed_mps": float(u_mps), "mu": float(mu), "kappa": float(kappa)})
        res = simulate_run(p, t_end_s)
    except ModelError as exc:
        return _no_run(u_mps, mu, kappa, t_end_s, "setup_failed", str(exc), lamina)
    if len(res.t_s) < 2:
        return _no_run(u_mps, mu, kappa, t_end_s, res.status, res.message, lamina)
    bad, why = validity.first_invalid(res.phi, validity.ranges(p))
    n_valid = res.t_s.size if bad is None else bad
    valid_until = float(res.t_s[-1]) if bad is None else float(res.t_s[bad])
    flipped = bool(np.nanmax(res.phi[:, 1]) > DEFAULT_FLIP_ANGLE_RAD)
    if n_valid < 2:  # invalid from the start: no physics to report
        row = _no_run(u_mps, mu, kappa, t_end_s, res.status, res.message, lamina)
        return dataclasses.replace(
            row,
            outcome="flip" if flipped else "failed",
            valid_until_s=valid_until,
            invalid_reason=why,
        )
    flexible = lamina == "flexible"
    # the laminae's contact: rigid Eq. 3-4's gap; flexible the smallest gap along the laminae
    gap_all = res.lamina_gap_min_m if flexible else res.gap_m
    t, gap, phi_a = res.t_s[:n_valid], gap_all[:n_valid], res.phi[:n_valid, 1]
    settle = min(settle_s, 0.5 * float(t[-1] - t[0]))
    oc = classify(t, gap, phi_a, settle_s=settle)
    outcome = "flip" if flipped else oc.name  # the one statement taken from beyond the tables
    d = float(p.natural.petiole.get("d_m", 3e-3))
    v_break = damage.breaking_shear_force_n(d, TAU_ULTIMATE_PA)
    if flexible:
        tau_max = safety = float("nan")
        keep = t >= t[0] + settle
        w = np.gradient(t)[keep]
        pet = float(np.sum(w * res.petioles_in_contact[:n_valid][keep]) / np.sum(w))
    else:
        v_max = float(np.max(_added_shear_n(p, res)[:n_valid]))
        tau_max = damage.jourawski_shear_stress_pa(v_max, d)
        safety = v_break / v_max if v_max > 0 else float("inf")
        pet = float("nan")
    strain = float("nan")
    if ito_table is not None:
        strain = float(np.max(np.interp(phi_a, *ito_table)))  # valid part: inside the table
    return RunResult(
        u_mps=float(u_mps),
        mu=float(mu),
        kappa=float(kappa),
        t_end_s=float(t_end_s),
        outcome=outcome if res.ok else "failed",
        impact_rate_hz=oc.impact_rate_hz,
        n_impacts=oc.n_impacts,
        contact_fraction=oc.contact_fraction,
        mean_separation_m=oc.mean_separation_m,
        max_phi_artificial_rad=oc.max_phi_artificial_rad,
        max_petiole_stress_pa=tau_max,
        safety_factor=safety,
        max_ito_strain=strain,
        ito_cracks=bool(strain > ITO_ULTIMATE_STRAIN),
        valid=bad is None,
        valid_until_s=valid_until,
        invalid_reason=why,
        status=res.status,
        message=res.message,
        lamina=lamina,
        petiole_contact_fraction=pet,
    )


def simulate_run(pair: PairParams, t_end_s: float):
    """The run of pair.lamina_model: solver.simulate (rigid) or flex_solver.simulate_flexible."""
    if pair.lamina_model == "flexible":
        from leaf_sim.flex_solver import simulate_flexible

        return simulate_flexible(pair, t_end_s)
    from leaf_sim.solver import simulate

    return simulate(pair, t_end_s)


def _added_shear_n(pair: PairParams, res) -> np.ndarray:
    """Shear at the natural petiole base from the loads *added* to the natural leaf, over time.

    Both laminae hang on the natural petiole (A is fixed on its first 5 mm); contact forces are
    internal. The base shear is the vertical resultant of weights, inertia (m yC'') and the
    normal wind forces M_wind / l along n = (-sin thE, cos thE); as in the paper's Table 1
    (leaf_sim.damage) the natural leaf's own weight is already inside tau_U and is removed.
    """
    from leaf_sim.assemble import effective_leaves

    leaves = effective_leaves(pair)
    dt = np.gradient(res.t_s)
    v = np.zeros(res.t_s.size)
    for j, leaf in enumerate(leaves):
        acc = np.gradient(np.gradient(res.y_c[:, j]) / dt) / dt
        f_wind_y = res.wind_moment_nm[:, j] / leaf.lever_m * np.cos(res.theta_e[:, j])
        v += leaf.mass_kg * (pair.gravity_mps2 + acc) - f_wind_y
    return np.abs(v - leaves[0].mass_kg * pair.gravity_mps2)


def _validate_values(name: str, values: Sequence[float], lo: float, hi: float) -> tuple:
    vals = tuple(float(v) for v in values)
    if not vals:
        raise ModelError(f"{name}: at least one value needed")
    for v in vals:
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ModelError(f"{name} value {v!r} out of range; allowed {lo:g}..{hi:g}")
    return vals


def run_sweep(
    u_values: Sequence[float] = PAPER_U,
    mu_values: Sequence[float] = PAPER_MU,
    kappa_values: Sequence[float] = PAPER_KAPPA,
    *,
    t_end_s: float = 10.0,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    executor=None,
    pair: PairParams | None = None,
) -> list[RunResult]:
    """All combinations, in grid order (U outer, then mu, then kappa).

    executor: anything with submit() returning futures (concurrent.futures, dask Client);
    default a ProcessPoolExecutor with `workers` processes (default: all cores).
    """
    us = _validate_values("u_values", u_values, 0.0, 60.0)
    mus = _validate_values("mu_values", mu_values, 0.05, 20.0)
    kas = _validate_values("kappa_values", kappa_values, 0.05, 20.0)
    if not (math.isfinite(t_end_s) and 0 < t_end_s <= 1e5):
        raise ModelError(f"t_end_s = {t_end_s!r}; allowed 0 < t_end_s <= 1e5 s")
    pair = load_pair() if pair is None else pair
    grid = list(itertools.product(us, mus, kas))
    try:
        ito = ito_table(pair)
    except ModelError:
        ito = None  # no ITO column (NaN); the runs themselves still go ahead
    own = None
    if executor is None:
        n = workers or os.cpu_count() or 1
        if n < 1:
            raise ModelError(f"workers = {workers!r}; allowed >= 1")
        own = executor = ProcessPoolExecutor(max_workers=min(n, len(grid)))
    try:
        futures = [executor.submit(run_one, pair, u, m, k, t_end_s, ito) for u, m, k in grid]
        results: list[RunResult | None] = [None] * len(grid)
        index = {id(f): i for i, f in enumerate(futures)}
        done = 0
        for f in _as_completed(executor, futures):
            i = index[id(f)]
            try:
                results[i] = f.result()
            except Exception as exc:  # noqa: BLE001 - one lost worker must not lose the others
                u, m, k = grid[i]
                results[i] = _no_run(u, m, k, t_end_s, "crashed", f"{type(exc).__name__}: {exc}")
            done += 1
            if progress is not None:
                progress(done, len(grid))
    finally:
        if own is not None:
            own.shutdown()
    return results  # type: ignore[return-value]


def _as_completed(executor, futures):
    if hasattr(executor, "gather") and hasattr(executor, "scheduler"):  # dask.distributed
        from distributed import as_completed

        return as_completed(futures)
    from concurrent.futures import as_completed

    return as_completed(futures)
